"""The console scripts that dispatch to a figure or an SDPD job: ``microrobot-figure NAME`` and
``microrobot-sdpd JOB``. Each figure (:mod:`microrobot_experiments.figures.registry`) or job
(:data:`SDPD_JOBS`, modules of :mod:`microrobot_experiments.sdpd_jobs`) is a module with an
``Args`` dataclass and ``main(args)``; the rest of the command line is that module's options
(``--help`` lists them).

The figure code is installed as the package ``microrobot_experiments`` (a project-specific name),
so the commands work from any folder after ``pip install`` and a user's own ``experiments``
folder neither shadows it nor is shadowed by it.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Mapping, Sequence

from microrobot_experiments.core import cli
from microrobot_experiments.figures import registry

__all__ = ["FIGURES", "SDPD_JOBS", "figure", "sdpd"]

FIGURES = {f.name: (f.module, f.paper) for f in registry.FIGURES if f.command_line}
"""``microrobot-figure`` names: module and what each draws (from the figure registry,
:data:`~microrobot_experiments.figures.registry.FIGURES`)."""

SDPD_JOBS = {
    "swim": ("figures.fig02_03_sdpd", "the robot swimming at each beat frequency, bulk and wall"),
    "gait-table": ("sdpd_jobs.gait_table", "measure a gait table the environment loads"),
    "calibrate": ("sdpd_jobs.calibrate", "the Appendix calibrations: kappa_f, xi_perp, Sp, Re"),
    "validate": ("sdpd_jobs.validate", "flow validations of the fluid: viscosity, profiles"),
    "wall-stress": ("sdpd_jobs.wall_stress", "stress next to the walls of a channel"),
    "closed-loop": ("sdpd_jobs.closed_loop", "train the agent on SDPD-measured gaits"),
    "stokes-table": (
        "sdpd_jobs.stokes_gait_table",
        "gait table of the bead robot in Stokes flow (RPY)",
    ),
    "gait-map": (
        "sdpd_jobs.gait_map",
        "Stokesian gaits of variants of the robot (or yours) against omega",
    ),
    "gait-xcheck": (
        "sdpd_jobs.gait_xcheck",
        "SDPD against Stokes, free and periodic, on the same robot",
    ),
    "gait-fit": (
        "sdpd_jobs.gait_fit",
        "the bead radius and viscosity whose Stokesian gaits fit an SDPD gait table",
    ),
    "thrust": (
        "sdpd_jobs.thrust",
        "the robot held in place: its stall thrust in SDPD and beads against the free speeds",
    ),
    "steady": ("sdpd_jobs.steady", "is a swimming run steady? gait and beat per window of beats"),
    "resolution": (
        "sdpd_jobs.resolution",
        "is an SDPD gait converged in the fluid's resolution? tables at several d0, order, GCI",
    ),
}
"""``microrobot-sdpd`` jobs: module and description."""


def _dispatch(prog: str, table: Mapping[str, tuple[str, str]], argv: Sequence[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "list"):
        print(f"usage: {prog} NAME [options]   ({prog} NAME --help lists the options)\n")
        for name, (_, text) in table.items():
            print(f"  {name:<22} {text}")
        return 0  # a listing, asked for or not
    name, rest = argv[0], argv[1:]
    found = _resolve(name, table)
    if found is None:
        print(
            f"{prog}: error: unknown name {name!r}; choose one of: {', '.join(table)}",
            file=sys.stderr,
        )
        return 2
    mod = importlib.import_module(f"microrobot_experiments.{table[found][0]}")
    sys.argv[0] = f"{prog} {name}"
    if hasattr(mod, "cli_main"):  # a module with a command line of its own
        return int(mod.cli_main(rest) or 0)
    return cli.run(mod.main, mod.Args, rest)


def _resolve(name: str, table: Mapping[str, object]) -> str | None:
    if name in table:
        return name
    hits = [k for k in table if k.startswith(name)]  # e.g. 'fig05' for 'fig05_r1_learning'
    return hits[0] if len(hits) == 1 else None


def figure(argv: Sequence[str] | None = None) -> int:
    """Console script ``microrobot-figure NAME [options]``; lists the figures without NAME."""
    return _dispatch("microrobot-figure", FIGURES, argv)


def sdpd(argv: Sequence[str] | None = None) -> int:
    """Console script ``microrobot-sdpd JOB [options]``; lists the jobs without JOB."""
    return _dispatch("microrobot-sdpd", SDPD_JOBS, argv)
