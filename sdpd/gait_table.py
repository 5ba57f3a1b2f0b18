"""Gait tables: what the SDPD swimming runs measured, as a file the environment can load.

A gait table is one JSON document (format ``microrobot-gait-table/1``) with a row per beating
frequency, ``omega, v, kappa, tau`` and their standard errors, in SDPD units, plus what produced it:
the preset and its parameters, the resolution (number density, particle count, box), the units, the
command and the git commit. A CSV with the same rows is written next to it for reading by eye.
Files are written atomically (temporary file in the same directory, then ``os.replace``).

The environment reads these files with ``microrobot_env.gait_table`` (which does not import this
package: the file format is the interface).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import subprocess
from dataclasses import asdict, dataclass, field, fields
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from .io import atomic_write_bytes

__all__ = [
    "FORMAT",
    "GaitRow",
    "GaitTable",
    "write_gait_table",
    "read_gait_table",
    "atomic_write_text",
    "git_commit",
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
        d = asdict(self)
        for k, v in d.items():
            if isinstance(v, float) and not math.isfinite(v):
                d[k] = None  # JSON has no nan
        return d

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
        buf = io.StringIO()
        cols = ["omega", "v", "v_err", "kappa", "kappa_err", "tau", "tau_err", "n_beats"]
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols)
        for r in sorted(self.rows, key=lambda r: r.omega):
            w.writerow([_fmt(getattr(r, c)) for c in cols])
        return buf.getvalue()


def _fmt(x: Any) -> str:
    if isinstance(x, float):
        return "nan" if not math.isfinite(x) else f"{x:.6g}"
    return str(x)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write text to path through a temporary file in the same directory and os.replace."""
    atomic_write_bytes(path, text.encode())
    return Path(path)


def git_commit(
    cwd: str | os.PathLike[str] | None = None,
    paths: tuple[str, ...] = ("sdpd", "experiments/sdpd_gait_table.py"),
) -> str:
    """HEAD commit of the repository at cwd, with '+dirty' when tracked files under paths
    (relative to the repository root) differ from it; 'unknown' outside git."""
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
            cwd=top,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def write_gait_table(path: str | os.PathLike[str], table: GaitTable, csv_too: bool = True) -> Path:
    """Write table as JSON at path (and the rows as CSV at path with suffix .csv), atomically.

    Fills meta['created'] and meta['commit'] unless given.
    """
    if not table.rows:
        raise ValueError("write_gait_table: the table has no rows")
    table.meta.setdefault("created", datetime.now(timezone.utc).isoformat(timespec="seconds"))
    table.meta.setdefault("commit", git_commit())
    path = Path(path)
    atomic_write_text(path, json.dumps(table.to_dict(), indent=2) + "\n")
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
