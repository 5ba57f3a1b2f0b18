"""The tasks a sweep can run (one run per grid point, each in its own folder) and their registry.

A grid's ``"task"`` names one of :data:`TASKS`: ``"train"`` (``microrobot-train``),
``"fig20_tau0_train"`` (Fig. 20's training with a ``tau0`` argument) or ``"fig17_inference"``
(Figs. 17/21's inference of theta_h) or ``"benchmark_train"`` (one SB3 training of the
benchmark and its test). A sweep never imports a module or calls a function that a
grid file names: a grid is data.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Protocol

__all__ = ["TASKS", "TRAIN_RESERVED", "Task", "TrainTask", "load_task", "summarise_training"]


class Task(Protocol):
    """What a sweep runs: one run per parameter point, each in its own folder."""

    def fields(self) -> dict[str, Any]:
        """The parameters a run accepts, with their defaults (for validating grids)."""

    def run(self, params: Mapping[str, Any], run_dir: Path) -> dict[str, Any]:
        """Do the run (resuming where possible); return its summary numbers."""

    def is_complete(self, run_dir: Path) -> bool:
        """True when ``run_dir`` holds a finished run (the sweep then skips it)."""

    def collect(self, run_dir: Path) -> dict[str, Any]:
        """Summary numbers of a finished run, read from its folder."""

    def units(self, params: Mapping[str, Any]) -> int:
        """Units of work of a run, for the progress display (episodes of a training)."""

    def units_done(self, run_dir: Path) -> int:
        """Units of work already in ``run_dir``."""


#: Arguments of microrobot_experiments.training.train that the sweep sets itself.
TRAIN_RESERVED = ("name", "runs_dir", "resume", "progress")


class TrainTask:
    """One ``microrobot-train`` run (paper protocol unless the grid overrides arguments)."""

    def fields(self) -> dict[str, Any]:
        from microrobot_experiments.training.train import Args

        out = {}
        for f in dataclasses.fields(Args):
            if f.name in TRAIN_RESERVED:
                continue
            out[f.name] = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
        return out

    def args(self, params: Mapping[str, Any], run_dir: Path):
        from microrobot_experiments.training import train

        kw = {k: tuple(v) if isinstance(v, list) else v for k, v in params.items()}
        return train.Args(
            **kw,
            name=run_dir.name,
            runs_dir=str(run_dir.parent),
            resume=train.has_checkpoint(run_dir),  # an interrupted run continues
            progress=False,
        )

    def run(self, params: Mapping[str, Any], run_dir: Path) -> dict[str, Any]:
        from microrobot_experiments.training import train

        train.main(self.args(params, run_dir))
        return self.collect(run_dir)

    def is_complete(self, run_dir: Path) -> bool:
        return (run_dir / "model.zip").is_file() and (run_dir / "summary.json").is_file()

    def has_checkpoint(self, run_dir: Path) -> bool:
        """True when an unfinished run can resume from a checkpoint (a stopped sweep says so)."""
        from microrobot_experiments.core.checkpoints import has_checkpoint

        return has_checkpoint(run_dir)

    def collect(self, run_dir: Path) -> dict[str, Any]:
        return summarise_training(run_dir)

    def units(self, params: Mapping[str, Any]) -> int:
        if params.get("smoke"):
            return min(int(params.get("episodes", 1600)), 3)
        return int(params.get("episodes", self.fields()["episodes"]))

    def units_done(self, run_dir: Path) -> int:
        try:
            with open(run_dir / "episodes.csv", "rb") as fh:
                return max(0, sum(1 for _ in fh) - 1)
        except OSError:
            return 0


def summarise_training(run_dir: Path, window: int = 50) -> dict[str, Any]:
    """Summary of a finished training: wall time and the learning curve's first and last windows.

    ``return_first`` / ``return_last``: mean episode return over the first / last ``window``
    episodes (the first is nearly random play, epsilon ~ 1); ``*_per_decision``: the same divided by
    the episode length, which makes runs with different decision intervals comparable (for R2 it is
    the mean cos(theta_h)); ``gain_last``: mean final gain of the last window.
    """
    import numpy as np

    from microrobot_env import io as mrio
    from microrobot_experiments.core import stats

    summary = mrio.read_json(run_dir / "summary.json")
    rows = mrio.read_csv(run_dir / "episodes.csv")
    ret = np.array([float(r["episode_return"]) for r in rows])
    length = np.array([float(r["length"]) for r in rows])
    gain = np.array([float(r["gain"]) for r in rows])
    w = max(1, min(window, len(rows) // 2 or 1))
    per = ret / np.maximum(length, 1.0)

    def stat(x):
        m, s = stats.mean_sem(x)
        return round(m, 6), (round(s, 6) if math.isfinite(s) else None)

    (rf, _), (rl, _) = stat(ret[:w]), stat(ret[-w:])
    (pf, pfs), (pl, pls) = stat(per[:w]), stat(per[-w:])
    return {
        "episodes": int(summary["episodes"]),
        "wall_s": round(float(summary["wall_s"]), 3),
        "return_first": rf,
        "return_last": rl,
        "per_decision_first": pf,
        "per_decision_first_sem": pfs,
        "per_decision_last": pl,
        "per_decision_last_sem": pls,
        "gain_last": stat(gain[-w:])[0],
        "window": w,
    }


TASKS: dict[str, str] = {
    "train": "microrobot_experiments.sweeps.tasks:TrainTask",
    "fig20_tau0_train": "microrobot_experiments.figures.fig20_tau0_sweep:Tau0TrainTask",
    "fig17_inference": "microrobot_experiments.figures.fig17_21_inference:InferenceTask",
    "benchmark_train": "microrobot_experiments.benchmark.methods:BenchTrainTask",
}
"""The registry of the tasks a sweep may run: the project's own, by name (the value says where
each is defined). A grid names one of these; nothing else is imported or called."""


MOVED_TASKS: dict[str, str] = {
    "microrobot_experiments.sweep_tasks:TrainTask": "train",
    "microrobot_experiments.fig20_tau0_sweep:Tau0TrainTask": "fig20_tau0_train",
    "microrobot_experiments.fig17_21_inference:InferenceTask": "fig17_inference",
    "microrobot_experiments.benchmark_methods:BenchTrainTask": "benchmark_train",
}
"""The ``"module:attr"`` spellings of grids written before the package was grouped into
subpackages, and the registered task each names."""


def load_task(spec: str) -> Task:
    """The registered task ``spec`` (a name of :data:`TASKS`, or the ``"module:attr"`` it stands
    for); ``ValueError`` listing the registered names for anything else."""
    spec = MOVED_TASKS.get(spec, spec)
    target = TASKS.get(spec) or (spec if spec in TASKS.values() else None)
    if target is None:
        raise ValueError(
            f"task={spec!r} is not allowed: a sweep runs only the project's registered tasks: "
            f"{', '.join(map(repr, TASKS))}"
        )
    mod, _, attr = target.partition(":")
    task = getattr(importlib.import_module(mod), attr)()
    missing = [m for m in ("fields", "run", "is_complete", "collect") if not hasattr(task, m)]
    if missing:  # a registry entry that is not a task is a bug of this package
        raise TypeError(f"registered task {spec!r} lacks {', '.join(missing)}")
    return task
