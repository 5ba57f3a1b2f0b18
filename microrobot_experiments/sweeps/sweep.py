"""Run a grid of independent runs (trainings by default), skip the complete ones, collect a table.

    microrobot-sweep --grid sweeps/fig20.json                 # local processes
    microrobot-sweep --grid sweeps/fig20.json --workers 1     # one core
    microrobot-sweep --grid sweeps/fig20.json --ray-local     # a local Ray instance
    microrobot-sweep --grid sweeps/fig20.json --ray-address auto   # a Ray cluster

A grid is a JSON file (or the same dict in Python, :func:`run_sweep`)::

    {
      "name": "fig20",                         # the sweep; names the results table
      "task": "train",                         # a registered task (sweep_tasks.TASKS)
      "base": {"reward": "R2", "episodes": 400},          # fixed arguments of every run
      "grid": {"n_memory": [2, 4], "seed": [0, 1, 2]},    # cartesian product (or a list of such)
      "run_name": "fig20_NT{n_memory}_seed{seed}"         # optional; default from the grid keys
    }

Every run writes its own ``runs/<run_name>/`` exactly as the task does alone (for ``train``: what
``microrobot-train`` writes). A run whose folder is complete (``train``: ``model.zip``
and ``summary.json``) is skipped and only collected, so an interrupted sweep picks up where it
stopped; a run interrupted half-way resumes from its newest checkpoint (``train --resume``).

Backends: by default a pool of local worker processes (``--workers``, one per core; with one
worker, or one run to do, the runs go one after the other in this process), or Ray
(``--ray-address`` for a running cluster, ``--ray-local`` to start a single-node Ray instance in
this process; Ray is the optional extra ``pip install -e ".[ray]"``). On a cluster, ``runs_dir``
must be on a file system the nodes share, and the repository importable on every node
(``--ray-upload`` ships it as the job's working directory). The progress display counts runs and,
for trainings, the episodes of the whole sweep (read from each run's ``episodes.csv``).

The table (``--out``, default ``<runs_dir>/<name>_sweep.csv`` and ``.json``) has one row per run:
its grid values, ``status`` (``ran``, ``skipped`` = already complete, ``failed``), the run's
summary numbers and, for failures, the error.

The code is split by concept: :mod:`~microrobot_experiments.sweeps.tasks` (the tasks and their
registry), :mod:`~microrobot_experiments.sweeps.grid` (grid validation and expansion),
:mod:`~microrobot_experiments.sweeps.backends` (in-process, local pool, Ray) and this module (the
sweep, its results table and the command line); the names of the first three are importable from
here too.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from microrobot_experiments.sweeps.backends import (
    REPO,
    SweepStop,
    execute,
    run_inline,
    run_local,
    run_ray,
)
from microrobot_experiments.sweeps.grid import GRID_KEYS, NAME_RE, RunSpec, Sweep, parse_grid
from microrobot_experiments.sweeps.tasks import (
    TASKS,
    TRAIN_RESERVED,
    Task,
    TrainTask,
    load_task,
    summarise_training,
)

__all__ = [
    "GRID_KEYS",
    "NAME_RE",
    "REPO",
    "STATUSES",
    "TASKS",
    "TRAIN_RESERVED",
    "Args",
    "FigureSweepArgs",
    "RunSpec",
    "Sweep",
    "Task",
    "TrainTask",
    "cli_main",
    "execute",
    "load_task",
    "main",
    "parse_grid",
    "run_sweep",
    "summarise_training",
]

STATUSES = ("ran", "skipped", "failed")


# ---- the sweep: progress, the results table ----------------------------------------------------
class _Progress:
    """Two bars: runs finished (with ran/skipped/failed counts) and work units of the sweep."""

    def __init__(
        self,
        sweep: Sweep,
        task: Task,
        runs_dir: Path,
        todo: list[RunSpec],
        n_skipped: int,
        enabled: bool,
    ) -> None:
        self.task, self.runs_dir, self.todo = task, runs_dir, todo
        self.counts = {"ran": 0, "skipped": n_skipped, "failed": 0}
        self.enabled = enabled
        self.has_units = hasattr(task, "units") and hasattr(task, "units_done")
        if not enabled:
            return
        from tqdm.auto import tqdm

        self.runs_bar = tqdm(
            total=len(sweep.runs),
            initial=n_skipped,
            unit="run",
            desc=f"{sweep.name} runs",
            dynamic_ncols=True,
            position=0,
        )
        self.units_total = sum(task.units(r.params) for r in todo) if self.has_units else 0
        self.units_bar = None
        if self.has_units and todo:
            self.units_bar = tqdm(
                total=self.units_total, unit="ep", desc="episodes", dynamic_ncols=True, position=1
            )
        self._postfix()

    def _postfix(self) -> None:
        self.runs_bar.set_postfix(self.counts)

    def poll(self) -> None:
        if not self.enabled or self.units_bar is None:
            return
        done = sum(
            min(self.task.units_done(self.runs_dir / r.name), self.task.units(r.params))
            for r in self.todo
        )
        self.units_bar.n = done
        self.units_bar.refresh()

    def finished(self, status: str) -> None:
        self.counts[status] += 1
        if self.enabled:
            self.runs_bar.update(1)
            self._postfix()
            self.poll()

    def close(self) -> None:
        if self.enabled:
            self.poll()
            if self.units_bar is not None:
                self.units_bar.close()
            self.runs_bar.close()


def run_sweep(
    grid: Mapping[str, Any] | str | os.PathLike | Sweep,
    runs_dir: str | os.PathLike = "runs",
    workers: int = 0,
    ray_address: str | None = None,
    ray_local: bool = False,
    ray_upload: bool = False,
    out: str | os.PathLike | None = None,
    progress: bool = True,
    dry_run: bool = False,
) -> list[dict[str, Any]]:
    """Run every incomplete run of ``grid`` (a grid, its JSON file, or an expanded :class:`Sweep`
    whose runs the caller named), collect all runs into a table; return its rows."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise ValueError(f"workers={workers!r} is not allowed: use an integer >= 0 (0: per core)")
    if ray_address and ray_local:
        raise ValueError("give --ray-address or --ray-local, not both")
    sweep = grid if isinstance(grid, Sweep) else parse_grid(grid)
    task = load_task(sweep.task)
    runs_dir = Path(runs_dir)
    workers = workers or os.cpu_count() or 1
    by_name = {r.name: r for r in sweep.runs}
    rows: dict[str, dict[str, Any]] = {}
    todo = []
    for r in sweep.runs:
        if task.is_complete(runs_dir / r.name):
            rows[r.name] = {"status": "skipped", **task.collect(runs_dir / r.name)}
        else:
            todo.append(r)
    if dry_run:
        for r in sweep.runs:
            state = "complete" if r.name in rows else "to run"
            print(f"{r.name:40s} {state:9s} {json.dumps(r.point)}")
        return [_row(by_name[n], rows.get(n, {"status": "pending"})) for n in by_name]
    bar = _Progress(sweep, task, runs_dir, todo, len(rows), progress)
    failures: list[str] = []

    def on_result(name: str, result: dict[str, Any]) -> None:
        if result["status"] not in STATUSES:  # stopped, or not started after a stop
            return
        rows[name] = result
        if result["status"] == "failed":
            failures.append(f"{name}: {result['error']}")
        bar.finished(result["status"])

    jobs = [(r.name, sweep.task, dict(r.params), str(runs_dir / r.name)) for r in todo]
    t0 = time.perf_counter()
    code = 0
    try:
        with SweepStop() as stop:
            try:
                if jobs and (ray_address or ray_local):
                    run_ray(jobs, ray_address, workers, ray_upload, bar, on_result, stop)
                elif jobs and min(workers, len(jobs)) == 1:
                    run_inline(jobs, bar, on_result, stop)
                elif jobs:
                    run_local(jobs, min(workers, len(jobs)), bar, on_result, stop)
            except KeyboardInterrupt as err:  # a second signal: stopped at once
                stop.request(int(getattr(err, "code", 130)) - 128)
            code = stop.code if stop.requested else 0
    finally:
        bar.close()
        table = [_row(by_name[n], rows[n]) for n in by_name if n in rows]
        out_path = Path(out) if out else runs_dir / f"{sweep.name}_sweep.csv"
        _write_table(out_path, table, sweep, time.perf_counter() - t0)
    for f in failures:
        print(f"FAILED {f}", file=sys.stderr)
    if code:
        from microrobot_experiments.core.checkpoints import TrainingInterrupted

        raise TrainingInterrupted(_stop_message(sweep, task, runs_dir, rows), code)
    return table


def _stop_message(sweep: Sweep, task: Task, runs_dir: Path, rows: Mapping[str, Any]) -> str:
    """What a stopped sweep left: runs done (this call or before), failed, stopped with a
    checkpoint (they resume), and not started, read from the run folders."""
    done = failed = stopped = 0
    for r in sweep.runs:
        status = rows.get(r.name, {}).get("status")
        if status == "failed":
            failed += 1
        elif status in ("ran", "skipped") or task.is_complete(runs_dir / r.name):
            done += 1
        elif _resumable(task, runs_dir / r.name):
            stopped += 1
    left = len(sweep.runs) - done - failed - stopped
    text = f"sweep {sweep.name} stopped: {done} of {len(sweep.runs)} runs done, "
    if failed:
        text += f"{failed} failed, "
    return text + (
        f"{stopped} stopped with a checkpoint, {left} not started; the table of the finished "
        "runs is written; run the same command again to continue (stopped runs resume from "
        "their checkpoints)"
    )


def _resumable(task: Task, run_dir: Path) -> bool:
    check = getattr(task, "has_checkpoint", None)
    return bool(check(run_dir)) if check is not None else run_dir.is_dir()


def _row(spec: RunSpec, result: Mapping[str, Any]) -> dict[str, Any]:
    row = {"run": spec.name, **spec.point}
    row.update({k: v for k, v in result.items() if k != "traceback"})
    return row


def _write_table(path: Path, rows: list[dict[str, Any]], sweep: Sweep, wall: float) -> None:
    from microrobot_env.io import write_csv, write_json

    cols: list[str] = []
    for r in rows:
        cols.extend(k for k in r if k not in cols)
    write_csv(path.with_suffix(".csv"), [{c: r.get(c, "") for c in cols} for r in rows])
    counts = {s: sum(r.get("status") == s for r in rows) for s in STATUSES}
    write_json(
        path.with_suffix(".json"),
        {
            "sweep": sweep.name,
            "task": sweep.task,
            "n_runs": len(sweep.runs),
            **counts,
            "wall_s": round(wall, 3),
            "rows": rows,
        },
    )


# ---- command line -------------------------------------------------------------------------------
@dataclass
class FigureSweepArgs:
    """Options shared by the figure scripts that run their work as a sweep (Figs. 17/21, 20)."""

    workers: int = 0
    """local worker processes (0: one per core; 1: in this process)"""
    ray_address: str = ""
    """run on this Ray cluster instead of local processes"""
    ray_local: bool = False
    """run on a single-node Ray instance started in this process"""
    runs_dir: str = "runs"
    """parent of the run folders"""
    out_dir: str = "results"
    """where the tables (CSV/JSON) go"""
    fig_dir: str = "runs/figures"
    """where the PNGs go"""
    plot_only: bool = False
    """redraw from the saved tables; compute nothing"""
    smoke: bool = False
    """tiny sizes for tests"""
    progress: bool = True
    """progress bars"""


def run_figure_sweep(grid: dict[str, Any], args: FigureSweepArgs) -> list[dict[str, Any]]:
    """:func:`run_sweep` of a figure script's ``grid`` with its :class:`FigureSweepArgs`; the
    results table goes to ``<runs_dir>/<name>_sweep.csv``."""
    return run_sweep(
        grid,
        args.runs_dir,
        args.workers,
        args.ray_address or None,
        args.ray_local,
        out=Path(args.runs_dir) / f"{grid['name']}_sweep.csv",
        progress=args.progress,
    )


@dataclass
class Args:
    """Run a grid of runs (trainings by default), skipping complete ones; collect a table."""

    grid: str = ""
    """the grid: a JSON file, or the JSON object itself"""
    runs_dir: str = "runs"
    """parent folder of the run folders"""
    workers: int = 0
    """local worker processes (0: one per core; 1: in this process); with --ray-local, Ray's CPUs"""
    ray_address: str = ""
    """run on this Ray cluster ('auto', 'ray://host:10001', ...) instead of local processes"""
    ray_local: bool = False
    """start a single-node Ray instance in this process and run there"""
    ray_upload: bool = False
    """ship the repository to the Ray workers as the job's working_dir"""
    out: str = ""
    """results table (.csv, with a .json twin); default <runs_dir>/<name>_sweep.csv"""
    dry_run: bool = False
    """list the runs and whether each is complete; run nothing"""
    progress: bool = True
    """show progress bars"""


def main(args: Args) -> int:
    if not args.grid:
        raise ValueError("grid='' is not allowed: give --grid FILE.json or a JSON object")
    rows = run_sweep(
        args.grid,
        args.runs_dir,
        args.workers,
        args.ray_address or None,
        args.ray_local,
        args.ray_upload,
        args.out or None,
        args.progress,
        args.dry_run,
    )
    return 1 if any(r.get("status") == "failed" for r in rows) else 0


def cli_main(argv: list[str] | None = None) -> int:
    """Console script ``microrobot-sweep``."""
    # Import ourselves by module name, so workers (spawned processes, Ray) unpickle
    # microrobot_experiments.sweeps.sweep.execute rather than a function of __main__.
    from microrobot_experiments.core import cli
    from microrobot_experiments.sweeps import sweep as _sweep

    return cli.run(_sweep.main, _sweep.Args, argv)


if __name__ == "__main__":
    sys.exit(cli_main())
