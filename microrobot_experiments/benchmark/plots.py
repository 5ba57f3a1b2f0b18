"""The figures of the chemotaxis benchmark (:mod:`microrobot_experiments.benchmark.run`): each
method's paired difference to shortsighted per setting, and the learning curves."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from microrobot_experiments.benchmark.methods import FIXED, METHODS, PAPER, run_name
from microrobot_experiments.benchmark.settings import Setting, row_setting


class RunsLayout(Protocol):
    """Where the curves are read from and which (the benchmark's ``Args`` is one)."""

    runs_dir: str
    paper_runs_dir: str
    methods: tuple[str, ...]
    seeds: tuple[int, ...]


def plot(rows: list[Mapping[str, Any]], path: Path, title: str) -> Path:
    """One panel per setting (its own scale): each method's paired mean difference to
    shortsighted, error bars one standard error (over seeds; over starts for one seed)."""
    from microrobot_experiments.figures import plotting

    plt = plotting.setup_matplotlib()
    settings = list(dict.fromkeys(row_setting(r) for r in rows))
    order = [m for m in (*FIXED, PAPER, *METHODS) if m != "shortsighted"]
    order += sorted({r["method"] for r in rows} - set(order) - {"shortsighted"})  # users' methods
    methods = [m for m in order if any(r["method"] == m for r in rows)]
    by = {(r["method"], row_setting(r)): r for r in rows}
    ncols = min(5, len(settings))
    nrows = math.ceil(len(settings) / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(2.4 * ncols + 0.6, 2.6 * nrows + 0.6), squeeze=False
    )
    for ax, s in zip(axes.flat, settings, strict=False):
        for j, m in enumerate(methods):
            r = by.get((m, s))
            if r is None:
                continue
            err = float(r["sem"]) if int(r["seeds"]) > 1 else float(r["sem_diff"])
            colour = f"C{order.index(m)}"  # the same colour in every figure
            ax.bar(j, float(r["mean_diff"]), 0.8, yerr=err, color=colour, capsize=2)
            ax.text(j, 0, f"{int(r['seeds'])}", ha="center", va="bottom", fontsize=6)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xticks(range(len(methods)))
        ax.set_xticklabels(methods, rotation=60, ha="right", fontsize=7)
        ax.set_title(s, fontsize=8)
    for ax in axes.flat[len(settings) :]:
        ax.axis("off")
    for ax in axes[:, 0]:
        ax.set_ylabel("gain - shortsighted")
    fig.suptitle(f"{title}; numbers: seeds", fontsize=9)
    fig.tight_layout()
    out = plotting.save_figure(fig, path)
    plt.close(fig)
    return out


def curve(args: RunsLayout, method: str, s: Setting, seed: int):
    """Training gain per episode of one finished run (None if missing): SB3 runs from
    ``monitor.csv`` (episodes in the order they ended), double DQN from ``episodes.csv``."""
    name = run_name(method, s.case, s.n_memory, s.reward, seed, s.variant)
    if method == PAPER:
        f = Path(args.paper_runs_dir) / name / "episodes.csv"
    else:
        f = Path(args.runs_dir) / name / "monitor.csv"
    if not f.is_file() or not (f.parent / "summary.json").is_file():
        return None
    lines = [line for line in f.read_text().splitlines() if not line.startswith("#")]
    import csv

    rows = list(csv.DictReader(lines))
    return np.array([float(r["gain"]) for r in rows])


def plot_curves(args: RunsLayout, settings, path: Path, window: int = 50) -> Path | None:
    """Learning curves: per setting, each learned method's training gain per episode (moving
    average over ``window`` episodes, mean over the finished seeds)."""
    from microrobot_experiments.core import stats
    from microrobot_experiments.figures import plotting

    learned = [m for m in (PAPER, *METHODS) if m in args.methods]
    panels = []
    for s in settings:
        lines = {}
        for m in learned:
            cs = [c for seed in args.seeds if (c := curve(args, m, s, seed)) is not None]
            if cs:
                n = min(len(c) for c in cs)
                lines[m] = (np.mean([stats.moving_average(c[:n], window) for c in cs], 0), len(cs))
        if lines:
            panels.append((s, lines))
    if not panels:
        return None
    plt = plotting.setup_matplotlib()
    ncols = min(5, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(2.6 * ncols + 0.6, 2.3 * nrows + 0.8), squeeze=False
    )
    for ax, (s, lines) in zip(axes.flat, panels, strict=False):
        for m, (y, k) in lines.items():
            j = (*FIXED, PAPER, *METHODS).index(m) - 1
            ax.plot(np.arange(1, len(y) + 1), y, color=f"C{j}", lw=1, label=f"{m} ({k})")
        ax.set_title(s.name, fontsize=8)
        ax.set_xlabel("episode", fontsize=7)
        ax.legend(fontsize=5)
    for ax in axes.flat[len(panels) :]:
        ax.axis("off")
    for ax in axes[:, 0]:
        ax.set_ylabel(f"training gain ({window}-episode mean)", fontsize=7)
    fig.suptitle("learning curves (number of seeds in brackets)", fontsize=9)
    fig.tight_layout()
    out = plotting.save_figure(fig, path)
    plt.close(fig)
    return out


def curves_path(fig: Path) -> Path:
    """The learning-curve figure next to the table's: ``<fig stem>_curves.png``."""
    return fig.with_name(f"{fig.stem}_curves{fig.suffix}")
