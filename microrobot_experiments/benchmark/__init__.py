"""The chemotaxis benchmark: a biological controller, the paper's double DQN and the RL
algorithms of Stable-Baselines3 on the same settings, budget and paired test starts.

- :mod:`~microrobot_experiments.benchmark.run`: the command (``microrobot-figure benchmark``) and
  its table;
- :mod:`~microrobot_experiments.benchmark.methods`: the learned methods, each one
  :class:`~microrobot_experiments.benchmark.methods.SB3Method` with ``train`` and ``act``
  (:data:`~microrobot_experiments.benchmark.methods.METHODS`: a new algorithm is one entry there),
  and the entry-point group through which a user's package adds its own
  (:class:`~microrobot_experiments.benchmark.methods.PolicyMethod`);
- :mod:`~microrobot_experiments.benchmark.limits`: the physical limits of the settings and the
  ``oracle`` reference;
- :mod:`~microrobot_experiments.benchmark.plots`: its figures;
- :mod:`~microrobot_experiments.benchmark.ablation`: the paper's double DQN with Huber loss or a
  constant learning rate;
- :mod:`~microrobot_experiments.benchmark.leaderboard`: the scores per setting, the docs' table and
  figure, from the benchmark's table.
"""
