"""The particle jobs of ``microrobot-sdpd``: runs of :mod:`sdpd` that produce gait tables,
calibrations and validations.

- :mod:`~microrobot_experiments.sdpd_jobs.gait_table`: the gait table the environment loads,
  from SDPD swimming runs;
- :mod:`~microrobot_experiments.sdpd_jobs.stokes_gait_table`: the same table from the Stokesian
  bead model;
- :mod:`~microrobot_experiments.sdpd_jobs.gait_map`: Stokesian gaits of variants of the robot;
- :mod:`~microrobot_experiments.sdpd_jobs.gait_xcheck` (with
  :mod:`~microrobot_experiments.sdpd_jobs.gait_xcheck_sdpd`): SDPD against Stokes on one robot;
- :mod:`~microrobot_experiments.sdpd_jobs.gait_fit`: the bead radius and viscosity that fit an
  SDPD gait table;
- :mod:`~microrobot_experiments.sdpd_jobs.calibrate`: the Appendix calibrations;
- :mod:`~microrobot_experiments.sdpd_jobs.validate` and
  :mod:`~microrobot_experiments.sdpd_jobs.wall_stress`: flow validations of the fluid;
- :mod:`~microrobot_experiments.sdpd_jobs.closed_loop`: the agent trained on SDPD-measured gaits.

:data:`~microrobot_experiments.commands.SDPD_JOBS` names them for the command line. Figs. 2 and 3
(the swimming runs drawn) are a figure: :mod:`microrobot_experiments.figures.fig02_03_sdpd`.
"""
