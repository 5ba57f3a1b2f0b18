"""Run a grid of independent runs (trainings by default), skip the complete ones, collect a table.

    microrobot-sweep --grid sweeps/fig20.json                 # local processes
    microrobot-sweep --grid sweeps/fig20.json --workers 1     # one core
    microrobot-sweep --grid sweeps/fig20.json --ray-local     # a local Ray instance
    microrobot-sweep --grid sweeps/fig20.json --ray-address auto   # a Ray cluster

A grid is a JSON file (or the same dict in Python, :func:`run_sweep`)::

    {
      "name": "fig20",                         # the sweep; names the results table
      "task": "train",                         # "train" (microrobot-train) or "module:attr"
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
"""

from __future__ import annotations

import dataclasses
import importlib
import itertools
import json
import math
import os
import re
import string
import sys
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

REPO = Path(__file__).resolve().parents[1]
GRID_KEYS = ("name", "task", "base", "grid", "run_name", "description")
NAME_RE = re.compile(r"[A-Za-z0-9_.\-]+")
STATUSES = ("ran", "skipped", "failed")


# ---- tasks --------------------------------------------------------------------------------------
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


#: Arguments of microrobot_experiments.train that the sweep sets itself.
TRAIN_RESERVED = ("name", "runs_dir", "resume", "progress")


class TrainTask:
    """One ``microrobot-train`` run (paper protocol unless the grid overrides arguments)."""

    def fields(self) -> dict[str, Any]:
        from microrobot_experiments.train import Args

        out = {}
        for f in dataclasses.fields(Args):
            if f.name in TRAIN_RESERVED:
                continue
            out[f.name] = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
        return out

    def args(self, params: Mapping[str, Any], run_dir: Path):
        from microrobot_experiments import train

        kw = {k: tuple(v) if isinstance(v, list) else v for k, v in params.items()}
        return train.Args(
            **kw, name=run_dir.name, runs_dir=str(run_dir.parent), resume=True, progress=False
        )

    def run(self, params: Mapping[str, Any], run_dir: Path) -> dict[str, Any]:
        from microrobot_experiments import train

        train.main(self.args(params, run_dir))
        return self.collect(run_dir)

    def is_complete(self, run_dir: Path) -> bool:
        return (run_dir / "model.zip").is_file() and (run_dir / "summary.json").is_file()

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
    from microrobot_experiments import stats

    summary = json.loads((run_dir / "summary.json").read_text())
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


TASKS: dict[str, Callable[[], Task]] = {"train": TrainTask}


def load_task(spec: str) -> Task:
    """``"train"`` or ``"package.module:attr"`` (a Task instance, or a class/factory of one)."""
    if spec in TASKS:
        return TASKS[spec]()
    mod, sep, attr = spec.partition(":")
    if not sep or not mod or not attr:
        raise ValueError(
            f"task={spec!r} is not allowed: use {', '.join(map(repr, TASKS))} or 'module:attr'"
        )
    try:
        obj = getattr(importlib.import_module(mod), attr)
    except (ImportError, AttributeError) as err:
        raise ValueError(f"task={spec!r} cannot be loaded: {err}") from None
    task = obj() if isinstance(obj, type) or not hasattr(obj, "run") else obj
    missing = [m for m in ("fields", "run", "is_complete", "collect") if not hasattr(task, m)]
    if missing:
        raise ValueError(f"task={spec!r} is not a sweep task: it lacks {', '.join(missing)}")
    return task


# ---- grids --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunSpec:
    """One point of a grid: the run's folder name and its parameters (base + grid values)."""

    name: str
    params: dict[str, Any]
    point: dict[str, Any]
    """The grid values alone (the columns of the results table)."""


@dataclass(frozen=True)
class Sweep:
    name: str
    task: str
    runs: tuple[RunSpec, ...]


def _bad(msg: str) -> ValueError:
    return ValueError(f"malformed sweep grid: {msg}")


def _check_value(key: str, value: Any, default: Any) -> None:
    """Light type check against the task's default (bool/int/float/str/sequence/None)."""
    ok = True
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, int) and default is not None:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(default, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif isinstance(default, str):
        ok = isinstance(value, str)
    elif isinstance(default, (tuple, list)):
        ok = isinstance(value, (tuple, list))
    if not ok:
        raise _bad(
            f"{key}={value!r} has the wrong type: the task's default is {default!r} "
            f"({type(default).__name__})"
        )


def _default_template(keys: Sequence[str]) -> str:
    return "_".join(f"{k}{{{k}}}" for k in keys)


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def parse_grid(spec: Mapping[str, Any] | str | os.PathLike, task: Task | None = None) -> Sweep:
    """Validate a grid (dict, JSON text or JSON file) and expand it into runs; ValueError if bad."""
    if isinstance(spec, (str, os.PathLike)):
        text = str(spec)
        if not text.lstrip().startswith("{"):
            path = Path(spec)
            if not path.is_file():
                raise _bad(f"{text!r} is neither a JSON object nor an existing file")
            text = path.read_text()
        try:
            spec = json.loads(text)
        except json.JSONDecodeError as err:
            raise _bad(f"not valid JSON ({err})") from None
    if not isinstance(spec, Mapping):
        raise _bad(f"expected a dict (JSON object), got {type(spec).__name__}")
    unknown = sorted(set(spec) - set(GRID_KEYS))
    if unknown:
        raise _bad(f"unknown keys {unknown}; allowed: {', '.join(GRID_KEYS)}")
    name = spec.get("name")
    if not isinstance(name, str) or not NAME_RE.fullmatch(name):
        raise _bad(f"name={name!r}: give the sweep a name of letters, digits, '_', '-', '.'")
    task_name = spec.get("task", "train")
    if not isinstance(task_name, str):
        raise _bad(f"task={task_name!r}: must be a string")
    task = task or load_task(task_name)
    fields = task.fields()
    base = spec.get("base", {})
    if not isinstance(base, Mapping):
        raise _bad(f"base={base!r}: must be a dict of run arguments")
    grids = spec.get("grid")
    if isinstance(grids, Mapping):
        grids = [grids]
    if not isinstance(grids, list) or not grids or not all(isinstance(g, Mapping) for g in grids):
        raise _bad("grid must be a non-empty dict of lists (or a list of such dicts)")
    for key, value in base.items():
        if key not in fields:
            raise _bad(f"base has unknown argument {key!r}; the task accepts: {', '.join(fields)}")
        _check_value(f"base.{key}", value, fields[key])
    points: list[dict[str, Any]] = []
    keys_seen: list[str] = []
    for gi, grid in enumerate(grids):
        if not grid:
            raise _bad(f"grid[{gi}] is empty")
        for key, values in grid.items():
            if key not in fields:
                raise _bad(
                    f"grid has unknown argument {key!r}; the task accepts: {', '.join(fields)}"
                )
            if key in base:
                raise _bad(f"{key!r} is both in base and in grid: give it in one place")
            if not isinstance(values, list) or not values:
                raise _bad(f"grid[{key!r}]={values!r}: must be a non-empty list of values")
            for v in values:
                _check_value(f"grid.{key}", v, fields[key])
            if key not in keys_seen:
                keys_seen.append(key)
        for combo in itertools.product(*grid.values()):
            points.append(dict(zip(grid.keys(), combo, strict=True)))
    template = spec.get("run_name") or f"{name}_{_default_template(keys_seen)}"
    if not isinstance(template, str):
        raise _bad(f"run_name={template!r}: must be a format string such as 'x_seed{{seed}}'")
    used = {f[1] for f in string.Formatter().parse(template) if f[1] is not None}
    runs, names = [], set()
    for point in points:
        params = {**base, **point}
        values = {**{k: "" for k in keys_seen}, **{k: _fmt(v) for k, v in params.items()}}
        missing = sorted(used - set(values))
        if missing:
            raise _bad(f"run_name={template!r} uses {missing}, which are not run arguments")
        run_name = template.format(**values)
        if not NAME_RE.fullmatch(run_name):
            raise _bad(f"run name {run_name!r} (from run_name={template!r}) has bad characters")
        if run_name in names:
            raise _bad(
                f"two runs are both named {run_name!r}: put every grid key in run_name={template!r}"
            )
        names.add(run_name)
        runs.append(RunSpec(run_name, params, point))
    return Sweep(name, task_name, tuple(runs))


# ---- execution ----------------------------------------------------------------------------------
def _limit_threads() -> None:
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if str(REPO) not in sys.path:
        sys.path.insert(0, str(REPO))


def execute(task_name: str, params: dict[str, Any], run_dir: str) -> dict[str, Any]:
    """Run one point in this process (the body of every backend's worker); never raises."""
    _limit_threads()
    t0 = time.perf_counter()
    try:
        task = load_task(task_name)
        out = task.run(params, Path(run_dir))
        return {"status": "ran", "elapsed_s": round(time.perf_counter() - t0, 3), **out}
    except Exception as err:  # a failed run is reported, not fatal to the sweep
        return {
            "status": "failed",
            "elapsed_s": round(time.perf_counter() - t0, 3),
            "error": f"{type(err).__name__}: {err}",
            "traceback": traceback.format_exc(limit=8),
        }


class _Progress:
    """Two bars: runs finished (with ran/skipped/failed counts) and work units of the sweep."""

    def __init__(self, sweep: Sweep, task: Task, runs_dir: Path, todo: list[RunSpec],
                 n_skipped: int, enabled: bool) -> None:
        self.task, self.runs_dir, self.todo = task, runs_dir, todo
        self.counts = {"ran": 0, "skipped": n_skipped, "failed": 0}
        self.enabled = enabled
        self.has_units = hasattr(task, "units") and hasattr(task, "units_done")
        if not enabled:
            return
        from tqdm.auto import tqdm

        self.runs_bar = tqdm(total=len(sweep.runs), initial=n_skipped, unit="run",
                             desc=f"{sweep.name} runs", dynamic_ncols=True, position=0)
        self.units_total = sum(task.units(r.params) for r in todo) if self.has_units else 0
        self.units_bar = None
        if self.has_units and todo:
            self.units_bar = tqdm(total=self.units_total, unit="ep", desc="episodes",
                                  dynamic_ncols=True, position=1)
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


def _run_inline(jobs, progress: _Progress, on_result) -> None:
    """``workers=1``: one run after the other in this process (no start-up cost per worker)."""
    for job in jobs:
        on_result(job[0], execute(*job[1:]))


def _run_local(jobs, workers: int, progress: _Progress, on_result) -> None:
    import concurrent.futures as cf
    import multiprocessing as mp

    _limit_threads()  # inherited by the spawned workers
    # spawn: no torch/numba state is forked; each worker imports what its task needs.
    pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"))
    futures = {pool.submit(execute, *job[1:]): job[0] for job in jobs}
    pending = set(futures)
    try:
        while pending:
            done, pending = cf.wait(pending, timeout=1.0, return_when=cf.FIRST_COMPLETED)
            for fut in done:
                on_result(futures[fut], fut.result())
            progress.poll()
    except BaseException:
        # Ctrl-C: drop the queued runs at once; runs in progress keep their checkpoints and
        # resume on the next call.
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


def _run_ray(jobs, address: str | None, workers: int, upload: bool, progress: _Progress,
             on_result) -> None:
    try:
        import ray
    except ImportError:
        raise ValueError(
            "Ray is not installed: pip install -e '.[ray]' (or drop --ray-address/--ray-local)"
        ) from None
    env = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    runtime_env: dict[str, Any] = {"env_vars": env}
    if upload:
        runtime_env["working_dir"] = str(REPO)
        runtime_env["excludes"] = ["runs/", ".git/", "**/__pycache__/", "results/*.npz"]
    else:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")]))
    started = False
    if not ray.is_initialized():
        kw: dict[str, Any] = dict(runtime_env=runtime_env, log_to_driver=False,
                                  configure_logging=False)
        if address:
            ray.init(address=address, **kw)
        else:  # a single-node Ray instance owned by this process
            ray.init(num_cpus=workers, include_dashboard=False, **kw)
        started = True
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(execute)
        refs = {remote.remote(*job[1:]): job[0] for job in jobs}
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1, timeout=1.0)
            for ref in ready:
                on_result(refs.pop(ref), ray.get(ref))
            progress.poll()
    finally:
        if started:
            ray.shutdown()


def run_sweep(
    grid: Mapping[str, Any] | str | os.PathLike,
    runs_dir: str | os.PathLike = "runs",
    workers: int = 0,
    ray_address: str | None = None,
    ray_local: bool = False,
    ray_upload: bool = False,
    out: str | os.PathLike | None = None,
    progress: bool = True,
    dry_run: bool = False,
) -> list[dict[str, Any]]:
    """Run every incomplete run of ``grid``, collect all runs into a table; return its rows."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise ValueError(f"workers={workers!r} is not allowed: use an integer >= 0 (0: per core)")
    if ray_address and ray_local:
        raise ValueError("give --ray-address or --ray-local, not both")
    sweep = parse_grid(grid)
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
        rows[name] = result
        if result["status"] == "failed":
            failures.append(f"{name}: {result['error']}")
        bar.finished(result["status"])

    jobs = [(r.name, sweep.task, dict(r.params), str(runs_dir / r.name)) for r in todo]
    t0 = time.perf_counter()
    try:
        if jobs and (ray_address or ray_local):
            _run_ray(jobs, ray_address, workers, ray_upload, bar, on_result)
        elif jobs and min(workers, len(jobs)) == 1:
            _run_inline(jobs, bar, on_result)
        elif jobs:
            _run_local(jobs, min(workers, len(jobs)), bar, on_result)
    finally:
        bar.close()
        table = [_row(by_name[n], rows[n]) for n in by_name if n in rows]
        out_path = Path(out) if out else runs_dir / f"{sweep.name}_sweep.csv"
        _write_table(out_path, table, sweep, time.perf_counter() - t0)
    for f in failures:
        print(f"FAILED {f}", file=sys.stderr)
    return table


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
    write_json(path.with_suffix(".json"), {
        "sweep": sweep.name, "task": sweep.task, "n_runs": len(sweep.runs), **counts,
        "wall_s": round(wall, 3), "rows": rows,
    })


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
        args.grid, args.runs_dir, args.workers, args.ray_address or None, args.ray_local,
        args.ray_upload, args.out or None, args.progress, args.dry_run,
    )
    return 1 if any(r.get("status") == "failed" for r in rows) else 0


def cli_main(argv: list[str] | None = None) -> int:
    """Console script ``microrobot-sweep``."""
    # Import ourselves by module name, so workers (spawned processes, Ray) unpickle
    # microrobot_experiments.sweep.execute rather than a function of __main__.
    from microrobot_experiments import cli
    from microrobot_experiments import sweep as _sweep

    return cli.run(_sweep.main, _sweep.Args, argv)


if __name__ == "__main__":
    sys.exit(cli_main())
