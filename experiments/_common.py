"""Helpers shared by the training and figure scripts: a command line built from an `Args`
dataclass (field docstrings become the help text), atomic file writes, provenance (package
versions, git commit) and small statistics."""

from __future__ import annotations

import argparse
import ast
import csv
import dataclasses
import inspect
import io
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import types
import typing
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T")
REPO = Path(__file__).resolve().parents[1]


# ---- command line -------------------------------------------------------------------------------
def field_docs(cls: type) -> dict[str, str]:
    """Attribute docstrings of a dataclass (the string literal under each field)."""
    try:
        tree = ast.parse(inspect.getsource(cls))
    except (OSError, TypeError):
        return {}
    body = tree.body[0].body  # type: ignore[attr-defined]
    docs = {}
    for node, nxt in zip(body, body[1:], strict=False):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(nxt, ast.Expr)
            and isinstance(nxt.value, ast.Constant)
            and isinstance(nxt.value.value, str)
        ):
            docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def _parser_for(tp: Any) -> tuple[Any, dict[str, Any]]:
    """argparse `type` and extra kwargs for an annotation (after `from __future__` evaluation)."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        inner = [a for a in args if a is not type(None)]
        conv, extra = _parser_for(inner[0])

        def optional(text: str, conv: Any = conv) -> Any:
            return None if text.lower() == "none" else conv(text)

        return optional, extra
    if origin is typing.Literal:
        return type(args[0]), {"choices": list(args)}
    if origin in (tuple, list, Sequence):
        return args[0] if args and args[0] is not Ellipsis else str, {"nargs": "+"}
    return tp, {}


def parse_args(cls: type[T], argv: Sequence[str] | None = None, description: str = "") -> T:
    """Parse `argv` into the dataclass `cls`: one `--kebab-case` option per field."""
    docs = field_docs(cls)
    hints = typing.get_type_hints(cls)
    parser = argparse.ArgumentParser(
        description=description or (cls.__doc__ or ""),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    for f in dataclasses.fields(cls):
        flag = "--" + f.name.replace("_", "-")
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
        tp = hints[f.name]
        if tp is bool:
            parser.add_argument(
                flag,
                action=argparse.BooleanOptionalAction,
                default=default,
                help=docs.get(f.name, ""),
            )
            continue
        conv, extra = _parser_for(tp)
        parser.add_argument(flag, type=conv, default=default, help=docs.get(f.name, ""), **extra)
    ns = parser.parse_args(argv)
    values = {}
    for f in dataclasses.fields(cls):
        v = getattr(ns, f.name)
        if isinstance(v, list) and typing.get_origin(hints[f.name]) is tuple:
            v = tuple(v)
        values[f.name] = v
    return cls(**values)


# ---- files --------------------------------------------------------------------------------------
def atomic_write_bytes(path: Path | str, data: bytes) -> None:
    """Write `data` to a temporary file next to `path`, then rename it over `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: Path | str, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def _jsonable(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None if math.isnan(x) else ("inf" if x > 0 else "-inf")
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {"type": type(x).__name__, **_jsonable(dataclasses.asdict(x))}
    if isinstance(x, type):
        return f"{x.__module__}.{x.__qualname__}"
    if x is None or isinstance(x, bool | int | float | str):
        return x
    return repr(x)


def write_json(path: Path | str, obj: Any) -> None:
    atomic_write_text(path, json.dumps(_jsonable(obj), indent=2) + "\n")


def write_csv(path: Path | str, rows: Iterable[Mapping[str, Any]]) -> None:
    rows = list(rows)
    buf = io.StringIO()
    if rows:
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    atomic_write_text(path, buf.getvalue())


def read_csv(path: Path | str) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# ---- provenance ---------------------------------------------------------------------------------
def package_versions() -> dict[str, str]:
    from importlib import metadata

    out = {"python": platform.python_version()}
    for name in ("numpy", "numba", "torch", "stable-baselines3", "gymnasium", "matplotlib"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def git_commit() -> dict[str, Any]:
    def run(*cmd: str) -> str:
        return subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, check=False).stdout

    commit = run("git", "rev-parse", "HEAD").strip() or "unknown"
    dirty = bool(run("git", "status", "--porcelain", "--untracked-files=no").strip())
    return {"commit": commit, "dirty": dirty}


def command_line() -> str:
    return " ".join(["python", "-m", _module_name(), *sys.argv[1:]])


def _module_name() -> str:
    main = sys.modules.get("__main__")
    spec = getattr(main, "__spec__", None)
    return spec.name if spec is not None else Path(sys.argv[0]).stem


# ---- statistics ---------------------------------------------------------------------------------
def mean_sem(values: Sequence[float]) -> tuple[float, float]:
    """Mean and standard error (ddof=1) of the mean; sem is nan for fewer than two values."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return math.nan, math.nan
    sem = float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else math.nan
    return float(x.mean()), sem


def moving_average(x: Sequence[float], window: int) -> np.ndarray:
    """Trailing moving average (window shrinks at the start), as used for learning curves."""
    x = np.asarray(x, dtype=float)
    if window <= 1 or x.size == 0:
        return x
    c = np.cumsum(np.insert(x, 0, 0.0))
    out = np.empty_like(x)
    for i in range(x.size):
        lo = max(0, i + 1 - window)
        out[i] = (c[i + 1] - c[lo]) / (i + 1 - lo)
    return out
