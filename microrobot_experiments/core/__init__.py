"""What every command of :mod:`microrobot_experiments` shares, whatever it computes.

- :mod:`~microrobot_experiments.core.cli`: command lines from dataclasses, the shared options of
  the figure scripts, user errors as one line and exit status 2;
- :mod:`~microrobot_experiments.core.identity`: the name of a training run's folder
  (:class:`~microrobot_experiments.core.identity.RunKey`);
- :mod:`~microrobot_experiments.core.provenance`: package versions, the commit, command line;
- :mod:`~microrobot_experiments.core.checkpoints`: a training run's checkpoints and resumption;
- :mod:`~microrobot_experiments.core.episode_log`: a training run's ``episodes.csv`` and
  TensorBoard scalars;
- :mod:`~microrobot_experiments.core.runlock`: the exclusive lock on a run folder;
- :mod:`~microrobot_experiments.core.seeds`: the seed of the paired test starts, ``TEST_SEED``;
- :mod:`~microrobot_experiments.core.stats`: pooled and paired summaries of test gains (on
  :mod:`microrobot_env.stats`), learning-curve summaries.

Nothing here imports another subpackage of :mod:`microrobot_experiments`.
"""
