"""Grids of independent runs: ``microrobot-sweep``.

- :mod:`~microrobot_experiments.sweeps.sweep`: the command, which skips complete runs and collects
  one table;
- :mod:`~microrobot_experiments.sweeps.grid`: a grid's validation and its expansion into runs;
- :mod:`~microrobot_experiments.sweeps.tasks`: the tasks a grid may name (a registry: nothing else
  is imported or called);
- :mod:`~microrobot_experiments.sweeps.backends`: where the runs execute (this process, local
  worker processes, Ray);
- :mod:`~microrobot_experiments.sweeps.adaptive_scan`: the one scan that chose the adaptive
  controller's defaults.

A figure or the benchmark that needs many runs hands them to this subpackage; its own tasks live
with it (:data:`~microrobot_experiments.sweeps.tasks.TASKS` names them by ``"module:attr"``
strings, so the sweep imports no figure).
"""
