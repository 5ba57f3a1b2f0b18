"""The paper's experiments on top of :mod:`microrobot_env` and :mod:`sdpd`: every command of the
package, grouped by concept. Nothing imports this package but its own commands.

- :mod:`~microrobot_experiments.core`: what every command shares (command lines, run identity,
  the test seed, statistics of test gains, provenance, checkpoints, the run lock);
- :mod:`~microrobot_experiments.training`: one training run of the paper's double DQN
  (``microrobot-train``), its tests (``microrobot-test``, ``microrobot-evaluate``) and RL Zoo;
- :mod:`~microrobot_experiments.sweeps`: grids of independent runs (``microrobot-sweep``);
- :mod:`~microrobot_experiments.figures`: the paper's figures and tables, one module each, and
  their registry (``microrobot-figure``, ``microrobot-reproduce``);
- :mod:`~microrobot_experiments.benchmark`: the chemotaxis benchmark, its methods and leaderboard;
- :mod:`~microrobot_experiments.sdpd_jobs`: the particle jobs (``microrobot-sdpd``);
- :mod:`~microrobot_experiments.console` and :mod:`~microrobot_experiments.commands`: the console
  scripts and the dispatchers of ``microrobot-figure`` and ``microrobot-sdpd``;
- ``hyperparams/``: the RL Zoo hyperparameter files.
"""
