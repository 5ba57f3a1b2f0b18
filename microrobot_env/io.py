"""Result files of the environment and the figure scripts: atomic writers and damage-aware readers.

The writers follow the one policy of :mod:`microrobot_files` (shared with :mod:`sdpd`): a result
file is either complete or absent, never half-written (a temporary sibling, fsynced,
``os.replace``-d onto the target, the folder fsynced); in JSON NaN is ``null`` and infinities
the strings ``"inf"`` / ``"-inf"``, in CSV ``nan`` / ``inf`` / ``-inf`` (None an empty field).
JSON is indented by 2, CSV floats are written with ``repr`` (round-trip exact). The readers
refuse a damaged or foreign file with one ``ValueError`` naming the file, what is wrong and what
to do.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from microrobot_files import (
    atomic_open,
    atomic_write_bytes,
    atomic_write_text,
    csv_cell,
    json_text,
    jsonable,
)

__all__ = [
    "atomic_open",
    "atomic_write_bytes",
    "atomic_write_text",
    "entry",
    "finite",
    "finite_keys",
    "finite_rows",
    "jsonable",
    "read_csv",
    "read_json",
    "unreadable",
    "write_csv",
    "write_json",
    "write_npz",
]


def write_json(path: str | os.PathLike, data: Any) -> None:
    """Write ``data`` as indented JSON (see the module's policy), atomically."""
    atomic_write_text(path, json_text(data, indent=2))


def write_csv(
    path: str | os.PathLike, rows: Iterable[Any], header: Sequence[str] | None = None
) -> None:
    """Write a CSV atomically: ``rows`` of mappings (the header is every key in the order first
    seen; a row without a key leaves its cell empty), or of sequences under an explicit
    ``header`` (floats written with ``repr``, i.e. round-trip exact)."""
    buf = io.StringIO()
    if header is None:
        rows = list(rows)
        if rows:
            fields = list(dict.fromkeys(k for r in rows for k in r))
            writer = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
            writer.writeheader()
            writer.writerows({k: csv_cell(v) for k, v in r.items()} for r in rows)
    else:
        buf.write(",".join(header) + "\n")
        for row in rows:
            buf.write(",".join(csv_cell(x) for x in row) + "\n")
    atomic_write_text(path, buf.getvalue())


REMEDY = "run the command that wrote it again"
"""What to do about a damaged result file, unless the reader says something more precise."""


def unreadable(path: str | os.PathLike, why: str, remedy: str = REMEDY) -> ValueError:
    """The one-line error of a file that exists but cannot be read back: the file, why, and
    what to do."""
    return ValueError(f"{path} is damaged ({why}): {remedy}")


def read_json(path: str | os.PathLike, remedy: str = REMEDY) -> Any:
    """The JSON data of a file; a file that is not JSON (truncated, garbled) is a ``ValueError``
    naming it and ``remedy`` (a missing file stays ``FileNotFoundError``)."""
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise unreadable(path, f"not valid JSON: {err}", remedy) from None


def read_csv(
    path: str | os.PathLike,
    columns: Sequence[str] = (),
    remedy: str = REMEDY,
    finite_columns: Sequence[str] = (),
) -> list[dict[str, str]]:
    """Rows of a CSV file as dicts of strings. A row with more or fewer cells than the header,
    a header without one of ``columns`` or ``finite_columns``, bytes that are not text, or a
    cell of ``finite_columns`` that is not a finite number (see :func:`finite`) are a
    ``ValueError`` naming the file, the line or column, and ``remedy``."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            rows = list(reader)
            header = reader.fieldnames or []
    except (csv.Error, UnicodeDecodeError) as err:
        raise unreadable(path, f"not a CSV table: {err}", remedy) from None
    missing = [c for c in (*columns, *finite_columns) if c not in header]
    if missing:
        raise unreadable(path, f"no column {', '.join(missing)} in its header {header}", remedy)
    for i, row in enumerate(rows):
        if None in row or None in row.values():
            raise unreadable(path, f"line {i + 2} has not {len(header)} cells", remedy)
    for column in finite_columns:
        finite([r[column] for r in rows], path, f"column {column!r}", remedy)
    return rows


def entry(data: Any, path: str | os.PathLike, *keys: Any, remedy: str = REMEDY) -> Any:
    """``data[k1][k2]...`` of a file read back, or a ``ValueError`` naming the file and the key
    it lacks."""
    for i, key in enumerate(keys):
        try:
            data = data[key]
        except (KeyError, IndexError, TypeError):
            where = "".join(f"[{k!r}]" for k in keys[: i + 1])
            raise unreadable(path, f"it has no {where}", remedy) from None
    return data


def finite(values: Any, path: str | os.PathLike, key: str, remedy: str = REMEDY) -> np.ndarray:
    """``values`` read back from ``path`` (numbers, numeric strings, or JSON's ``null`` /
    ``"inf"`` of this module's policy) as a float array, refused with a ``ValueError`` naming the
    file and ``key`` when any is missing or not finite. For quantities that are always defined;
    one documented as possibly undefined is read without this check and drawn as such."""
    arr = np.asarray(values, dtype=object)
    out = np.empty(arr.shape)
    flat, bad = out.reshape(-1), []
    for i, v in enumerate(arr.reshape(-1)):
        try:
            x = float(v) if not isinstance(v, bool) else math.nan
        except (TypeError, ValueError):
            x = math.nan
        flat[i] = x
        if not math.isfinite(x) and len(bad) < 3:
            bad.append(f"{v!r} at index {i}")
    if not np.all(np.isfinite(out)):
        n = int(np.sum(~np.isfinite(out)))
        raise ValueError(
            f"{path}: {key} holds {n} value(s) that are not finite numbers ({', '.join(bad)}"
            f"{', ...' if n > 3 else ''}): a result that should always be defined is not; "
            f"{remedy}"
        )
    return out


def finite_keys(
    data: Any, path: str | os.PathLike, keys: Sequence[str], remedy: str = REMEDY
) -> Any:
    """``data`` (a dict read back from ``path``) after :func:`finite` of each of ``keys`` (a
    number or a list of numbers each); a missing key is refused by :func:`entry`."""
    for key in keys:
        finite(entry(data, path, key, remedy=remedy), path, key, remedy)
    return data


def finite_rows(
    rows: Any, path: str | os.PathLike, keys: Sequence[str], remedy: str = REMEDY
) -> Any:
    """``rows`` (a list of dicts read back from ``path``) after :func:`finite` of each of
    ``keys`` over all rows, each named ``<key> of its rows``; a row without one of the keys is
    refused by :func:`entry`."""
    if not isinstance(rows, list):
        raise unreadable(path, f"its rows are a {type(rows).__name__}, not a list", remedy)
    for key in keys:
        finite(
            [entry(r, path, key, remedy=remedy) for r in rows], path, f"{key} of its rows", remedy
        )
    return rows


def write_npz(path: str | os.PathLike, arrays: Mapping[str, Any]) -> None:
    """Write a mapping of name to array as a compressed ``.npz``, atomically."""
    with atomic_open(path, "wb") as fh:
        np.savez_compressed(fh, **arrays)
