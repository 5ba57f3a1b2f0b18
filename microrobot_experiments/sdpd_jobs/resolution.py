"""Is an SDPD gait converged in the fluid's resolution? One robot's gait tables at several
number densities side by side, with the observed order of convergence and the Grid Convergence
Index where three resolutions are given.

    microrobot-sdpd resolution --tables microrobot_env/data/sdpd_gaits_bulk.json \\
        results/sdpd_gaits_cpu_d0_24_melt5000.json results/sdpd_gaits_cpu_d0_36_melt5000.json \\
        --out results/sdpd_resolution_cpu.csv

The tables must be of the same robot, box, fluid and protocol (their presets equal but for
``d0``); the fluid's particle spacing h = d0^(-1/3) is the grid size. Per frequency that two or
more tables share and per quantity (v, kappa, tau), ordered from the finest fluid (1) to the
coarsest: the change between neighbouring resolutions, also in units of its standard error
(the two tables' errors combined), and with three resolutions the procedure of Roache as the
ASME recommends it for non-uniform refinement (Celik et al., J. Fluids Eng. 130, 078001, 2008):

- r21 = h2 / h1, r32 = h3 / h2, e21 = f2 - f1, e32 = f3 - f2, s = sign(e32 / e21);
- the observed order p solves p ln r21 = |ln|e32 / e21| + ln((r21^p - s) / (r32^p - s))|
  (fixed-point iteration from the uniform-refinement value);
- the extrapolated value f_ext = (r21^p f1 - f2) / (r21^p - 1) and the fine-grid index
  GCI21 = 1.25 |e21 / f1| / (r21^p - 1).

Where the two changes have opposite signs (s < 0: oscillating) or one of them lies within two of
its standard errors (the tables' statistics cannot tell the change from noise), no order is
computed and ``verdict`` says which. ``verdict`` is ``converging`` for a monotone, resolved
convergence with p > 0.

Writes ``--out`` (CSV: one row per table and frequency, the gait and the changes) and, beside
it, ``<out>_order.csv`` (one row per frequency and quantity with three resolutions: p, f_ext,
GCI21, verdict) and ``<out>.png`` (v, kappa, tau against h with their errors and f_ext at
h = 0), all atomically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from microrobot_env import io as mrio
from microrobot_experiments.figures.plotting import save_figure
from sdpd.gait_table import GaitRow, GaitTable, read_gait_table

__all__ = ["Args", "QUANTITIES", "main", "observed_order", "resolution_rows"]

QUANTITIES = ("v", "kappa", "tau")
RESOLVED = 2.0
"""A change between two resolutions counts when it exceeds this many standard errors."""
SAFETY = 1.25
"""Roache's safety factor of the GCI for three resolutions."""
_SAME = ("box", "tau_r", "ramp_multiple", "transient_beats", "transient_time", "measure_beats",
         "samples_per_beat", "dt_pref", "robot", "robot_pairs", "melt_steps", "held", "rho",
         "wall_distance", "wall_thickness")  # fmt: skip
"""The preset fields the tables must share (all but the resolution and the names)."""


@dataclass
class Args:
    """One SDPD robot's gait tables at several fluid resolutions: converged?"""

    tables: list[str] = field(default_factory=list)
    """gait tables (JSON) of one robot and box at different d0, two or more"""
    out: str = "runs/sdpd_resolution/resolution.csv"
    """the CSV of the gaits and changes (the order table and the figure go beside it)"""


def _spacing(table: GaitTable, path: str) -> tuple[float, float]:
    """(d0, h) of a table."""
    res = table.meta.get("resolution") or {}
    d0 = res.get("d0", (table.meta.get("preset_params") or {}).get("d0"))
    if d0 is None or not (isinstance(d0, (int, float)) and d0 > 0):
        raise ValueError(f"tables: {path} records no number density d0 (resolution.d0); give "
                         "tables written by microrobot-sdpd gait-table")  # fmt: skip
    return float(d0), float(d0) ** (-1.0 / 3.0)


def _preset_fields(table: GaitTable) -> dict[str, Any]:
    """The table's preset, fields missing from an older table at their defaults."""
    from sdpd.swim_presets import recorded_preset

    return recorded_preset(table.meta.get("preset_params") or {})


def _check_same(tables: list[tuple[str, GaitTable]]) -> None:
    """ValueError naming the first table and field that differ from the first table's."""
    (p0, t0), rest = tables[0], tables[1:]
    base = _preset_fields(t0)
    for path, t in rest:
        if t.environment != t0.environment:
            raise ValueError(f"tables: {path} is a {t.environment} table, {p0} a "
                             f"{t0.environment} one: compare one environment")  # fmt: skip
        mine = _preset_fields(t)
        for k in _SAME:
            if mine.get(k) != base.get(k):
                raise ValueError(
                    f"tables: {path} has {k}={mine.get(k)!r} where {p0} has {base.get(k)!r}: "
                    "compare tables that differ only in d0"
                )


def observed_order(
    f: tuple[float, float, float], h: tuple[float, float, float], max_iter: int = 200
) -> float:
    """Roache's observed order p of f1, f2, f3 at h1 < h2 < h3 (module docstring); nan where
    the changes are zero or of opposite signs, or the iteration does not settle."""
    e21, e32 = f[1] - f[0], f[2] - f[1]
    if e21 == 0.0 or e32 == 0.0 or e32 / e21 < 0:
        return math.nan
    r21, r32 = h[1] / h[0], h[2] / h[1]
    p = abs(math.log(abs(e32 / e21))) / math.log(r21)
    for _ in range(max_iter):
        arg = (r21**p - 1.0) / (r32**p - 1.0) if p > 0 else math.log(r21) / math.log(r32)
        new = abs(math.log(abs(e32 / e21)) + math.log(arg)) / math.log(r21)
        if abs(new - p) < 1e-12:
            return new
        p = new
    return math.nan


def _err(row: GaitRow, q: str) -> float:
    return float(getattr(row, f"{q}_err"))


def resolution_rows(
    tables: list[tuple[str, GaitTable]],
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """(the gait rows with their changes, the order rows) of tables already checked alike."""
    by_h = sorted(((*_spacing(t, p), p, t) for p, t in tables), key=lambda x: x[1])
    omegas = sorted({r.omega for _, _, _, t in by_h for r in t.rows})
    rows, orders = [], []
    for w in omegas:
        have = [(d0, h, p, next(r for r in t.rows if r.omega == w))
                for d0, h, p, t in by_h if any(r.omega == w for r in t.rows)]  # fmt: skip
        if len(have) < 2:
            continue
        for i, (d0, h, path, r) in enumerate(have):
            row: dict[str, Any] = {"omega": w, "d0": d0, "h": h, "table": path,
                                   "n_beats": r.n_beats}  # fmt: skip
            for q in QUANTITIES:
                row[q], row[f"{q}_err"] = float(getattr(r, q)), _err(r, q)
            for q in QUANTITIES:  # the change to the next finer fluid
                if i == 0:
                    row[f"d_{q}"] = row[f"d_{q}_se"] = ""
                    continue
                finer = have[i - 1][3]
                d = float(getattr(r, q)) - float(getattr(finer, q))
                se = math.hypot(_err(r, q), _err(finer, q))
                row[f"d_{q}"], row[f"d_{q}_se"] = d, (d / se if se > 0 else math.inf)
            rows.append(row)
        if len(have) >= 3:
            orders += [_order_row(w, have[:3], q) for q in QUANTITIES]
    return rows, orders


def _order_row(omega: float, three: list[tuple[float, float, str, GaitRow]], q: str) -> dict:
    f = tuple(float(getattr(r, q)) for *_, r in three)
    e = [_err(r, q) for *_, r in three]
    h = tuple(x[1] for x in three)
    out: dict[str, Any] = {
        "omega": omega, "quantity": q, "d0": "/".join(f"{x[0]:g}" for x in three),
        "f1": f[0], "f2": f[1], "f3": f[2], "p": "", "f_ext": "", "gci21": "",
    }  # fmt: skip
    noisy = [abs(f[k + 1] - f[k]) <= RESOLVED * math.hypot(e[k], e[k + 1]) for k in (0, 1)]
    if any(noisy):
        which = " and ".join(n for n, bad in zip(("fine", "coarse"), noisy, strict=True) if bad)
        out["verdict"] = f"change within the errors ({which} pair)"
        return out
    if (f[1] - f[0]) * (f[2] - f[1]) < 0:
        out["verdict"] = "oscillating"
        return out
    p = observed_order(f, h)  # type: ignore[arg-type]
    if not math.isfinite(p) or p <= 0:
        out["verdict"] = "no order"
        return out
    r21p = (h[1] / h[0]) ** p
    out.update(p=p, f_ext=(r21p * f[0] - f[1]) / (r21p - 1.0),
               gci21=SAFETY * abs((f[1] - f[0]) / f[0]) / (r21p - 1.0) if f[0] else math.inf,
               verdict="converging")  # fmt: skip
    return out


def plot(rows: list[dict[str, Any]], orders: list[dict[str, Any]], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
    for ax, q in zip(axes, QUANTITIES, strict=True):
        for w in sorted({r["omega"] for r in rows}):
            mine = [r for r in rows if r["omega"] == w]
            line = ax.errorbar([r["h"] for r in mine], [r[q] for r in mine],
                               yerr=[r[f"{q}_err"] for r in mine], marker="o", capsize=3,
                               label=f"omega {w:g}")  # fmt: skip
            ext = [o for o in orders if o["omega"] == w and o["quantity"] == q and o["f_ext"] != ""]
            if ext:
                ax.plot([0.0], [ext[0]["f_ext"]], marker="*", ms=10, ls="",
                        color=line[0].get_color())  # fmt: skip
        ax.set_xlabel("fluid particle spacing h = d0^(-1/3)")
        ax.set_ylabel(q)
        ax.set_xlim(left=0.0)
        if q == "tau":
            ax.axhline(0.0, color="0.6", lw=0.8)
    axes[0].legend(fontsize=8)
    fig.suptitle("SDPD gait against the fluid's resolution (stars: Richardson extrapolation)")
    return save_figure(fig, path, dpi=130)


def main(args: Args) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    if len(args.tables) < 2:
        raise ValueError(f"tables={args.tables!r} is not allowed: give two or more gait tables "
                         "of one robot at different d0 with --tables")  # fmt: skip
    for t in args.tables:
        if not Path(t).is_file():
            raise FileNotFoundError(f"tables: {t} does not exist; give gait tables (JSON) written "
                                    "by microrobot-sdpd gait-table")  # fmt: skip
    tables = [(t, read_gait_table(t)) for t in args.tables]
    spacings = [_spacing(t, p)[0] for p, t in tables]
    if len(set(spacings)) != len(spacings):
        raise ValueError(f"tables: their d0 {spacings} repeat: give one table per resolution")
    _check_same(tables)
    rows, orders = resolution_rows(tables)
    if not rows:
        raise ValueError("tables: no frequency is in two of them")
    out = Path(args.out)
    mrio.write_csv(out, rows)
    order_path = out.with_name(out.stem + "_order.csv")
    if orders:
        mrio.write_csv(order_path, orders)
    png = plot(rows, orders, out.with_suffix(".png"))
    for o in orders:
        fit = "" if o["p"] == "" else (
            f"p {o['p']:.2f}, extrapolated {o['f_ext']:.4g}, GCI {o['gci21']:.1%}")  # fmt: skip
        print(f"omega {o['omega']:g} {o['quantity']:>5} (d0 {o['d0']}): {o['verdict']} {fit}")
    print(f"wrote {out}{', ' + str(order_path) if orders else ''} and {png}")
    return rows, orders


if __name__ == "__main__":
    from microrobot_experiments.core import cli

    raise SystemExit(cli.run(main, Args))
