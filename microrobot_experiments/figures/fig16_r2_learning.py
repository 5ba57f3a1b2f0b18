"""Fig. 16: learning curves with reward R2, cases II and IV, N_T in {2, 4}; tests of every run.

    microrobot-figure fig16_r2_learning
    microrobot-figure fig16_r2_learning --plot-only

Same layout as Fig. 5: the runs
`runs/case<case>_NT<N_T>_R2_seed<seed>` (discount 0.1), their learning curves, the mean return of
the first and last 100 episodes, and paired tests against the reference strategies.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from microrobot_experiments.core import cli
from microrobot_experiments.figures import runs


@dataclass
class Args(cli.LearningArgs):
    """Fig. 16: R2 learning curves (cases II, IV; N_T = 2, 4) and paired tests of the runs."""

    out: str = "runs/fig16"
    """output folder of the figure and its data"""
    cases: tuple[str, ...] = ("II", "IV")
    """Table II cases (R2 needs 3D)"""


REWARD = "R2"
SMOKE = dict(window=2)
"""What ``--smoke`` shrinks beyond the common sizes of :func:`cli.smoke`."""


def main(args: Args) -> Path:
    return runs.learning_figure(
        cli.smoke(args, **SMOKE), REWARD, "Fig. 16: learning with R2", "fig16.png"
    )


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
