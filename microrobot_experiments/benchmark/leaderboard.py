"""The benchmark's leaderboard: each method's score (mean gain / the setting's limit) per setting.

    python -m microrobot_experiments.benchmark.leaderboard            # docs/img/leaderboard.png
    python -m microrobot_experiments.benchmark.leaderboard --markdown # + the table, printed

Reads ``results/benchmark.csv`` (written by :mod:`microrobot_experiments.benchmark.run`, its
``limit`` and ``score`` columns by ``--limits-only``), draws one group of bars per setting (the
score of each method, error bars the standard error over seeds, or over starts for one seed,
divided by the limit; the dashed line is the oracle's score) and prints the table of
docs/benchmark.md's leaderboard: methods by mean score over the settings, one column per setting.
The docs' table is tested to be this command's output, so it cannot go stale.
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from microrobot_env import io as mrio
from microrobot_experiments.benchmark.settings import row_setting
from microrobot_experiments.core import cli

__all__ = ["Args", "Leaderboard", "leaderboard", "main", "markdown", "plot", "setting_name"]

COLUMNS = ("method", "case", "n_memory", "reward", "seeds", "mean", "sem", "limit", "score")
DISCRIMINATING = 0.85
"""A setting ranks methods when its best learned method scores below this (the issue's bar)."""


setting_name = row_setting
"""``IV-4-R1`` or ``IV-4-R1-xi0.08``: the setting of a table row (its ``setting`` column)."""


@dataclass(frozen=True)
class Leaderboard:
    """Scores by method and setting, in the table's order."""

    settings: tuple[str, ...]
    """settings in the order of the table's rows"""
    methods: tuple[str, ...]
    """methods by mean score over the settings they ran, best first"""
    score: Mapping[tuple[str, str], float]
    """(method, setting) -> mean / limit"""
    error: Mapping[tuple[str, str], float]
    """(method, setting) -> standard error / limit"""

    def mean_score(self, method: str) -> float:
        return statistics.fmean(self.score[m, s] for m, s in self.score if m == method)

    def best(self, setting: str, exclude: Sequence[str] = ("oracle",)) -> tuple[str, float]:
        """The best-scoring method of a setting (the oracle, a privileged reference, left out)."""
        scores = {m: v for (m, s), v in self.score.items() if s == setting and m not in exclude}
        top = max(scores, key=lambda m: scores[m])
        return top, scores[top]


def leaderboard(rows: Sequence[Mapping[str, Any]]) -> Leaderboard:
    """The leaderboard of the benchmark table's rows (strings as read, or numbers)."""
    score: dict[tuple[str, str], float] = {}
    error: dict[tuple[str, str], float] = {}
    for r in rows:
        key = (str(r["method"]), setting_name(r))
        if key in score:
            raise ValueError(f"the benchmark table has two rows of {key[0]} in {key[1]}")
        score[key] = float(r["score"])
        error[key] = float(r["sem"]) / float(r["limit"])
    settings = tuple(dict.fromkeys(s for _, s in score))
    names = tuple(dict.fromkeys(m for m, _ in score))
    board = Leaderboard(settings, names, score, error)
    ranked = sorted(names, key=lambda m: (-board.mean_score(m), names.index(m)))
    return Leaderboard(settings, tuple(ranked), score, error)


def markdown(board: Leaderboard) -> str:
    """The leaderboard as a Markdown table: a row per setting, a column per method (scores to
    two places), and the best learned or fixed method of each row with whether it ranks."""
    head = ["setting", *board.methods, "best (not the oracle)", f"best < {DISCRIMINATING}"]
    lines = ["| " + " | ".join(head) + " |", "|---" + "|---:" * len(board.methods) + "|---|---|"]
    for s in board.settings:
        cells = [f"{board.score[m, s]:.2f}" if (m, s) in board.score else "" for m in board.methods]
        top, value = board.best(s)
        ranks = "yes" if value < DISCRIMINATING else "no"
        lines.append(f"| {s} | " + " | ".join(cells) + f" | {top} {value:.2f} | {ranks} |")
    means = [f"{board.mean_score(m):.2f}" for m in board.methods]
    lines.append("| **mean** | " + " | ".join(means) + " | | |")
    return "\n".join(lines) + "\n"


def plot(board: Leaderboard, path: Path, title: str = "") -> Path:
    """Grouped bars: one group per setting, one bar per method (its score, error bars the
    standard error over the limit), the oracle's score dashed across its group."""
    from microrobot_experiments.figures import plotting

    plt = plotting.setup_matplotlib()
    methods = [m for m in board.methods if m != "oracle"]
    fig, ax = plt.subplots(figsize=(1.1 * len(board.settings) + 3.0, 3.4))
    width = 0.8 / len(methods)
    for i, s in enumerate(board.settings):
        for j, m in enumerate(methods):
            if (m, s) not in board.score:
                continue
            x = i - 0.4 + (j + 0.5) * width
            label = m if i == 0 else None
            ax.bar(x, board.score[m, s], width, yerr=board.error[m, s], color=f"C{j}",
                   capsize=1, label=label)  # fmt: skip
        if ("oracle", s) in board.score:
            label = "oracle" if i == 0 else None
            ax.hlines(board.score["oracle", s], i - 0.45, i + 0.45, colors="k",
                      linestyles="dashed", lw=1.0, label=label)  # fmt: skip
    ax.axhline(1.0, color="0.5", lw=0.8)
    ax.axhline(DISCRIMINATING, color="0.5", lw=0.6, ls=":")
    ax.set_xticks(range(len(board.settings)))
    ax.set_xticklabels(board.settings, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("score = mean gain / limit")
    ax.set_title(title or "benchmark leaderboard (1 = the setting's upper bound)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    fig.tight_layout()
    out = plotting.save_figure(fig, path)
    plt.close(fig)
    return out


@dataclass(frozen=True)
class Args:
    """Draw the benchmark's leaderboard from its table (no training, seconds)."""

    table: str = "results/benchmark.csv"
    """the benchmark table (with its limit and score columns)"""
    out: str = "docs/img/leaderboard.png"
    """the figure"""
    markdown: bool = False
    """print the leaderboard's Markdown table (the docs' table) too"""


def main(args: Args) -> Leaderboard:
    rows = mrio.read_csv(
        args.table,
        COLUMNS,
        remedy="rerun python -m microrobot_experiments.benchmark.run (--limits-only: the scores)",
        finite_columns=("mean", "sem", "limit", "score"),
    )
    board = leaderboard(rows)
    print(f"wrote {plot(board, Path(args.out))}")
    if args.markdown:
        print(markdown(board), end="")
    return board


def cli_main(argv: list[str] | None = None) -> int:
    return cli.run(main, Args, argv)


if __name__ == "__main__":
    raise SystemExit(cli_main())
