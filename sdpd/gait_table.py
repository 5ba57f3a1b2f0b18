"""Gait tables: what the SDPD swimming runs measured, as a file the environment can load.

A gait table is one JSON document (format ``microrobot-gait-table/1``) with a row per beating
frequency, ``omega, v, kappa, tau`` and their standard errors, in SDPD units, plus what produced it:
the preset and its parameters, the resolution (number density, particle count, box), the units, the
command and the git commit. A CSV with the same rows is written next to it for reading by eye.
Files are written atomically and durably (`sdpd.files`; NaN errors are JSON null, empty CSV
fields).

The environment reads these files with ``microrobot_env.gait_table`` (which does not import this
package: the file format is the interface).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, field, fields
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from .files import (
    GAIT_TABLE_SOURCES,
    atomic_write_text,
    csv_text,
    git_commit,
    json_safe,
    write_json,
)

__all__ = [
    "FORMAT",
    "GaitRow",
    "GaitTable",
    "write_gait_table",
    "read_gait_table",
]

FORMAT = "microrobot-gait-table/1"
"""Format tag of the JSON document."""

UNITS = {
    "length": "SDPD length unit (cutoff radius r_c = 1; flagellum length L = 10)",
    "time": "SDPD time unit (time step 0.002)",
    "omega": "rad per SDPD time",
    "v": "SDPD length per SDPD time",
    "kappa": "1 / SDPD length",
    "tau": "1 / SDPD length (> 0: right-handed helix)",
}


@dataclass(frozen=True)
class GaitRow:
    """One measured gait: beat-averaged helix of the centre of mass at one frequency."""

    omega: float
    """Beating frequency [1 / time]."""
    v: float
    """Speed [length / time]."""
    kappa: float
    """Curvature [1 / length]."""
    tau: float
    """Torsion [1 / length], > 0 right-handed."""
    v_err: float
    """Standard error of v over beats (nan for one beat)."""
    kappa_err: float
    """Standard error of kappa."""
    tau_err: float
    """Standard error of tau."""
    n_beats: int = 0
    """Beats averaged over."""
    t_start: float = 0.0
    """Start of the averaging window (end of the start-up transient) [time]."""
    t_end: float = 0.0
    """End of the run [time]."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Anything else measured (trajectory fit, wall distance, ...), JSON-serialisable."""

    def __post_init__(self) -> None:
        for name in ("omega", "v", "kappa", "tau"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"GaitRow.{name}={value!r}: must be finite")
        if self.v <= 0:
            raise ValueError(f"GaitRow.v={self.v!r}: the speed must be > 0")
        if self.kappa < 0:
            raise ValueError(f"GaitRow.kappa={self.kappa!r}: the curvature must be >= 0")

    def to_dict(self) -> dict[str, Any]:
        """The row as JSON data (nan errors as None: `files.json_safe`)."""
        return json_safe(asdict(self))

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> GaitRow:
        names = {f.name for f in fields(cls)}
        bad = set(d) - names
        if bad:
            raise ValueError(f"unknown gait-row keys {sorted(bad)}; allowed: {sorted(names)}")
        kw = {k: (math.nan if v is None else v) for k, v in d.items()}
        return cls(**kw)


@dataclass
class GaitTable:
    """Rows plus provenance. ``meta`` holds preset, resolution, command, commit, created."""

    rows: list[GaitRow]
    environment: str = "bulk"
    """'bulk' or 'wall' (Fig. 2 or Fig. 3 runs)."""
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.environment not in ("bulk", "wall"):
            raise ValueError(f"environment={self.environment!r}: use 'bulk' or 'wall'")

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "environment": self.environment,
            "units": UNITS,
            **self.meta,
            "rows": [r.to_dict() for r in sorted(self.rows, key=lambda r: r.omega)],
        }

    def to_csv(self) -> str:
        """The rows as CSV (`files.csv_text`: a nan error is an empty field)."""
        cols = ["omega", "v", "v_err", "kappa", "kappa_err", "tau", "tau_err", "n_beats"]
        rows = sorted(self.rows, key=lambda r: r.omega)
        return csv_text(cols, ([getattr(r, c) for c in cols] for r in rows))


def write_gait_table(path: str | os.PathLike[str], table: GaitTable, csv_too: bool = True) -> Path:
    """Write table as JSON at path (and the rows as CSV at path with suffix .csv), atomically.

    Fills meta['created'] and meta['commit'] unless given.
    """
    if not table.rows:
        raise ValueError("write_gait_table: the table has no rows")
    table.meta.setdefault("created", datetime.now(timezone.utc).isoformat(timespec="seconds"))
    table.meta.setdefault("commit", git_commit(Path(__file__).resolve().parent, GAIT_TABLE_SOURCES))
    path = Path(path)
    write_json(path, table.to_dict(), indent=2)
    if csv_too:
        atomic_write_text(path.with_suffix(".csv"), table.to_csv())
    return path


def read_gait_table(path: str | os.PathLike[str]) -> GaitTable:
    """Read a JSON gait table written by write_gait_table."""
    d = json.loads(Path(path).read_text())
    if d.get("format") != FORMAT:
        raise ValueError(f"{path}: format {d.get('format')!r} is not {FORMAT!r}")
    rows = [GaitRow.from_dict(r) for r in d.pop("rows")]
    env = d.pop("environment")
    for k in ("format", "units"):
        d.pop(k, None)
    return GaitTable(rows=rows, environment=env, meta=d)
