"""Sweep grids: validation of a grid (a dict, JSON text or a JSON file) and its expansion into
runs, each with its folder name and parameters. See :mod:`microrobot_experiments.sweeps.sweep` for
the
format."""

from __future__ import annotations

import itertools
import json
import os
import re
import string
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from microrobot_experiments.sweeps.tasks import Task, load_task

__all__ = ["GRID_KEYS", "NAME_RE", "RunSpec", "Sweep", "parse_grid"]

GRID_KEYS = ("name", "task", "base", "grid", "run_name", "description")
NAME_RE = re.compile(r"[A-Za-z0-9_.\-]+")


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
