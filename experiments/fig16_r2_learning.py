"""Fig. 16: learning curves with reward R2, cases II and IV, N_T in {2, 4}; tests of every run.

    python -m experiments.fig16_r2_learning
    python -m experiments.fig16_r2_learning --plot-only

Same layout as Fig. 5 (`experiments.fig05_r1_learning`): the runs
`runs/case<case>_NT<N_T>_R2_seed<seed>` (discount 0.1), their learning curves, the mean return of
the first and last 100 episodes, and paired tests against the reference strategies.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from experiments import _common, fig05_r1_learning


@dataclass
class Args:
    """Fig. 16: R2 learning curves (cases II, IV; N_T = 2, 4) and paired tests of the runs."""

    out: str = "runs/fig16"
    """output folder"""
    runs_dir: str = "runs"
    """folder of the training runs"""
    cases: tuple[str, ...] = ("II", "IV")
    """Table II cases (R2 needs 3D)"""
    n_memories: tuple[int, ...] = (2, 4)
    """N_T values"""
    seeds: tuple[int, ...] = (0, 1, 2)
    """training seeds"""
    n_tests: int = 40
    """paired test starts per run"""
    test_seed: int = 1000
    """seed of the test starts"""
    window: int = 50
    """moving-average window of the plotted return (episodes)"""
    results_dir: str = "results"
    """copy the small tables here (empty: do not)"""
    train_missing: bool = True
    """train runs that do not exist yet"""
    plot_only: bool = False
    """redraw from out/ without computing"""
    smoke: bool = False
    """tiny sizes for tests"""


REWARD = "R2"


def smoke_args(args: Args) -> Args:
    if not args.smoke:
        return args
    return replace(
        args,
        seeds=args.seeds[:1],
        n_tests=3,
        runs_dir=str(Path(args.out) / "runs"),
        results_dir="",
        window=2,
    )


def compute(args: Args) -> None:
    fig05_r1_learning.compute(args, REWARD)


def main(args: Args) -> Path:
    args = smoke_args(args)
    out = Path(args.out)
    if not args.plot_only:
        compute(args)
    path = fig05_r1_learning.plot_curves(
        out, args.cases, args.n_memories, args.window, "Fig. 16: learning with R2", "fig16.png"
    )
    _common.print_tests(_common.read_csv(out / "tests.csv"))
    print(f"wrote {path}")
    return path


if __name__ == "__main__":
    main(_common.parse_args(Args))
