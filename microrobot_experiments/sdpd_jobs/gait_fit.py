"""Fit the Stokesian bead model to an SDPD gait table: the bead radius and viscosity whose
swimming comes closest to SDPD's, and whether any of them agrees with it.

    NUMBA_NUM_THREADS=1 microrobot-sdpd gait-fit --table results/sdpd_gaits_cpu_melt5000.json
    microrobot-sdpd gait-fit --table T --radii 0.08 0.12 --etas 56 100   # a part of the grid
    microrobot-sdpd gait-fit --table T --assemble-only                   # refit the runs present
    microrobot-sdpd gait-fit --smoke                                     # seconds

The bead model's shape depends on omega x eta and its bead radius, SDPD's on its fluid and on how
its particles drag it; a pulled drag fixes one (radius, eta) pair, the swimming another (see the
Stokesian page). This job runs the bead robot of ``--preset`` (default ``sdpd_cpu``, the SDPD
``cpu`` robot in an unbounded fluid) on a grid of radii and viscosities at every frequency of
the table, each with the table row's own protocol (the transient it skipped, ``t_start``, and
its ``n_beats``), so both are measured alike. Each (radius, eta, omega) is one run of
`sdpd.stokesian.swim.run_stokes_swim` in
``runs/<name>/a<radius>_eta<eta>[_slip<s>]/omega_<w>_skip<k>_beats<n>``, checkpointed, so an
interrupted grid resumes. ``--slips`` adds a third axis to the grid: the filament beads' axial
slip (`StokesPreset.axial_slip`: a fluid slipping along the flagellum; default 0 only).

Misfit of a grid point, at each frequency of the table: e_v = v / v_SDPD - 1 and
e_kappa = kappa / kappa_SDPD - 1; ``rms`` is the root mean square of both over all frequencies;
the torsion's sign matches where the two signs agree or where SDPD's torsion is within two of its
standard errors of zero (its sign not resolved). A point ``agrees`` when |e_v| <= 0.25,
|e_kappa| <= 0.25 and the sign matches at every frequency (the cross-check's goal).

Writes ``gait_fit.csv`` (one row per run, the Stokes gait beside SDPD's), ``gait_fit_grid.csv``
(one row per grid point, best first: rms, the largest |e_v| and |e_kappa|, sign matches,
agrees) and ``gait_fit.png`` (rms over the grid; the best point's v, kappa and tau against
SDPD's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from microrobot_env import checks
from microrobot_env import io as mrio
from microrobot_experiments.core import cli
from microrobot_experiments.figures.plotting import save_figure
from microrobot_experiments.sdpd_jobs.gait_map import Variant, map_rows
from microrobot_experiments.sdpd_jobs.stokes_gait_table import to_row
from sdpd.gait_table import GaitRow, GaitTable, read_gait_table, write_gait_table
from sdpd.stokesian import swim

__all__ = ["Args", "GOAL", "fit_grid", "main", "misfit", "point_name", "run_grid"]

GOAL = 0.25
"""The cross-check's goal: v and kappa within 25 % (and tau of the same sign)."""

SMOKE_OMEGAS = (3.0, 4.0)


@dataclass
class Args:
    """Fit the Stokesian bead model's radius and viscosity to an SDPD gait table."""

    table: str = ""
    """the SDPD gait table (JSON, `microrobot-sdpd gait-table`) to fit; with --smoke: none needed"""
    radii: tuple[float, ...] = (0.08, 0.10, 0.12, 0.14, 0.17, 0.20)
    """bead radii of the grid (a run costs about 1 / (radius eta): the time step is the beads'
    relaxation time)"""
    etas: tuple[float, ...] = (28.0, 40.0, 56.0, 80.0, 100.0, 140.0)
    """viscosities of the grid"""
    slips: tuple[float, ...] = (0.0,)
    """axial slips of the filament beads on the grid (`StokesPreset.axial_slip`, in units of a
    bead's Stokes mobility; 0: plain RPY beads)"""
    omegas: tuple[float, ...] = ()
    """fit only these of the table's frequencies (default: all of them)"""
    preset: str = "sdpd_cpu"
    """base preset of sdpd.stokesian.swim.PRESETS (its robot is the one fitted)"""
    name: str = "gait_fit"
    """run folder under runs_dir"""
    runs_dir: str = "runs"
    """parent folder of the run folders"""
    copy_to: str = ""
    """also write gait_fit_grid.csv here (e.g. results/gait_fit_grid.csv)"""
    assemble_only: bool = False
    """no new runs: fit the finished runs present"""
    smoke: bool = False
    """seconds-long check: the smoke preset on a 2 x 2 grid fitted to its own gait at one grid
    point, into runs/<name>_smoke (the fit must find that point)"""
    progress: bool = True
    """show a progress bar over the runs"""


def out_dir(args: Args) -> Path:
    return Path(args.runs_dir) / (args.name + ("_smoke" if args.smoke else ""))


def _check(args: Args) -> None:
    for what, values in (("--radii", args.radii), ("--etas", args.etas)):
        if not values or any(not (math.isfinite(x) and x > 0) for x in values):
            raise ValueError(f"{what}={list(values)}: give one or more finite values > 0")
    if not args.slips or any(not (math.isfinite(x) and x >= 0) for x in args.slips):
        raise ValueError(f"--slips={list(args.slips)}: give one or more finite values >= 0 "
                         "(0: no slip)")  # fmt: skip
    checks.choice("--preset", args.preset, sorted(swim.PRESETS))
    if not args.smoke and not args.table:
        raise ValueError("--table: give the SDPD gait table to fit (JSON), or run --smoke")
    if args.table and not Path(args.table).exists():
        raise FileNotFoundError(f"--table={args.table}: no such file")


def _protocol(preset: swim.StokesPreset, row: GaitRow) -> swim.StokesPreset:
    """The preset measuring as the table row did: the same transient, the same beats."""
    return preset.with_(transient_time=row.t_start, measure_beats=row.n_beats)


def _folder(args: Args, point: tuple[float, float, float], preset: swim.StokesPreset,
            omega: float) -> Path:  # fmt: skip
    skip, total = preset.beats(omega)
    run = f"omega_{omega:g}_skip{skip}_beats{total - skip}"
    return out_dir(args) / point_name(*point) / run


def point_name(radius: float, eta: float, slip: float) -> str:
    """a<radius>_eta<eta>, with _slip<s> where the point has a slip: the run folder of a bead
    point (here and in `thrust`)."""
    return f"a{radius:g}_eta{eta:g}" + (f"_slip{slip:g}" if slip else "")


def run_grid(args: Args, target: GaitTable) -> list[dict[str, Any]]:
    """Run (or resume, or with assemble_only read) every (radius, eta, slip, omega) of the grid
    at the target's frequencies and protocols; return one row per finished run."""
    base = swim.PRESETS["smoke" if args.smoke else args.preset]
    jobs = [((a, eta, slip), row) for a in args.radii for eta in args.etas for slip in args.slips
            for row in target.rows]  # fmt: skip
    rows: list[dict[str, Any]] = []
    bar = tqdm(jobs, disable=not args.progress, desc="gait fit", unit="run")
    for (a, eta, slip), row in bar:
        bar.set_postfix_str(f"radius={a:g} eta={eta:g} slip={slip:g} omega={row.omega:g}")
        preset = _protocol(base.with_(radius=a, eta=eta, axial_slip=slip), row)
        folder = _folder(args, (a, eta, slip), preset, row.omega)
        res = swim.run_or_finished(preset, row.omega, folder, args.assemble_only)
        if res is None:
            continue
        v = Variant(f"radius {a:g}, eta {eta:g}, slip {slip:g}",
                    preset={"radius": a, "eta": eta, "axial_slip": slip})  # fmt: skip
        out = map_rows(res, point_name(a, eta, slip), v)
        out["slip"] = slip
        out.update(misfit(out, row))
        rows.append(out)
    if not rows:
        raise FileNotFoundError(f"{out_dir(args)}: no finished runs of the grid to fit")
    return rows


def misfit(stokes: dict[str, Any], sdpd: GaitRow) -> dict[str, Any]:
    """The SDPD gait beside a Stokes run's, and their relative errors and torsion signs.

    tau_sign_match: the signs agree, or SDPD's torsion is within two standard errors of zero
    (it says no sign to miss); tau_resolved: SDPD's torsion is farther than that from zero
    (False for one beat, with no error), so its sign counts for itself."""
    tau_unresolved = abs(sdpd.tau) <= 2 * sdpd.tau_err  # False for a nan error (one beat)
    return {
        "v_sdpd": sdpd.v, "kappa_sdpd": sdpd.kappa, "tau_sdpd": sdpd.tau,
        "tau_se_sdpd": sdpd.tau_err,
        "e_v": stokes["v"] / sdpd.v - 1.0,
        "e_kappa": stokes["kappa"] / sdpd.kappa - 1.0 if sdpd.kappa > 0 else math.inf,
        "tau_sign_match": bool(tau_unresolved or np.sign(stokes["tau"]) == np.sign(sdpd.tau)),
        "tau_resolved": bool(abs(sdpd.tau) > 2 * sdpd.tau_err),
    }  # fmt: skip


def _key(row: dict[str, Any]) -> tuple[float, float, float]:
    """A run row's grid point (radius, eta, slip); rows without a slip have none."""
    return float(row["radius"]), float(row["eta"]), float(row.get("slip", 0.0))


def fit_grid(rows: list[dict[str, Any]], n_omegas: int) -> list[dict[str, Any]]:
    """One row per grid point with all n_omegas frequencies run, best (smallest rms) first."""
    points: dict[tuple[float, float, float], list[dict[str, Any]]] = {}
    for r in rows:
        points.setdefault(_key(r), []).append(r)
    out = []
    for (a, eta, slip), mine in points.items():
        if len(mine) != n_omegas:
            continue
        ev = np.array([float(r["e_v"]) for r in mine])
        ek = np.array([float(r["e_kappa"]) for r in mine])
        max_v, max_k = float(np.abs(ev).max()), float(np.abs(ek).max())
        signs = sum(bool(r["tau_sign_match"]) for r in mine)
        resolved = [r for r in mine if r.get("tau_resolved", False)]
        out.append({
            "radius": a, "eta": eta, "slip": slip,
            "rms": float(np.sqrt(np.mean(np.r_[ev, ek] ** 2))),
            "max_abs_e_v": max_v, "max_abs_e_kappa": max_k,
            "tau_sign_matches": signs, "n_omegas": n_omegas,
            "tau_resolved_matches": sum(bool(r["tau_sign_match"]) for r in resolved),
            "tau_resolved": len(resolved),
            "agrees": bool(max(max_v, max_k) <= GOAL and signs == n_omegas),
            "head_first": sum(float(r["ux"]) < 0 for r in mine),
        })  # fmt: skip
    if not out:
        raise ValueError("no grid point has all the table's frequencies finished")
    return sorted(out, key=lambda p: p["rms"])


def _smoke_target(args: Args) -> GaitTable:
    """The smoke model's own gait at (radii[0], etas[-1], slips[0]): the point the smoke fit
    must find."""
    base = swim.PRESETS["smoke"]
    a, eta, slip = point = (args.radii[0], args.etas[-1], args.slips[0])
    preset = base.with_(radius=a, eta=eta, axial_slip=slip)
    rows = [to_row(swim.run_stokes_swim(preset, w, out_dir=_folder(args, point, preset, w),
                                        progress=False)) for w in SMOKE_OMEGAS]  # fmt: skip
    table = GaitTable(rows, meta={"what": f"smoke target: radius {a:g}, eta {eta:g}"})
    write_gait_table(out_dir(args) / "target.json", table)
    return table


def _rms_map(fig: Any, ax: Any, args: Args, grid: list[dict[str, Any]]) -> None:
    """log10 rms over radius x eta (at the best point's slip); stars where a point agrees."""
    radii, etas = sorted(set(args.radii)), sorted(set(args.etas))
    mine = [p for p in grid if p["slip"] == grid[0]["slip"]]
    rms = np.full((len(etas), len(radii)), np.nan)
    for p in mine:
        if p["radius"] in radii and p["eta"] in etas:
            rms[etas.index(p["eta"]), radii.index(p["radius"])] = p["rms"]
    im = ax.imshow(np.log10(np.maximum(rms, 1e-3)), origin="lower", aspect="auto")
    ax.set_xticks(range(len(radii)), [f"{a:g}" for a in radii], fontsize=7)
    ax.set_yticks(range(len(etas)), [f"{e:g}" for e in etas], fontsize=7)
    ax.set_xlabel("bead radius")
    ax.set_ylabel("eta")
    ax.set_title("log10 rms relative misfit of v, kappa (*: agrees)")
    fig.colorbar(im, ax=ax)
    for p in mine:
        if p["agrees"]:
            ax.plot(radii.index(p["radius"]), etas.index(p["eta"]), "w*", ms=8)


def _rms_against_slip(ax: Any, grid: list[dict[str, Any]]) -> None:
    """rms against the axial slip, one line per (radius, eta); stars where a point agrees."""
    for i, (a, eta) in enumerate(dict.fromkeys((p["radius"], p["eta"]) for p in grid)):
        mine = sorted((p for p in grid if (p["radius"], p["eta"]) == (a, eta)),
                      key=lambda p: p["slip"])  # fmt: skip
        ax.plot([p["slip"] for p in mine], [p["rms"] for p in mine], "o-", color=f"C{i}", ms=3,
                label=f"radius {a:g}, eta {eta:g}")  # fmt: skip
        ax.plot([p["slip"] for p in mine if p["agrees"]],
                [p["rms"] for p in mine if p["agrees"]], "*", color="k", ms=9)  # fmt: skip
    ax.axhline(GOAL, color="k", lw=0.5, ls=":")
    ax.set_yscale("log")
    ax.set_xlabel("axial slip")
    ax.set_title("rms relative misfit of v, kappa (*: agrees)")
    ax.legend(fontsize=7)


def plot(args: Args, rows: list[dict[str, Any]], grid: list[dict[str, Any]], target: GaitTable,
         title: str) -> Path:  # fmt: skip
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(17, 4.2))
    if len(set(args.slips)) > 1:
        _rms_against_slip(axes[0], grid)
    else:
        _rms_map(fig, axes[0], args, grid)
    best = grid[0]
    key_best = (best["radius"], best["eta"], best["slip"])
    mine = [r for r in rows if _key(r) == key_best]
    mine.sort(key=lambda r: float(r["omega"]))
    t = sorted(target.rows, key=lambda r: r.omega)
    for ax, key, err in zip(axes[1:], ("v", "kappa", "tau"), ("v_err", "kappa_err", "tau_err"),
                            strict=True):  # fmt: skip
        ax.errorbar([r.omega for r in t], [getattr(r, key) for r in t],
                    [getattr(r, err) for r in t], fmt="ko-", ms=4, capsize=2,
                    label="SDPD")  # fmt: skip
        ax.plot([float(r["omega"]) for r in mine], [float(r[key]) for r in mine], "s--",
                color="C1",
                label=f"Stokes, radius {best['radius']:g}, eta {best['eta']:g}, "
                      f"slip {best['slip']:g}")  # fmt: skip
        ax.set_xlabel("omega")
        ax.set_title(key)
    axes[3].axhline(0.0, color="k", lw=0.5)
    axes[1].legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    dst = save_figure(fig, out_dir(args) / "gait_fit.png", dpi=120)
    plt.close(fig)
    return dst


def main(args: Args) -> Path:
    _check(args)
    if args.smoke:
        args.radii, args.etas = args.radii[:1] + (args.radii[0] * 1.5,), (50.0, 100.0)
    table = read_gait_table(args.table) if args.table else None
    have = sorted(r.omega for r in table.rows) if table else list(SMOKE_OMEGAS)
    missing = [w for w in args.omegas if w not in have]
    if missing:  # refused before any run
        raise ValueError(f"--omegas: {missing} not among the table's frequencies {have}")
    target = table or _smoke_target(args)
    if args.omegas:
        target.rows = [r for r in target.rows if r.omega in args.omegas]
    rows = run_grid(args, target)
    grid = fit_grid(rows, len(target.rows))
    out = out_dir(args)
    mrio.write_csv(out / "gait_fit.csv", rows)
    mrio.write_csv(out / "gait_fit_grid.csv", grid)
    if args.copy_to and not args.smoke:
        mrio.write_csv(args.copy_to, grid)
    b = grid[0]
    title = (f"{args.table or 'smoke target'}: best radius {b['radius']:g}, eta {b['eta']:g}, "
             f"slip {b['slip']:g}, "
             f"rms {b['rms']:.3f}, max |e_v| {b['max_abs_e_v']:.2f}, max |e_kappa| "
             f"{b['max_abs_e_kappa']:.2f}, tau signs {b['tau_sign_matches']}/{b['n_omegas']} "
             f"({b['tau_resolved_matches']}/{b['tau_resolved']} resolved); "
             f"{sum(p['agrees'] for p in grid)} of {len(grid)} points agree")  # fmt: skip
    png = plot(args, rows, grid, target, title)
    print(title)
    print(f"wrote {out / 'gait_fit_grid.csv'}, {out / 'gait_fit.csv'} and {png}")
    return png


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
