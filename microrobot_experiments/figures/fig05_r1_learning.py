"""Fig. 5: learning curves with reward R1, cases I-IV, N_T in {2, 4}; and tests of every run.

    microrobot-figure fig05_r1_learning            # trains missing runs (1600 episodes each)
    microrobot-figure fig05_r1_learning --plot-only

Compute: for every (case, N_T, seed) the training run `runs/case<case>_NT<N_T>_R1_seed<seed>`
(trained here if missing), its per-episode return and gain, the mean return of its first and last
100 episodes, and a test of the trained model against the shortsighted strategy and the
alternating pattern on `n_tests` paired starts. Writes to `out/`: `curves.csv`, `learning.csv`,
`tests.csv` (one row per run and strategy), `gains.json` (per-test gains), and `fig05.png`
(moving average of the return, mean over seeds, shaded s.e. across seeds).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from microrobot_experiments.core import cli
from microrobot_experiments.figures import runs


@dataclass
class Args(cli.LearningArgs):
    """Fig. 5: R1 learning curves (cases I-IV, N_T = 2, 4) and paired tests of the trained runs."""

    out: str = "runs/fig05"
    """output folder of the figure and its data"""


REWARD = "R1"

SMOKE = dict(window=2)
"""What ``--smoke`` shrinks beyond the common sizes of :func:`cli.smoke`."""


def main(args: Args) -> Path:
    return runs.learning_figure(
        cli.smoke(args, **SMOKE), REWARD, "Fig. 5: learning with R1", "fig05.png"
    )


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
