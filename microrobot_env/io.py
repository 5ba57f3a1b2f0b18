"""Atomic, durable writes: a result file is either complete or absent, never half-written.

Each writer writes to a uniquely named temporary file in the target's directory, flushes and
fsyncs it, ``os.replace``-s it onto the target (atomic on POSIX and Windows) and fsyncs the
directory, so the rename itself survives a power cut. This module is the one place of the
package (and of the figure scripts) that writes result files.

JSON policy (one for every writer): numpy arrays and scalars become lists and numbers, dataclasses
become dicts with their type name, NaN becomes ``null`` and infinities the strings ``"inf"`` /
``"-inf"`` (JSON has no non-finite numbers; ``null`` reads back as "no value").
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import json
import math
import os
import tempfile
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np

__all__ = [
    "atomic_open",
    "atomic_write_bytes",
    "atomic_write_text",
    "jsonable",
    "read_csv",
    "read_json",
    "write_csv",
    "write_json",
    "write_npz",
]


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary sibling of ``path`` for writing; replace ``path`` with it on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)  # the permissions open() would give (mkstemp's are 0600)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
        fsync_dir(path.parent)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def fsync_dir(folder: str | os.PathLike) -> None:
    """fsync a directory so that a rename into it is durable (a no-op where unsupported)."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    atomic_write_bytes(path, text.encode())


def jsonable(x: Any) -> Any:
    """``x`` as plain JSON data, with the module's policy for numpy, dataclasses and NaN."""
    if isinstance(x, Mapping):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.generic):
        return jsonable(x.item())
    if isinstance(x, float) and not math.isfinite(x):
        return None if math.isnan(x) else ("inf" if x > 0 else "-inf")
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {"type": type(x).__name__, **jsonable(dataclasses.asdict(x))}
    if isinstance(x, type):
        return f"{x.__module__}.{x.__qualname__}"
    if isinstance(x, Path):
        return str(x)
    if x is None or isinstance(x, bool | int | float | str):
        return x
    return repr(x)


def write_json(path: str | os.PathLike, data: Any) -> None:
    """Write ``data`` as indented JSON (see the module's policy), atomically."""
    atomic_write_text(path, json.dumps(jsonable(data), indent=2) + "\n")


def write_csv(
    path: str | os.PathLike, rows: Iterable[Any], header: Sequence[str] | None = None
) -> None:
    """Write a CSV atomically: ``rows`` of mappings (header from the first row), or of sequences
    under an explicit ``header`` (floats written with ``repr``, i.e. round-trip exact)."""
    buf = io.StringIO()
    if header is None:
        rows = list(rows)
        if rows:
            writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
            writer.writeheader()
            writer.writerows(rows)
    else:
        buf.write(",".join(header) + "\n")
        for row in rows:
            buf.write(",".join(_cell(x) for x in row) + "\n")
    atomic_write_text(path, buf.getvalue())


def read_json(path: str | os.PathLike) -> Any:
    """The JSON data of a file."""
    with open(path) as fh:
        return json.load(fh)


def read_csv(path: str | os.PathLike) -> list[dict[str, str]]:
    """Rows of a CSV file as dicts of strings."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _cell(x: Any) -> str:
    if isinstance(x, (float, np.floating)):
        return repr(float(x))
    return str(x)


def write_npz(path: str | os.PathLike, arrays: Mapping[str, Any]) -> None:
    """Write a mapping of name to array as a compressed ``.npz``, atomically."""
    with atomic_open(path, "wb") as fh:
        np.savez_compressed(fh, **arrays)
