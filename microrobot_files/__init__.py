"""Result files: the one writer policy of :mod:`microrobot_env`, :mod:`sdpd` and the experiments.

Both packages (and the figure scripts through them) write every result file here, so a table written
by the environment's evaluation and one written by the particle solver follow the same rules.
Nothing here imports either package: it sits below both.

Atomic and durable. :func:`atomic_open` writes to a temporary file in the target's own folder (a
unique name from ``tempfile.mkstemp``, so concurrent writers never collide), flushes and fsyncs it,
gives it the permissions a plain ``open()`` would, moves it into place with ``os.replace`` (atomic
on POSIX and Windows) and fsyncs the folder: after a crash the target holds the old or the new
content, never a mixture, and a completed write survives a power cut. ``previous=`` keeps the file
being replaced under another name (checkpoints keep the one before the newest).

One rule for non-finite numbers. JSON has no NaN or infinity (Python's ``json`` writes the non-
standard ``NaN``, which many readers refuse): NaN is ``null`` ("no value") and infinities keep their
sign as the strings ``"inf"`` / ``"-inf"``. CSV fields are text: NaN and infinities are written
``nan``, ``inf``, ``-inf``, which ``float()`` reads back, and None (no value) is an empty field. The
readers of :mod:`microrobot_env.io` refuse all of them where a number must be finite, naming the
file and the column. :func:`jsonable` applies the rule to nested data (numpy arrays and scalars
become lists and numbers, dataclasses dicts with their type name, paths strings); :func:`csv_cell`
to one CSV field.

Provenance. :func:`git_commit` is the commit of the checkout that wrote a file.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import subprocess
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

__all__ = [
    "atomic_open",
    "atomic_write_bytes",
    "atomic_write_text",
    "csv_cell",
    "default_file_mode",
    "fsync_dir",
    "fsync_file",
    "git_commit",
    "json_text",
    "jsonable",
]


def default_file_mode() -> int:
    """The permissions open() gives a new file under the current umask (mkstemp's are 0600)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def fsync_dir(folder: str | os.PathLike[str]) -> None:
    """fsync a folder, so that renames and new files in it are durable (a no-op where folders
    cannot be opened, as on Windows)."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def fsync_file(path: str | os.PathLike[str]) -> None:
    """Flush a file that was written by appending (an XYZ trajectory) to the disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_open(
    path: str | os.PathLike[str],
    mode: str = "w",
    *,
    previous: str | os.PathLike[str] | None = None,
) -> Iterator[IO[Any]]:
    """Open a temporary sibling of ``path`` for writing; replace ``path`` with it on success.

    previous: if given and path exists, the old file is moved there first (replacing what was
    there); between the two moves a crash leaves the old file under ``previous`` and the new one
    complete in the temporary file, never a half-written ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, default_file_mode())
        if previous is not None and path.exists():
            os.replace(path, previous)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    fsync_dir(path.parent)


def atomic_write_bytes(
    path: str | os.PathLike[str], data: bytes, *, previous: str | os.PathLike[str] | None = None
) -> Path:
    """Write ``data`` to ``path`` atomically and durably (see :func:`atomic_open`); the path."""
    with atomic_open(path, "wb", previous=previous) as fh:
        fh.write(data)
    return Path(path)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """:func:`atomic_write_bytes` of UTF-8 text."""
    return atomic_write_bytes(path, text.encode())


def _non_finite(x: float) -> str | None:
    return None if math.isnan(x) else ("inf" if x > 0 else "-inf")


def jsonable(x: Any) -> Any:
    """``x`` as plain JSON data, with the module's rule for non-finite numbers."""
    if isinstance(x, Mapping):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.generic):
        return jsonable(x.item())
    if isinstance(x, float) and not math.isfinite(x):
        return _non_finite(x)
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {"type": type(x).__name__, **jsonable(dataclasses.asdict(x))}
    if isinstance(x, type):
        return f"{x.__module__}.{x.__qualname__}"
    if isinstance(x, Path):
        return str(x)
    if x is None or isinstance(x, bool | int | float | str):
        return x
    return repr(x)


def json_text(data: Any, indent: int | None = 2) -> str:
    """``data`` as strict JSON text (:func:`jsonable`; no ``NaN`` can slip through), a newline
    at the end."""
    return json.dumps(jsonable(data), indent=indent, allow_nan=False) + "\n"


def csv_cell(x: Any, float_format: Callable[[float], str] = repr) -> str:
    """One CSV field: a finite float by ``float_format`` (``repr``: round-trip exact), NaN and
    infinities ``nan`` / ``inf`` / ``-inf``, None empty, anything else ``str``."""
    if x is None:
        return ""
    if isinstance(x, float | np.floating):
        x = float(x)
        return float_format(x) if math.isfinite(x) else repr(x)
    return str(x)


def git_commit(cwd: str | os.PathLike[str], paths: tuple[str, ...] = ()) -> str:
    """HEAD commit of the repository at ``cwd``, with ``+dirty`` when tracked files under
    ``paths`` (relative to the repository root; none: the whole tree) differ from it;
    ``unknown`` outside git."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=cwd, capture_output=True, text=True, check=True
        ).stdout.strip()
        top = subprocess.run(
            ["git", "rev-parse", "--show-toplevel"], cwd=cwd, capture_output=True, text=True,
            check=True,
        ).stdout.strip()  # fmt: skip
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", *paths],
            cwd=top, capture_output=True, text=True, check=True,
        ).stdout.strip()  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")
