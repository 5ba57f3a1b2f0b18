"""One training run of the paper's double DQN and what tests it.

- :mod:`~microrobot_experiments.training.train`: ``microrobot-train``, one run with the paper's
  protocol (Table III), checkpointed and resumable;
- :mod:`~microrobot_experiments.training.test_model`: ``microrobot-test``, a run's greedy tests
  against the shortsighted strategy and the alternating pattern on paired starts;
- :mod:`~microrobot_experiments.training.evaluate`: ``microrobot-evaluate``, models and
  strategies side by side on paired starts;
- :mod:`~microrobot_experiments.training.zoo`: ``microrobot-zoo``, RL Baselines3 Zoo with the
  package's algorithm and hyperparameter files (``microrobot_experiments/hyperparams``).

These modules use :mod:`microrobot_experiments.core` only; sweeps, figures and the benchmark use
them.
"""
