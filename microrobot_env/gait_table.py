"""Gaits measured by the SDPD solver, loaded from a gait-table file and converted to env units.

A gait table (JSON, format ``microrobot-gait-table/1``, written by ``sdpd.gait_table``) has one row
per beating frequency ``omega`` with the beat-averaged speed, curvature and torsion of the robot's
trajectory in SDPD units. This module reads such a file without importing the solver: the file is
the interface. :func:`gaits_from_table` picks rows by frequency and converts them to the
environment's units (length 100 micrometres, time 1 s), so that::

    gaits = gaits_from_table(shipped_table_path("bulk"), omegas=(0.6, 1.2))
    env = gym.make("MicroRobotChemotaxis-v0", gaits=gaits)

**Unit conversion.** With ``ell`` the env length of one SDPD length and ``s`` the env time of one
SDPD time, ``v_env = v ell / s``, ``kappa_env = kappa / ell``, ``tau_env = tau / ell``. The ratio
``tau / kappa``, hence the helix shape and the steering step of Eq. 19, does not depend on the
scales. Two choices (:class:`Scale`):

- ``"match"`` (default): ``ell`` and ``s`` are chosen so that the mean curvature and mean speed of
  the selected rows equal Table II's ``kbar = 6.5`` and ``vbar = 2.0``. The episode then holds as
  many helical turns and decision intervals as the paper's cases, which is what the learning
  problem depends on; only the measured ratios between the rows come from SDPD.
- ``"physical"``: one SDPD length = ``length_um`` micrometres (default 5: the flagellum L = 10 is
  50 um, sperm-like) and ``omega = 1`` SDPD is ``beat_hz`` Hz (default 20), i.e. one SDPD time is
  ``1 / (2 pi beat_hz)`` s.
"""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = [
    "FORMAT",
    "Scale",
    "SdpdGaitTable",
    "load_gait_table",
    "gaits_from_table",
    "shipped_table_path",
    "TABLE_II_MEANS",
]

FORMAT = "microrobot-gait-table/1"
TABLE_II_MEANS = {"v": 2.0, "kappa": 6.5}
"""Midpoints of Table II's speeds (2.1, 1.9) and curvatures (5.5, 7.5), env units."""

_DATA = Path(__file__).resolve().parent / "data"


@dataclass(frozen=True)
class Scale:
    """SDPD -> env units: ``length`` env lengths per SDPD length, ``time`` env seconds per SDPD
    time. v_env = v length / time; kappa_env = kappa / length; tau_env = tau / length."""

    length: float
    """Env length units (100 um) per SDPD length unit."""
    time: float
    """Env time units (1 s) per SDPD time unit."""

    def __post_init__(self) -> None:
        for name in ("length", "time"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"Scale.{name}={value!r}: must be a finite number > 0")

    def convert(self, v: float, kappa: float, tau: float) -> tuple[float, float, float]:
        """(v, kappa, tau) in SDPD units -> env units."""
        return v * self.length / self.time, kappa / self.length, tau / self.length

    @classmethod
    def match(
        cls,
        rows: Sequence[dict[str, Any]],
        v: float = TABLE_II_MEANS["v"],
        kappa: float = TABLE_II_MEANS["kappa"],
    ) -> Scale:
        """Scales that give the rows mean curvature ``kappa`` and mean speed ``v`` (env units)."""
        kbar = sum(r["kappa"] for r in rows) / len(rows)
        vbar = sum(r["v"] for r in rows) / len(rows)
        if kbar <= 0:
            raise ValueError("Scale.match: the rows' mean curvature is 0; use a physical scale")
        length = kbar / kappa
        return cls(length=length, time=length * vbar / v)

    @classmethod
    def physical(cls, length_um: float = 5.0, beat_hz: float = 20.0) -> Scale:
        """One SDPD length = length_um micrometres; omega = 1 SDPD = beat_hz Hz."""
        if not (length_um > 0 and beat_hz > 0):
            raise ValueError(
                f"Scale.physical: length_um={length_um!r} and beat_hz={beat_hz!r} must be > 0"
            )
        return cls(length=length_um / 100.0, time=1.0 / (2.0 * math.pi * beat_hz))


@dataclass(frozen=True)
class SdpdGaitTable:
    """A loaded gait table: rows (dicts with omega, v, kappa, tau, *_err, ...) and provenance."""

    rows: tuple[dict[str, Any], ...]
    environment: str
    meta: dict[str, Any] = field(default_factory=dict)
    path: str | None = None

    @property
    def omegas(self) -> tuple[float, ...]:
        return tuple(float(r["omega"]) for r in self.rows)

    def row(self, omega: float) -> dict[str, Any]:
        """The row of frequency omega (to 1e-9)."""
        for r in self.rows:
            if abs(float(r["omega"]) - omega) <= 1e-9 * max(1.0, abs(omega)):
                return r
        raise ValueError(
            f"omega={omega!r} is not in the gait table {self.path or ''}: it has {self.omegas}"
        )


_SHIPPED = {
    "bulk": "sdpd_gaits_bulk",
    "wall": "sdpd_gaits_wall",
    "stokes_bulk": "stokes_gaits_bulk",
    "stokes_wall": "stokes_gaits_wall",
    "stokes_thin_bulk": "stokes_gaits_thin_bulk",
}


def shipped_table_path(environment: str = "bulk") -> Path:
    """Path of a gait table shipped in microrobot_env/data: 'bulk' / 'wall' (SDPD runs),
    'stokes_bulk' / 'stokes_wall' (the bead robot in a Stokes fluid, RPY hydrodynamics) or
    'stokes_thin_bulk' (the bead robot of the SDPD `cpu` geometry with beads of radius 0.12,
    the radius the SDPD robot's drags bracket; omega 0.4-1.6: the trends of the paper's Fig. 2)."""
    if environment not in _SHIPPED:
        raise ValueError(f"environment={environment!r}: use one of {sorted(_SHIPPED)}")
    return _DATA / f"{_SHIPPED[environment]}.json"


def load_gait_table(path: str | os.PathLike[str]) -> SdpdGaitTable:
    """Read and validate a gait-table JSON file.

    The file must be a JSON object with ``"format": "microrobot-gait-table/1"`` and a non-empty
    list ``"rows"`` of objects, each with finite numbers (not booleans) ``omega``, ``v > 0``,
    ``kappa >= 0`` and ``tau``, and no two rows of the same ``omega``; ``"environment"`` (if
    present) is a string. Anything else raises ``ValueError`` naming the file, the row and the
    value.
    """
    p = Path(path)
    where = f"gait table {str(p)!r}"
    if not p.is_file():
        raise ValueError(f"{where} does not exist")
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError as err:
        raise ValueError(f"{where} is not UTF-8 text ({err})") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{where} is not valid JSON ({err})") from None
    if not isinstance(d, dict):
        raise ValueError(f"{where}: expected a JSON object, got {type(d).__name__}")
    if d.get("format") != FORMAT:
        raise ValueError(f"{where}: format {d.get('format')!r} is not {FORMAT!r}")
    rows = d.pop("rows", None)
    if not isinstance(rows, list) or not rows:
        raise ValueError(f"{where} has no rows: 'rows' must be a non-empty list, got {rows!r:.80}")
    env = d.pop("environment", "bulk")
    if not isinstance(env, str):
        raise ValueError(f"{where}: environment={env!r} must be a string")
    for i, r in enumerate(rows):
        _check_row(where, i, r)
    order = sorted(range(len(rows)), key=lambda i: rows[i]["omega"])
    for i, j in zip(order, order[1:], strict=False):
        a, b = rows[i]["omega"], rows[j]["omega"]
        if b - a <= 1e-9 * max(1.0, abs(a), abs(b)):  # SdpdGaitTable.row could not tell them apart
            raise ValueError(
                f"{where}: row {max(i, j)} repeats omega={rows[max(i, j)]['omega']!r} of row "
                f"{min(i, j)}: each frequency may appear once"
            )
    rows_t = tuple(sorted((dict(r) for r in rows), key=lambda r: r["omega"]))
    return SdpdGaitTable(rows=rows_t, environment=env, meta=d, path=str(p))


_ROW_RULES = {
    "omega": (lambda x: True, "a finite number"),
    "v": (lambda x: x > 0, "a finite number > 0 (a speed)"),
    "kappa": (lambda x: x >= 0, "a finite number >= 0 (a curvature)"),
    "tau": (lambda x: True, "a finite number"),
}


def _check_row(where: str, i: int, r: Any) -> None:
    """ValueError naming the file, the row and the value unless row ``i`` is a valid row."""
    if not isinstance(r, dict):
        raise ValueError(f"{where}: row {i} must be an object with omega, v, kappa, tau; got {r!r}")
    for k, (ok, allowed) in _ROW_RULES.items():
        x = r.get(k)
        number = isinstance(x, (int, float)) and not isinstance(x, bool)
        if not (number and abs(x) <= sys.float_info.max and math.isfinite(x) and ok(x)):
            raise ValueError(f"{where}: row {i} has {k}={x!r}: must be {allowed}")


def gaits_from_table(
    table_or_path: SdpdGaitTable | str | os.PathLike[str],
    omegas: Iterable[float] = (0.6, 1.2),
    scale: str | Scale = "match",
    as_gait: bool = False,
    planar: bool = False,
) -> list[Any]:
    """The gaits of the rows at ``omegas``, converted to env units, for ``gym.make(gaits=...)``.

    scale: 'match' (Scale.match of the selected rows), 'physical' (Scale.physical()) or a Scale.
    planar: set every torsion to 0 (circles; the env then runs in 2D), for a wall table where the
    robot swims in circles parallel to the wall; an explicit choice, never made silently.
    Returns plain (v, kappa, tau) float triples (JSON-serialisable kwargs), or
    ``microrobot_env.gaits.Gait`` objects when as_gait is True.
    """
    table = (
        table_or_path
        if isinstance(table_or_path, SdpdGaitTable)
        else load_gait_table(table_or_path)
    )
    omegas = tuple(float(w) for w in omegas)
    if len(omegas) < 2:
        raise ValueError(f"omegas={omegas!r}: pick at least two frequencies to switch between")
    rows = [table.row(w) for w in omegas]
    if isinstance(scale, str):
        if scale == "match":
            scale = Scale.match(rows)
        elif scale == "physical":
            scale = Scale.physical()
        else:
            raise ValueError(f"scale={scale!r}: use 'match', 'physical' or a Scale")
    out = [scale.convert(float(r["v"]), float(r["kappa"]), float(r["tau"])) for r in rows]
    if planar:
        out = [(v, kappa, 0.0) for v, kappa, _ in out]
    if as_gait:
        from microrobot_env.gaits import Gait  # lazy: the loader does not need the env

        return [Gait(*g) for g in out]
    return out
