"""Fig. 16: learning curves with reward R2, cases II and IV, N_T in {2, 4}; tests of every run.

    python -m experiments.fig16_r2_learning
    python -m experiments.fig16_r2_learning --plot-only

Same layout as Fig. 5 (`experiments.fig05_r1_learning`): the runs
`runs/case<case>_NT<N_T>_R2_seed<seed>` (discount 0.1), their learning curves, the mean return of
the first and last 100 episodes, and paired tests against the reference strategies.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from experiments import _common, fig05_r1_learning


@dataclass
class Args(fig05_r1_learning.Args):
    """Fig. 16: R2 learning curves (cases II, IV; N_T = 2, 4) and paired tests of the runs."""

    out: str = "runs/fig16"
    """output folder of the figure and its data"""
    cases: tuple[str, ...] = ("II", "IV")
    """Table II cases (R2 needs 3D)"""


REWARD = "R2"
smoke_args = fig05_r1_learning.smoke_args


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
