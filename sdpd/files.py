"""Writing result files: one atomic, durable writer, one JSON and one CSV writer with one policy
for non-finite numbers, and the git commit that produced a file.

Atomic and durable. `atomic_write_bytes` writes to a temporary file in the target's own folder
(a unique name from `tempfile.mkstemp`, so concurrent writers never collide), flushes and fsyncs
it, moves it into place with `os.replace` (atomic on POSIX) and fsyncs the folder, so that after
a crash the target holds either the old or the new content, never a mixture, and a completed
write survives a power cut. `previous=` keeps the file being replaced under another name
(checkpoints keep the one before the newest).

Non-finite numbers. JSON has no NaN or infinity (Python's `json` writes the non-standard
`NaN`, which many readers refuse), so every NaN or +-inf float becomes `null` in JSON and an
empty field in CSV: "not a number" reads back as missing, in every tool. `json_safe` applies
the policy to nested dicts, lists, tuples and numpy scalars and arrays.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import subprocess
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "default_file_mode",
    "fsync_dir",
    "fsync_file",
    "atomic_write_bytes",
    "atomic_write_text",
    "json_safe",
    "write_json",
    "csv_text",
    "write_csv",
    "git_commit",
]


def default_file_mode() -> int:
    """The permissions open() gives a new file under the current umask (mkstemp's are 0600)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def fsync_dir(folder: str | os.PathLike[str]) -> None:
    """fsync a folder, so that renames and new files in it are durable (a no-op where folders
    cannot be opened, as on Windows)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def fsync_file(path: str | os.PathLike[str]) -> None:
    """Flush a file that was written by appending (an XYZ trajectory) to the disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write_bytes(
    path: str | os.PathLike[str], data: bytes, *, previous: str | os.PathLike[str] | None = None
) -> Path:
    """Write bytes to path atomically and durably (module docstring); returns the path.

    previous: if given and path exists, the old file is moved there first (replacing what was
    there); between the two moves a crash leaves the old file under `previous` and the new one
    complete in the temporary file, never a half-written `path`. The file gets the permissions
    a plain open() would give it.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, default_file_mode())
        if previous is not None and path.exists():
            os.replace(path, previous)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    fsync_dir(path.parent)
    return path


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """`atomic_write_bytes` of UTF-8 text."""
    return atomic_write_bytes(path, text.encode())


def json_safe(obj: Any) -> Any:
    """A copy of obj that `json.dumps(..., allow_nan=False)` accepts: non-finite floats become
    None, numpy scalars and arrays plain numbers and lists, tuples lists."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def write_json(path: str | os.PathLike[str], obj: Any, *, indent: int | None = 1) -> Path:
    """Write obj as strict JSON (non-finite numbers as null), atomically, ending in a newline."""
    text = json.dumps(json_safe(obj), indent=indent, allow_nan=False)
    return atomic_write_text(path, text + "\n")


def _cell(x: Any) -> str:
    if isinstance(x, (float, np.floating)):
        return f"{x:.6g}" if math.isfinite(x) else ""
    return str(x)


def csv_text(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """CSV of the rows: floats to 6 significant digits, non-finite numbers as empty fields."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(list(header))
    for r in rows:
        w.writerow([_cell(x) for x in r])
    return buf.getvalue()


def write_csv(
    path: str | os.PathLike[str], header: Sequence[str], rows: Iterable[Sequence[Any]]
) -> Path:
    """`csv_text`, written atomically."""
    return atomic_write_text(path, csv_text(header, rows))


def git_commit(
    cwd: str | os.PathLike[str] | None = None,
    paths: tuple[str, ...] = ("sdpd", "microrobot_experiments/sdpd_jobs/gait_table.py"),
) -> str:
    """HEAD commit of the repository at cwd (default: this package's), with '+dirty' when
    tracked files under paths (relative to the repository root) differ from it; 'unknown'
    outside git."""
    cwd = cwd or Path(__file__).resolve().parent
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
