"""Gait table of the bead robot in a Stokes fluid (RPY / RPY-Blake), beside the SDPD tables.

    NUMBA_NUM_THREADS=1 microrobot-sdpd stokes-table --ship            # bulk (Fig. 2)
    NUMBA_NUM_THREADS=1 microrobot-sdpd stokes-table --wall --ship     # wall (Fig. 3)
    NUMBA_NUM_THREADS=1 microrobot-sdpd stokes-table --scan            # omega 0.4 .. 1.6
    microrobot-sdpd stokes-table --scan --plot-only                    # the figure

runs the robot of `sdpd.stokesian` (preset `paper`: the paper's geometry with the filament
spacing and bead radius calibrated to kappa_f = 7938.6 and xi_perp = 502.7) at each frequency,
each run in `runs/<name>/omega_<w>/result.npz` (rewritten every few beats with the positions, so an
interrupted invocation resumes), then writes `runs/<name>/gait_table.json` (+ `.csv`) in the
gait-table format of `sdpd.gait_table`: per frequency the beat-averaged speed, curvature and torsion
of the centre of mass (body-frame estimate of `sdpd.analysis`) with jackknife errors over the
measured beats. `--ship` copies it to `microrobot_env/data/stokes_gaits_<bulk|wall>.json`.
`--plot-only` draws v, kappa, tau against omega from the table (and the shipped SDPD table).
"""

from __future__ import annotations

import math
import re
import shutil
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from microrobot_env import checks
from microrobot_experiments.core import cli
from sdpd.gait_table import GaitRow, GaitTable, git_commit, read_gait_table, write_gait_table
from sdpd.stokesian import swim

REPO = Path(__file__).resolve().parents[2]
SCAN = tuple(round(0.4 + 0.1 * k, 10) for k in range(13))


@dataclass
class Args:
    """Measure a gait table with Stokesian (RPY bead) swimming runs."""

    preset: str = "paper"
    """bead-model preset of sdpd.stokesian.swim.PRESETS: paper, sdpd_cpu or smoke"""
    omegas: tuple[float, ...] = (0.6, 0.8, 1.0, 1.2)
    """beating frequencies (Table IV)"""
    scan: bool = False
    """use the 13 frequencies 0.4, 0.5, ..., 1.6 instead of omegas (Fig. 2-like curves)"""
    wall: bool = False
    """above a no-slip plane (Fig. 3) instead of in bulk (Fig. 2)"""
    eta: float | None = None
    """override the preset's viscosity (145: the SDPD fluid's effective viscosity at d0 = 12)"""
    radius: float | None = None
    """override the preset's bead radius (e.g. 0.12: between the radii at which the bead model
    has the SDPD `cpu` robot's axial and normal drags, docs/stokesian.md)"""
    slip: float | None = None
    """override the filament beads' axial slip (`StokesPreset.axial_slip`; 0.8: the slip at
    which the SDPD `cpu` robot's bulk gaits are matched, docs/stokesian.md)"""
    transient_time: float | None = None
    """override the time skipped before measuring"""
    measure_beats: int | None = None
    """override the number of measured beats"""
    name: str = ""
    """run folder under runs_dir; default stokes_gaits_<preset>_<bulk|wall>[_scan]"""
    runs_dir: str = "runs"
    """parent folder of the run folders"""
    assemble_only: bool = False
    """do not simulate; build the table from the runs present"""
    plot_only: bool = False
    """only draw runs/<name>/gait_table.png from the table"""
    ship: bool = False
    """copy the table to microrobot_env/data/stokes_gaits_<bulk|wall>.json"""
    ship_as: str = ""
    """with --ship: the shipped file's name instead (e.g. stokes_gaits_thin_bulk for the
    thin-bead table; letters, digits and _ only)"""
    smoke: bool = False
    """seconds-long check: smoke preset, two frequencies, into runs/<name>_smoke"""
    progress: bool = True
    """show progress bars"""


def preset_of(args: Args) -> swim.StokesPreset:
    p = swim.PRESETS[args.preset]
    changes: dict[str, Any] = {}
    if args.eta is not None:
        changes["eta"] = args.eta
    if args.radius is not None:
        changes["radius"] = args.radius
    if args.slip is not None:
        changes["axial_slip"] = args.slip
    if args.transient_time is not None:
        changes["transient_time"] = args.transient_time
    if args.measure_beats is not None:
        changes["measure_beats"] = args.measure_beats
    return p.with_(**changes) if changes else p


def run_dir(args: Args) -> Path:
    env = "wall" if args.wall else "bulk"
    name = args.name or f"stokes_gaits_{args.preset}_{env}" + ("_scan" if args.scan else "")
    return Path(args.runs_dir) / (name + ("_smoke" if args.smoke else ""))


def simulate(args: Args) -> None:
    for w in args.omegas:
        t0 = time.perf_counter()
        out = run_dir(args) / f"omega_{w:g}"
        res = swim.run_stokes_swim(preset_of(args), w, wall=args.wall, out_dir=out,
                                   progress=args.progress)  # fmt: skip
        sec = time.perf_counter() - t0
        print(f"omega={w:g}: t={res.t[-1]:.1f}, {res.meta['total_beats']} beats, {sec:.1f} s "
              f"(simulated in all: {res.meta['run_seconds']:.1f} s)")  # fmt: skip


def to_row(res: swim.StokesResult) -> GaitRow:
    g = res.gait()
    s = res.series()
    m = res.meta
    measured = slice(m["skip_beats"], None)
    extra: dict[str, Any] = {
        "err_kind": "jackknife standard error over the measured beats (deterministic runs: "
        "the beat-to-beat change left by the transient)",
        "per_beat_kappa_last": [float(k) for k in s["kappa"][measured][-3:]],
        "per_beat_tau_last": [float(k) for k in s["tau"][measured][-3:]],
        # a deterministic run's jackknife error misses a slow drift: the change of the per-beat
        # values from the first to the last five measured beats shows it
        "drift": {
            k: float(s[k][measured][-5:].mean() - s[k][measured][:5].mean())
            for k in ("v", "kappa", "tau")
        },
        "dt": m["dt"],
        "steps_per_beat": m["steps_per_beat"],
        "skip_beats": m["skip_beats"],
        "n_beads": m["n_beads"],
        "run_seconds": m.get("run_seconds"),
    }
    if m["wall"]:
        h = res.height[res.t >= res.t_start]
        extra.update(height_mean=float(h.mean()), height_min=float(h.min()),
                     height_final=float(res.height[-1]), wall_contacts=m["wall_contacts"],
                     planar_gait={"v": g.v, "kappa": g.kappa, "tau": 0.0})  # fmt: skip
    return GaitRow(omega=m["omega"], v=g.v, kappa=g.kappa, tau=g.tau, v_err=g.v_err,
                   kappa_err=g.kappa_err, tau_err=g.tau_err, n_beats=g.n_beats,
                   t_start=res.t_start, t_end=float(res.t[-1]), extra=extra)  # fmt: skip


def assemble(args: Args) -> Path | None:
    out = run_dir(args)
    rows, seconds = [], []
    for w in args.omegas:
        p = out / f"omega_{w:g}" / "result.npz"
        if not p.exists():
            continue
        res, _ = swim.load_stokes_result(p)
        if not res.meta.get("complete"):
            print(f"omega={w:g}: run not finished (t={res.t[-1]:.1f}); left out of the table")
            continue
        rows.append(to_row(res))
        seconds.append(res.meta["run_seconds"])
    if not rows:
        print("no finished runs: no table")
        return None
    preset = preset_of(args)
    meta = {
        "preset": f"stokes_{args.preset}",
        "preset_params": preset.to_dict(),
        "model": "overdamped bead robot, dx/dt = M(x) F(x, t); M the Rotne-Prager-Yamakawa "
        + ("Blake (Swan-Brady) mobility above the no-slip plane z = 0" if args.wall else
           "mobility in an unbounded fluid") + ", overlapping beads included (sdpd.stokesian)",
        "resolution": {"n_beads": rows[0].extra["n_beads"], "bead_radius": preset.radius,
                       "filament_spacing": preset.filament_spacing, "eta": preset.eta},
        "estimator": "body-frame twist (U, W) of the centre of mass per beat, averaged over the "
        "beats after the start-up transient -> v=|U|, kappa=|WxU|/|U|^2, tau=W.U/|U|^2; "
        "leave-one-beat-out jackknife errors (sdpd.analysis.estimate_gait)",
        "seconds_total": float(sum(seconds)),
        "command": "python -m microrobot_experiments.sdpd_jobs.stokes_gait_table "
        + " ".join(sys.argv[1:]),
        "commit": git_commit(REPO, paths=("sdpd", str(Path(__file__).relative_to(REPO)))),
        "args": asdict(args),
    }  # fmt: skip
    table = GaitTable(rows, environment="wall" if args.wall else "bulk", meta=meta)
    path = write_gait_table(out / "gait_table.json", table)
    print(table.to_csv())
    if args.ship and not args.smoke:
        stem = args.ship_as or f"stokes_gaits_{table.environment}"
        dst = REPO / "microrobot_env" / "data" / f"{stem}.json"
        for src, d in ((path, dst), (path.with_suffix(".csv"), dst.with_suffix(".csv"))):
            tmp = d.with_name(d.name + ".tmp")
            shutil.copyfile(src, tmp)
            tmp.replace(d)
        print(f"shipped to {dst}")
    return path


def plot(args: Args) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = read_gait_table(run_dir(args) / "gait_table.json")
    env = table.environment
    sdpd_path = REPO / "microrobot_env" / "data" / f"sdpd_gaits_{env}.json"
    others = {"SDPD cpu": read_gait_table(sdpd_path)} if sdpd_path.exists() else {}
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2))
    for label, t, style in [("Stokes (RPY)", table, "o-")] + [
        (k, v, "s--") for k, v in others.items()
    ]:
        w = np.array([r.omega for r in t.rows])
        for ax, key in zip(axes, ("v", "kappa", "tau"), strict=True):
            y = np.array([getattr(r, key) for r in t.rows])
            e = np.array([getattr(r, key + "_err") for r in t.rows], dtype=float)
            ax.errorbar(w, y, yerr=np.nan_to_num(e), fmt=style, ms=4, capsize=2, label=label)
    for ax, lab in zip(axes, ("speed v", "curvature kappa", "torsion tau"), strict=True):
        ax.set_xlabel("omega")
        ax.set_title(lab)
    axes[2].axhline(0.0, color="k", lw=0.5)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"gaits, {env} ({table.meta.get('preset')})")
    fig.tight_layout()
    dst = run_dir(args) / "gait_table.png"
    fig.savefig(dst, dpi=120)
    plt.close(fig)
    print(f"wrote {dst}")
    return dst


def main(args: Args) -> Path | None:
    if args.smoke:
        args.preset, args.omegas, args.scan = "smoke", (3.0, 4.0), False
    if args.scan:
        args.omegas = SCAN
    checks.choice("preset", args.preset, sorted(swim.PRESETS))
    if not args.omegas or any(not (math.isfinite(w) and w > 0) for w in args.omegas):
        raise ValueError(f"omegas={args.omegas!r}: frequencies must be finite and > 0")
    if args.eta is not None and not (math.isfinite(args.eta) and args.eta > 0):
        raise ValueError(f"eta={args.eta!r}: must be finite and > 0")
    if args.radius is not None and not (math.isfinite(args.radius) and args.radius > 0):
        raise ValueError(f"radius={args.radius!r}: the bead radius must be finite and > 0")
    if args.slip is not None and not (math.isfinite(args.slip) and args.slip >= 0):
        raise ValueError(f"slip={args.slip!r}: the axial slip must be finite and >= 0")
    if args.ship_as and not re.fullmatch(r"[A-Za-z0-9_]+", args.ship_as):
        raise ValueError(f"ship_as={args.ship_as!r}: letters, digits and _ only (a file stem)")
    if args.plot_only:
        return plot(args)
    if not args.assemble_only:
        simulate(args)
    return assemble(args)


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
