"""The one list of the paper's figures and tables: a :class:`Figure` per command.

``microrobot-figure NAME`` dispatches on it, ``microrobot-reproduce`` runs its steps in their
order, the docs site draws the table of ``docs/figures.md`` from it when it is built
(``tools/figures_table_hook.py``; ``python -m microrobot_experiments.figures.registry`` prints it)
and the tests run every entry's smoke size. A new figure is one module of
:mod:`microrobot_experiments.figures` (``Args`` and ``main(args)``) and one entry here: two files.

The module names the figures by dotted module path and imports none of them.
"""

from __future__ import annotations

import importlib
import sys
from dataclasses import dataclass
from types import ModuleType

__all__ = ["FIGURES", "Figure", "by_name", "docs_table", "module", "reproduce_steps"]

PACKAGE = "microrobot_experiments"


@dataclass(frozen=True)
class Figure:
    """One figure or table: its command name, where it lives and what it costs."""

    name: str
    """the NAME of ``microrobot-figure NAME`` and of a ``microrobot-reproduce`` step"""
    module: str
    """dotted module path below :mod:`microrobot_experiments` (``figures.fig05_r1_learning``)"""
    paper: str
    """what it draws, as the paper names it"""
    outputs: str
    """what it writes (under its ``--out`` folder unless a path says otherwise)"""
    run_time: str
    """expected time on this project's 2-core machine, with the date it was measured"""
    command: str = ""
    """options of the command shown in the docs table (beside NAME)"""
    smoke: tuple[str, ...] = ("--smoke",)
    """command-line options of the seconds-long size the tests run"""
    step: int = 0
    """position in ``microrobot-reproduce`` (0: not a step of it)"""
    function: str = "main"
    """the callable of the module (``main(args)``; the claims step: ``run_claims``)"""
    command_line: bool = True
    """whether ``microrobot-figure NAME`` runs it (the claims step is ``microrobot-reproduce``'s)"""

    @property
    def dotted(self) -> str:
        """The full module path, e.g. ``microrobot_experiments.figures.fig05_r1_learning``."""
        return f"{PACKAGE}.{self.module}"

    def docs_command(self) -> str:
        """The command of the docs table."""
        if not self.command_line:
            return f"`microrobot-reproduce --only {self.name}`"
        return f"`microrobot-figure {self.name}{' ' + self.command if self.command else ''}`"


FIGURES: tuple[Figure, ...] = (
    Figure(
        "quickstart",
        "figures.quickstart",
        "quick check (not a figure): a 300-episode training and its paired test",
        "runs/quickstart: the run and its test against the reference strategies",
        "16 s (measured 2026-12-16, load about 2)",
    ),
    Figure(
        "fig02_03_sdpd",
        "figures.fig02_03_sdpd",
        "Figs. 2, 3: the robot swimming in SDPD fluid, bulk and near a wall",
        "trajectories and v, kappa, tau against time (PNG) from the gait-table runs",
        "analysis and plots of the gait-table runs of `microrobot-sdpd gait-table` (not timed)",
        command="--preset cpu",
    ),
    Figure(
        "fig05_r1_learning",
        "figures.fig05_r1_learning",
        "Fig. 5: R1 learning curves (cases I-IV, N_T 2 and 4) and tests",
        "curves.csv, learning.csv, tests.csv, pooled.csv, gains.json, PNG; results/fig05",
        "405 s, 40 trainings (five seeds, two at a time) included (in the clean reproduction of "
        "2026-12-17, `microrobot-reproduce`, two workers)",
        step=3,
    ),
    Figure(
        "fig06_09_case1",
        "figures.fig06_09_case1",
        "Figs. 6-9, case I: DRL vs shortsighted vs alternating",
        "tests.csv, pooled.csv, gains.json, PNGs; results/fig06_09",
        "6 s on Fig. 5's runs (2026-12-17); alone it trains its 10 case-I runs first (about 3-4 "
        "min with two workers)",
        step=4,
    ),
    Figure(
        "reference_strategies",
        "figures.reference_strategies",
        "reference panels of Figs. 6-9, 12-13, both omega conventions",
        "summary.csv, gains.json, an NPZ and a PNG per setting, summary.png",
        "29-35 s (measured 2026-12-16 and 17)",
        step=2,
    ),
    Figure(
        "fig10_steering",
        "figures.fig10_steering",
        "Fig. 10, steering step DeltaA",
        "deltaA.csv, cases.json, fig10.png",
        "2 s (measured 2026-12-16)",
        step=1,
    ),
    Figure(
        "fig11_tests",
        "figures.fig11_tests",
        "Fig. 11, tests of cases II and IV",
        "tests.csv, pooled.csv, gains.json, PNG; results/fig11",
        "11 s on the 20 R1 runs of cases II and IV of Fig. 5 (2026-12-17)",
        step=5,
    ),
    Figure(
        "fig12_13_single",
        "figures.fig12_13_single",
        "Figs. 12, 13, one test in detail",
        "the recorded tests (NPZ) and fig12.png, fig13.png",
        "2 s on Fig. 5's runs (2026-12-17); 94 s including its 2 trainings (case II and IV, N_T = "
        "4, seed 0; 2026-12-16, load about 4)",
        step=6,
    ),
    Figure(
        "fig14_15_noise",
        "figures.fig14_15_noise",
        "Figs. 14, 15, stochasticity",
        "results/fig14_15_noise.csv and .json; PNGs in runs/figures",
        "192 s (in the clean reproduction of 2026-12-17, `microrobot-reproduce`, two workers; 352 "
        "s on one core before the groups ran side by side)",
        command="--n-check 400",
        step=10,
    ),
    Figure(
        "fig16_r2_learning",
        "figures.fig16_r2_learning",
        "Fig. 16, R2 learning curves and tests",
        "curves.csv, learning.csv, tests.csv, pooled.csv, gains.json, PNG; results/fig16",
        "182 s, 20 trainings included (in the clean reproduction of 2026-12-17, "
        "`microrobot-reproduce`, two workers)",
        step=7,
    ),
    Figure(
        "fig17_21_inference",
        "figures.fig17_21_inference",
        "Figs. 17, 21, inference error",
        "results/fig17_21_inference.json and the fig17 and fig21 CSVs; PNGs in runs/figures",
        "306 s, 40 regressions (20 settings, both presets) (in the clean reproduction of "
        "2026-12-17, `microrobot-reproduce`, two workers; 3,247 s with the paper preset in torch, "
        "2026-12-16)",
        step=12,
    ),
    Figure(
        "fig18_19_r2_tests",
        "figures.fig18_19_r2_tests",
        "Figs. 18, 19, R2 case IV tests and theta_h(t)",
        "tests.csv, pooled.csv, theta.csv, gains.json, PNGs; results/fig18_19",
        "6 s on the R2 runs of Fig. 16 (2026-12-17)",
        step=8,
    ),
    Figure(
        "fig20_tau0_sweep",
        "figures.fig20_tau0_sweep",
        "Fig. 20, tau_0 sweep",
        "results/fig20_tau0_sweep.csv, .json and _runs.csv; PNG in runs/figures",
        "197 s for 80 trainings of 400 episodes and the tests (in the clean reproduction of "
        "2026-12-17, `microrobot-reproduce`, two workers)",
        command="--seeds 0 1 2 3 4",
        step=11,
    ),
    Figure(
        "claims",
        "figures.reproduce",
        "the claims table: every setting against shortsighted on 1,000 paired starts",
        "runs/reproduce/claims.csv and .json; results/claims.csv",
        "335 s, 15 trainings included (in the clean reproduction of 2026-12-17)",
        step=9,
        function="run_claims",
        command_line=False,
    ),
    Figure(
        "benchmark",
        "benchmark.run",
        "benchmark: adaptive signalling, double DQN and SB3 algorithms side by side",
        "results/benchmark.csv and PNGs",
        "hours at full size: [the benchmark page](benchmark.md)",
    ),
    Figure(
        "benchmark_ablation",
        "benchmark.ablation",
        "benchmark: the paper's double DQN with Huber loss / constant rate",
        "results/benchmark_ablation.csv and PNG",
        "hours at full size: [the benchmark page](benchmark.md)",
    ),
    Figure(
        "benchmark_pilot",
        "benchmark.pilot",
        "benchmark: which variants of the settings rank methods (the pilot)",
        "results/benchmark_pilot.csv and PNG",
        "about 1 h of one core: [the benchmark page](benchmark.md)",
    ),
)
"""Every figure and table, in the order of the docs table."""


def by_name() -> dict[str, Figure]:
    """The figures by name."""
    return {f.name: f for f in FIGURES}


def module(name: str) -> ModuleType:
    """The imported module of the figure ``name``."""
    return importlib.import_module(by_name()[name].dotted)


def reproduce_steps() -> tuple[Figure, ...]:
    """The steps of ``microrobot-reproduce``, in order: the learning runs and the claims table
    on them first, then the noise, the tau_0 sweep and the inference error, which train runs of
    their own."""
    return tuple(sorted((f for f in FIGURES if f.step), key=lambda f: f.step))


def docs_table() -> str:
    """The table of ``docs/figures.md`` (Markdown)."""
    lines = ["| paper | command | run time |", "| --- | --- | --- |"]
    lines += [f"| {f.paper} | {f.docs_command()} | {f.run_time} |" for f in FIGURES]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.stdout.write(docs_table())
