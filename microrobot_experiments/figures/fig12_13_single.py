"""Figs. 12-13: one test in case II (Fig. 12) and case IV (Fig. 13), R1, N_T = 4.

    microrobot-figure fig12_13_single
    microrobot-figure fig12_13_single --plot-only

For DRL (the run of `fig_seed`), the shortsighted strategy and the alternating pattern from the
same start: (a) kappa(t), (b) the 3D trajectory, (c) the gain c(t) - c(0), (d) theta_h(t), the
angle between the helix vector and the gradient; first `t_show` seconds as in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from microrobot_experiments.core import cli
from microrobot_experiments.core.seeds import TEST_SEED
from microrobot_experiments.figures import plotting, runs


@dataclass
class Args:
    """Figs. 12-13: kappa, trajectory, gain and theta_h of one test, cases II and IV."""

    out: str = "runs/fig12_13"
    """output folder"""
    runs_dir: str = "runs"
    """folder of the training runs"""
    cases: tuple[str, ...] = ("II", "IV")
    """cases (II: Fig. 12, IV: Fig. 13)"""
    n_memory: int = 4
    """N_T"""
    reward: str = "R1"
    """reward the runs were trained with"""
    fig_seed: int = 0
    """training seed of the run shown"""
    n_tests: int = 10
    """paired tests recorded (the figure shows one)"""
    test_seed: int = TEST_SEED
    """seed of the test starts"""
    test_index: int = 0
    """test shown"""
    t_show: float = 10.0
    """time shown (s)"""
    train_missing: bool = True
    """train runs that do not exist yet"""
    plot_only: bool = False
    """redraw from out/ without computing"""
    smoke: bool = False
    """tiny sizes for tests"""


FIG_NUMBER = {"II": 12, "IV": 13}


SMOKE = dict(n_tests=2, t_show=1.0)
"""What ``--smoke`` shrinks beyond the common sizes of :func:`cli.smoke`."""


def compute(args: Args) -> None:
    out = Path(args.out)
    for case in args.cases:
        run = runs.ensure_run(
            args.runs_dir,
            case,
            args.n_memory,
            args.reward,
            args.fig_seed,
            smoke=args.smoke,
            train_missing=args.train_missing,
        )
        runs.record_tests(run, out, f"case{case}", args.n_tests, args.test_seed)


def plot(args: Args) -> list[Path]:
    import microrobot_env as me

    out = Path(args.out)
    paths = []
    for case in args.cases:
        data = plotting.load_recorded(out, f"case{case}")
        n = FIG_NUMBER.get(case, case)
        da = me.steering_step(*me.CASES[case])
        paths.append(
            plotting.figure_single(
                data,
                args.test_index,
                args.t_show,
                f"Fig. {n}: case {case}, {args.reward}, $N_T$ = {args.n_memory}, one test "
                f"(first {args.t_show:g} s)",
                out / f"fig{n}.png",
                da,
            )
        )
        gains = {k: float(np.asarray(d["gains"])[args.test_index]) for k, d in data.items()}
        print(f"case {case} test {args.test_index}: final gains {gains}")
    return paths


def main(args: Args) -> list[Path]:
    args = cli.smoke(args, **SMOKE)
    if not args.plot_only:
        compute(args)
    paths = plot(args)
    for p in paths:
        print(f"wrote {p}")
    return paths


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
