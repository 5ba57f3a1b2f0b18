"""Writing result files of the solver: the one writer policy of :mod:`microrobot_files` (shared
with :mod:`microrobot_env`), with the solver's formats.

Atomic and durable (:func:`atomic_write_bytes`: a temporary file in the target's own folder,
fsynced, ``os.replace``-d into place, the folder fsynced; ``previous=`` keeps the file being
replaced under another name, as checkpoints keep the one before the newest). One rule for non-finite
numbers: in JSON NaN is ``null`` and infinities the strings ``"inf"`` / ``"-inf"``, in CSV ``nan`` /
``inf`` / ``-inf`` (None an empty field). The solver's JSON is indented by 1 and its CSV floats have
6 significant digits. :func:`git_commit` is the commit of the checkout that wrote a file.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from microrobot_files import (
    atomic_write_bytes,
    atomic_write_text,
    csv_cell,
    default_file_mode,
    fsync_dir,
    fsync_file,
    git_commit,
    json_text,
    jsonable,
)

__all__ = [
    "GAIT_TABLE_SOURCES",
    "atomic_write_bytes",
    "atomic_write_text",
    "csv_text",
    "default_file_mode",
    "fsync_dir",
    "fsync_file",
    "git_commit",
    "json_safe",
    "write_csv",
    "write_json",
]

GAIT_TABLE_SOURCES = ("sdpd", "microrobot_experiments/sdpd_jobs/gait_table.py")
"""The sources of a measured gait table: a change there marks its commit ``+dirty``."""

json_safe = jsonable
"""Nested data as plain JSON data under the one non-finite rule
(:func:`microrobot_files.jsonable`)."""


def write_json(path: str | os.PathLike[str], obj: Any, *, indent: int | None = 1) -> Path:
    """Write obj as strict JSON (the one non-finite rule), atomically, ending in a newline."""
    return atomic_write_text(path, json_text(obj, indent=indent))


def _six_digits(x: float) -> str:
    return f"{x:.6g}"


def csv_text(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """CSV of the rows: floats to 6 significant digits, ``nan`` / ``inf`` / ``-inf`` as such."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(list(header))
    for r in rows:
        w.writerow([csv_cell(x, _six_digits) for x in r])
    return buf.getvalue()


def write_csv(
    path: str | os.PathLike[str], header: Sequence[str], rows: Iterable[Sequence[Any]]
) -> Path:
    """`csv_text`, written atomically."""
    return atomic_write_text(path, csv_text(header, rows))
