"""The beating robot held in place: its stall thrust in SDPD and in the bead model, and whether
thrust over drag gives each solver's swimming speed (docs/stokesian.md, "The thrust, held in
place").

    NUMBA_NUM_THREADS=1 microrobot-sdpd thrust                     # SDPD `cpu` held + bead points
    microrobot-sdpd thrust --no-sdpd --points 0.14:14 0.2:40      # bead points only
    microrobot-sdpd thrust --assemble-only --copy-to results/thrust.csv
    microrobot-sdpd thrust --assemble-only --include results/thrust_rho10.csv   # join other rows
    microrobot-sdpd thrust --smoke                                # seconds

A free swimmer at low Reynolds number moves at the speed at which the thrust of its beat
balances the drag of its motion. Held in place (its centre of mass fixed, free to turn: the
preset's ``held=True``, `sdpd.hold.Hold` in SDPD, an even force per bead in the bead model), the
same beat pushes on the fluid with the stall force F, measured here along the robot's axis
(> 0 head first) over the same beats as the free runs. With xi the whole robot's axial drag per
flagellum length (pulled through the same box: SDPD's from ``--drag-csv``, the bead model's
`bodies.flagellum_drag(head=True)`), F / (xi L) predicts the free speed; the bead model, where
both are exact, tells how good that prediction is, and the SDPD rows then say whether SDPD's
excess speed is in its thrust or in its drag.

Runs (each checkpointed, resumable): SDPD held runs of ``--preset`` in
``runs/<name>/sdpd_<preset>_held/omega_<w>``; for each bead point ``radius:eta`` of the periodic
bead model in the SDPD box (``radius:eta:slip`` with an axial slip), a free and a held run in
``runs/<name>/a<r>_eta<e>[_slip<s>]/<free|held>/omega_<w>``. The SDPD free gaits come from
``--sdpd-free`` (the table of the same preset's free runs). Writes ``thrust.csv`` (one row per
model, point and frequency) and ``thrust.png``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from microrobot_env import checks
from microrobot_env import io as mrio
from microrobot_experiments.core import cli
from microrobot_experiments.figures.plotting import save_figure
from microrobot_experiments.sdpd_jobs.gait_fit import point_name
from microrobot_experiments.sdpd_jobs.gait_xcheck import CPU_BOX
from sdpd import swim as sdpd_swim
from sdpd.drag import pulled_drag
from sdpd.gait_table import read_gait_table
from sdpd.stokesian import bodies
from sdpd.stokesian import swim as stokes_swim
from sdpd.swim_result import SwimResult

__all__ = ["Args", "DRAG_CASE", "main", "parse_point", "point_label", "read_rows", "thrust_row"]

DRAG_CASE = "cpu_axial_head_melt5000_t20"
"""The SDPD drag case of the whole robot pulled along its axis through the melted `cpu` fluid
(`gait_xcheck_sdpd`), the drag the SDPD thrust is divided by."""

SMOKE_OMEGAS = (3.0,)
AT = 0.75
"""Where along the flagellum the beat amplitude is reported (fraction of its length)."""


@dataclass
class Args:
    """Stall thrust of the held robot in SDPD and in the bead model, against the free speeds."""

    omegas: tuple[float, ...] = (0.6, 1.2)
    """beating frequencies"""
    points: tuple[str, ...] = ("0.311:100", "0.1665:100", "0.0865:100", "0.2:40", "0.17:56",
                               "0.14:14")  # fmt: skip
    """bead points radius:eta[:slip] of the periodic bead model in the SDPD box (the paper's
    radius, the SDPD drags' radii, the swimming fit's points; slip: the filament beads' axial
    slip, `StokesPreset.axial_slip`: docs/stokesian.md)"""
    preset: str = "cpu"
    """SDPD swimming preset of the held runs (and the bead robot's geometry: `sdpd_cpu`)"""
    sdpd: bool = True
    """run (or read) the SDPD held runs; --no-sdpd: the bead points only"""
    stokes: bool = True
    """run (or read) the bead points; --no-stokes: the SDPD held runs only"""
    rho: float | None = None
    """override the SDPD preset's mass density (Table IV: 30; a lighter fluid has less inertia
    at the same viscosity); give the matching --sdpd-free and --drag-case"""
    sdpd_free: str = "microrobot_env/data/sdpd_gaits_bulk.json"
    """gait table of the same preset's free SDPD runs (the shipped bulk table is the melted
    `cpu` one)"""
    drag_csv: str = "results/gait_xcheck_drag.csv"
    """drag table with the SDPD drag case (`microrobot-sdpd gait-xcheck`)"""
    drag_case: str = DRAG_CASE
    """the SDPD case of --drag-csv whose drag per flagellum length divides the SDPD thrust"""
    name: str = "thrust"
    """run folder under runs_dir"""
    runs_dir: str = "runs"
    """parent folder of the run folders"""
    copy_to: str = ""
    """also write thrust.csv here (e.g. results/thrust.csv)"""
    include: tuple[str, ...] = ()
    """thrust.csv tables of other runs (e.g. the SDPD rows at --rho 10) joined to this table and
    its plot"""
    assemble_only: bool = False
    """no new runs: the table of the finished runs present"""
    smoke: bool = False
    """seconds-long check: the smoke presets at omega = 3 (SDPD free run and drag made here)"""
    progress: bool = True
    """show progress bars"""


def parse_point(text: str) -> tuple[float, float, float]:
    """radius:eta or radius:eta:slip -> (radius, eta, slip): radius and eta finite and > 0,
    the axial slip (`StokesPreset.axial_slip`, default 0) finite and >= 0 (a ValueError naming
    the point)."""
    try:
        values = [float(x) for x in text.split(":")]
    except ValueError:
        values = []
    if len(values) not in (2, 3):
        raise ValueError(f"--points: {text!r} is not radius:eta or radius:eta:slip "
                         "(e.g. 0.14:14, 0.48:100:1)")  # fmt: skip
    a, eta, slip = (*values, 0.0)[:3]
    if not all(math.isfinite(x) and x > 0 for x in (a, eta)):
        raise ValueError(f"--points: {text!r}: radius and eta must be finite and > 0")
    if not (math.isfinite(slip) and slip >= 0):
        raise ValueError(f"--points: {text!r}: the slip must be finite and >= 0")
    return a, eta, slip


def point_label(a: float, eta: float, slip: float) -> str:
    """The point as the table and the plot name it (the slip only where there is one)."""
    return f"{a:g}:{eta:g}" + (f":{slip:g}" if slip else "")


def out_dir(args: Args) -> Path:
    return Path(args.runs_dir) / (args.name + ("_smoke" if args.smoke else ""))


def _check(args: Args) -> None:
    if args.rho is not None and not (math.isfinite(args.rho) and args.rho > 0):
        raise ValueError(f"--rho={args.rho!r}: must be finite and > 0")
    if not args.omegas or any(not (math.isfinite(w) and w > 0) for w in args.omegas):
        raise ValueError(f"--omegas={list(args.omegas)}: give one or more finite values > 0")
    for p in args.points:
        parse_point(p)
    for path in args.include:
        if not Path(path).exists():
            raise FileNotFoundError(f"--include={path}: no such file")
    checks.choice("--preset", args.preset, sorted(sdpd_swim.PRESETS))
    if args.sdpd and not args.smoke:
        for what, path in (("--sdpd-free", args.sdpd_free), ("--drag-csv", args.drag_csv)):
            if not Path(path).exists():
                raise FileNotFoundError(f"{what}={path}: no such file")


def _sdpd_drag(args: Args) -> float:
    """The SDPD whole robot's axial drag per flagellum length (--drag-case of --drag-csv)."""
    with open(args.drag_csv, newline="") as fh:
        for row in csv.DictReader(fh):
            if row["model"] == "sdpd" and row["case"] == args.drag_case:
                return float(row["xi"])
    raise ValueError(f"--drag-case={args.drag_case}: no sdpd row of that case in {args.drag_csv}")


def amplitude(res: SwimResult) -> float:
    """The first-harmonic beat amplitude normal to the axis at AT of the flagellum's length."""
    amp = res.waveform().transverse_amplitude
    return float(amp[int(round(AT * (amp.size - 1)))])


def thrust_row(held: SwimResult, xi: float, length: float) -> dict[str, Any]:
    """The stall thrust of a held run along its axis (> 0 head first), its standard error over
    beats, the beat amplitude at AT of the flagellum, and the speed F / (xi L) it predicts."""
    th = held.thrust()
    return {
        "thrust": th["mean"], "thrust_se": th["sem"], "n_beats": int(th["along"].size),
        "amp_held": amplitude(held), "xi_robot": xi, "L": length,
        "v_pred": th["mean"] / (xi * length),
    }  # fmt: skip


def _free_columns(g: Any, heading: float, pred: float, amp: float = math.nan) -> dict[str, Any]:
    """The free run's gait g (v, kappa, tau with errors), its speed signed + head first
    (heading -1) against the held prediction, and its beat amplitude (nan where only its gait
    table is at hand)."""
    signed = -g.v * heading if math.isfinite(heading) else math.nan
    return {"v": g.v, "v_se": g.v_err, "heading": heading, "v_head_first": signed,
            "v_over_pred": signed / pred if pred else math.nan, "amp_free": amp,
            "kappa": g.kappa, "kappa_se": g.kappa_err, "tau": g.tau,
            "tau_se": g.tau_err}  # fmt: skip


def _sdpd_rows(args: Args) -> list[dict[str, Any]]:
    preset = sdpd_swim.resolve("smoke" if args.smoke else args.preset)
    if args.rho is not None:
        preset = sdpd_swim.with_(preset, rho=args.rho)
    held_preset = sdpd_swim.with_(preset, held=True)
    rows = []
    length = preset.robot_params(1.0).n_segments * preset.robot_params(1.0).l_b
    if args.smoke:
        xi = pulled_drag(preset, "axial", t_run=0.5, head=True, progress=False)["xi"]
    else:
        xi = _sdpd_drag(args)
        free = {r.omega: r for r in read_gait_table(args.sdpd_free).rows}
    for w in args.omegas:
        rho = "" if args.rho is None else f"_rho{args.rho:g}"
        folder = out_dir(args) / f"sdpd_{preset.name}{rho}_held" / f"omega_{w:g}"
        if args.assemble_only:
            if not (folder / "result.npz").exists():
                continue
            res = sdpd_swim.load_result(folder / "result.npz")
            if res.t[-1] < res.meta["total_beats"] * res.period - 1e-6 * res.period:
                print(f"SDPD held omega={w:g}: not finished (t={res.t[-1]:.2f}); left out")
                continue
        else:
            res = sdpd_swim.run_swim(held_preset, w, out_dir=folder, progress=args.progress)
        row = {"model": "sdpd", "point": preset.name + rho, "radius": math.nan, "eta": 100.0,
               "omega": w, **thrust_row(res, xi, length)}  # fmt: skip
        if args.smoke:
            f = sdpd_swim.run_swim(preset, w, out_dir=folder.parent.parent / "sdpd_free" /
                                   f"omega_{w:g}", progress=False)  # fmt: skip
            row.update(_free_columns(f.gait(), f.heading(), row["v_pred"], amplitude(f)))
        elif w in free:
            fr = free[w]
            row.update(_free_columns(fr, fr.extra.get("heading", math.nan), row["v_pred"]))
        rows.append(row)
    return rows


def _stokes_rows(args: Args) -> list[dict[str, Any]]:
    base = stokes_swim.PRESETS["smoke" if args.smoke else "sdpd_cpu"]
    box = None if args.smoke else CPU_BOX
    jobs = [(parse_point(p), w) for p in args.points for w in args.omegas]
    rows = []
    bar = tqdm(jobs, disable=not args.progress, desc="thrust, bead points", unit="point")
    for (a, eta, slip), w in bar:
        bar.set_postfix_str(f"radius={a:g} eta={eta:g} slip={slip:g} omega={w:g}")
        preset = base.with_(radius=a, eta=eta, box=box, axial_slip=slip)
        runs = {}
        place = point_name(a, eta, slip)
        for kind, p in (("free", preset), ("held", preset.with_(held=True))):
            folder = out_dir(args) / place / kind / f"omega_{w:g}"
            runs[kind] = stokes_swim.run_or_finished(p, w, folder, args.assemble_only)
        if runs["free"] is None or runs["held"] is None:
            continue
        params = preset.robot_params(w)
        drag = bodies.flagellum_drag(params, a, eta, box=box, head=True, axial_slip=slip)
        row = {"model": "stokes_periodic" if box else "stokes_free",
               "point": point_label(a, eta, slip), "radius": a, "eta": eta, "slip": slip,
               "omega": w, **thrust_row(runs["held"], drag["xi_par"], drag["L"])}  # fmt: skip
        free = runs["free"]
        row.update(_free_columns(free.gait(), free.heading(), row["v_pred"], amplitude(free)))
        rows.append(row)
    return rows


TEXT_COLUMNS = ("model", "point")


def read_rows(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a thrust.csv written by this command (numbers as floats)."""
    need = ("thrust", "thrust_se", "v_pred", "omega")
    rows = mrio.read_csv(path, columns=(*TEXT_COLUMNS, *need),
                         remedy="give a thrust.csv written by microrobot-sdpd thrust")  # fmt: skip
    return [{k: v if k in TEXT_COLUMNS else float(v) for k, v in r.items()} for r in rows]


_PALETTE = [f"C{k}" for k in range(10) if k != 7] + ["#393b79", "#8c6d31", "#843c39", "#637939"]
"""Colours of the bead points: matplotlib's cycle without its grey (the SDPD rows'), then four
dark ones of tab20b."""


def plot(rows: list[dict[str, Any]], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for i, point in enumerate(dict.fromkeys(r["point"] for r in rows)):
        mine = sorted((r for r in rows if r["point"] == point), key=lambda r: r["omega"])
        sdpd = mine[0]["model"] == "sdpd"
        bead = ("s--", _PALETTE[i % len(_PALETTE)])
        fmt, color = ("o-", "k" if point == "cpu" else "0.55") if sdpd else bead
        label = f"SDPD {point}" if sdpd else f"beads {point}"
        axes[0].errorbar([r["omega"] for r in mine], [r["thrust"] for r in mine],
                         [r["thrust_se"] for r in mine], fmt=fmt, color=color, ms=4, capsize=2,
                         label=label)  # fmt: skip
        axes[1].plot([r["v_pred"] for r in mine],
                     [r.get("v_head_first", math.nan) for r in mine], fmt[0], color=color,
                     label=label)  # fmt: skip
    lim = max([abs(r["v_pred"]) for r in rows] + [abs(r.get("v_head_first", 0.0)) for r in rows])
    axes[1].plot([-lim, lim], [-lim, lim], "k:", lw=0.8)
    axes[0].axhline(0.0, color="k", lw=0.5)
    axes[0].set_xlabel("omega")
    axes[0].set_ylabel("stall thrust along the axis (> 0 head first)")
    axes[1].set_xlabel("thrust / (xi_robot L)")
    axes[1].set_ylabel("free speed, head first > 0")
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    dst = save_figure(fig, path, dpi=120)
    plt.close(fig)
    return dst


def main(args: Args) -> Path:
    _check(args)
    if args.smoke:
        args.omegas, args.points = SMOKE_OMEGAS, args.points[:1]
    included = [row for path in args.include for row in read_rows(path)]
    rows = (_sdpd_rows(args) if args.sdpd else []) + (_stokes_rows(args) if args.stokes else [])
    rows += included
    columns = dict.fromkeys(k for r in rows for k in r)  # a row without a free run has fewer
    rows = [{k: r.get(k, math.nan) for k in columns} for r in rows]
    if not rows:
        raise FileNotFoundError(f"{out_dir(args)}: no finished runs")
    out = out_dir(args)
    mrio.write_csv(out / "thrust.csv", rows)
    if args.copy_to and not args.smoke:
        mrio.write_csv(args.copy_to, rows)
    for r in rows:
        print(f"{r['model']:<16} {r['point']:<10} omega={r['omega']:<4g} thrust "
              f"{r['thrust']:+.4g} +- {r['thrust_se']:.2g}  v_pred {r['v_pred']:+.4g}  "
              f"v {r.get('v_head_first', math.nan):+.4g}  amp {r['amp_held']:.3f}")  # fmt: skip
    return plot(rows, out / "thrust.png")


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
