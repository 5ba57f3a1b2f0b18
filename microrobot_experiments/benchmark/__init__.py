"""The chemotaxis benchmark: a biological controller, the paper's double DQN and the RL
algorithms of Stable-Baselines3 on the same settings, budget and paired test starts.

- :mod:`~microrobot_experiments.benchmark.run`: the command (``microrobot-figure benchmark``) and
  its table;
- :mod:`~microrobot_experiments.benchmark.methods`: the learned methods, each one object with
  ``train`` and ``act`` (:data:`~microrobot_experiments.benchmark.methods.METHODS`);
- :mod:`~microrobot_experiments.benchmark.limits`: the physical limits of the settings and the
  ``oracle`` reference;
- :mod:`~microrobot_experiments.benchmark.plots`: its figures;
- :mod:`~microrobot_experiments.benchmark.ablation`: the paper's double DQN with Huber loss or a
  constant learning rate.
"""
