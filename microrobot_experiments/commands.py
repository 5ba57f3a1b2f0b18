"""The console scripts that dispatch to a figure or an SDPD job: ``microrobot-figure NAME`` and
``microrobot-sdpd JOB``. Each figure or job is a module of this package with an ``Args`` dataclass
and ``main(args)``; the rest of the command line is that module's options (``--help`` lists them).

The figure code is installed as the package ``microrobot_experiments`` (a project-specific name),
so the commands work from any folder after ``pip install`` and a user's own ``experiments``
folder neither shadows it nor is shadowed by it.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Mapping, Sequence

from microrobot_experiments.core import cli

__all__ = ["FIGURES", "SDPD_JOBS", "figure", "sdpd"]

FIGURES = {
    "fig02_03_sdpd": "Figs. 2, 3: the robot swimming in SDPD fluid, bulk and near a wall",
    "fig05_r1_learning": "Fig. 5: R1 learning curves, cases I-IV, N_T = 2, 4, and tests",
    "fig06_09_case1": "Figs. 6-9: case I, DRL against shortsighted and alternating",
    "fig10_steering": "Fig. 10: the steering step DeltaA (Eq. 19)",
    "fig11_tests": "Fig. 11: tests of cases II and IV",
    "fig12_13_single": "Figs. 12, 13: one test in detail",
    "fig14_15_noise": "Figs. 14, 15: decision, sensing and motility noise",
    "fig16_r2_learning": "Fig. 16: R2 learning curves and tests",
    "fig17_21_inference": "Figs. 17, 21: the inference error I_err",
    "fig18_19_r2_tests": "Figs. 18, 19: R2 case IV tests and theta_h(t)",
    "fig20_tau0_sweep": "Fig. 20: R2 learning across the mean torsion tau_0",
    "reference_strategies": "reference panels: shortsighted, alternating, both omega conventions",
    "quickstart": "a 300-episode training and its paired test (under a minute)",
    "benchmark": "benchmark: adaptive signalling, double DQN and SB3 algorithms side by side",
    "benchmark_ablation": "benchmark: the paper's double DQN with Huber loss / constant rate",
}
"""Figure modules and what each draws."""

SDPD_JOBS = {
    "swim": ("fig02_03_sdpd", "the robot swimming at each beat frequency, bulk and wall"),
    "gait-table": ("sdpd_gait_table", "measure a gait table the environment loads"),
    "calibrate": ("sdpd_calibrate", "the Appendix calibrations: kappa_f, xi_perp, Sp, Re"),
    "validate": ("sdpd_validate", "flow validations of the fluid: viscosity, profiles"),
    "wall-stress": ("sdpd_wall_stress", "stress next to the walls of a channel"),
    "closed-loop": ("sdpd_closed_loop", "train the agent on SDPD-measured gaits"),
    "stokes-table": ("stokes_gait_table", "gait table of the bead robot in Stokes flow (RPY)"),
    "gait-map": ("gait_map", "Stokesian gaits of variants of the robot (or yours) against omega"),
    "gait-xcheck": ("gait_xcheck", "SDPD against Stokes, free and periodic, on the same robot"),
}
"""``microrobot-sdpd`` jobs: module and description."""


def _dispatch(prog: str, table: Mapping[str, str], argv: Sequence[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "list"):
        print(f"usage: {prog} NAME [options]   ({prog} NAME --help lists the options)\n")
        for name, text in table.items():
            print(f"  {name:<22} {text}")
        return 0  # a listing, asked for or not
    name, rest = argv[0], argv[1:]
    module = _resolve(name, table)
    if module is None:
        print(
            f"{prog}: error: unknown name {name!r}; choose one of: {', '.join(table)}",
            file=sys.stderr,
        )
        return 2
    mod = importlib.import_module(f"microrobot_experiments.{module}")
    sys.argv[0] = f"{prog} {name}"
    if hasattr(mod, "cli_main"):  # a module with a command line of its own
        return int(mod.cli_main(rest) or 0)
    return cli.run(mod.main, mod.Args, rest)


def _resolve(name: str, table: Mapping[str, str]) -> str | None:
    if name in table:
        return name
    hits = [k for k in table if k.startswith(name)]  # e.g. 'fig05' for 'fig05_r1_learning'
    return hits[0] if len(hits) == 1 else None


def figure(argv: Sequence[str] | None = None) -> int:
    """Console script ``microrobot-figure NAME [options]``; lists the figures without NAME."""
    return _dispatch("microrobot-figure", FIGURES, argv)


def sdpd(argv: Sequence[str] | None = None) -> int:
    """Console script ``microrobot-sdpd JOB [options]``; lists the jobs without JOB."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in SDPD_JOBS:
        argv[0] = SDPD_JOBS[argv[0]][0]
    table = {module: f"({job}) {text}" for job, (module, text) in SDPD_JOBS.items()}
    return _dispatch("microrobot-sdpd", table, argv)
