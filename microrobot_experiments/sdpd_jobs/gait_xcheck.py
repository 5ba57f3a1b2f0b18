"""The solver cross-check: SDPD and the Stokesian bead model on the same robot in the same box.

    NUMBA_NUM_THREADS=1 microrobot-sdpd gait-xcheck                # Stokes runs + both tables
    NUMBA_NUM_THREADS=1 microrobot-sdpd gait-xcheck --assemble-only
    NUMBA_NUM_THREADS=1 python -m microrobot_experiments.sdpd_jobs.gait_xcheck_sdpd  # SDPD drag

The robot is the SDPD `cpu` robot (filament spacing 1.2, tau_r = 2; Stokesian preset
``sdpd_cpu``); the SDPD rows are the `cpu` table of the fluid's lattice start, the one shipped
until 2026-12-24 (``results/sdpd_gaits_cpu_lattice.json``: box 17 x 12 x 10, d0 = 12, t < 40
skipped, 5 beats; the shipped table today is case `sdpd_melt5000`) and the SDPD variants of
`SDPD_CASES` (their tables in ``results/``, copied from their ``sdpd_gait_table`` run folders
when those exist).
Each Stokesian case changes one factor (the periodic box by Ewald summation, the viscosity, the
box size, the SDPD pair forces among the robot's own particles, the run length); each (case,
omega) runs in ``runs/<name>/<case>/omega_<w>/``, checkpointed (resumable). Writes

- ``results/gait_xcheck.csv``: columns model, case, box, eta, omega, v, v_se, kappa, kappa_se,
  tau, tau_se, n_beats, t_start, t_end, protocol, what was run;
- ``results/gait_xcheck_drag.csv``: the drag per length of the straight flagellum pulled normal
  to its axis (the Appendix's test) and along it, in SDPD (runs of ``gait_xcheck_sdpd``) and in
  Stokes flow, free and periodic, in the same boxes, with the viscosity the SDPD robot feels and
  the bead radius at which the periodic bead model has SDPD's drag (`SDPD_DRAG_RADIUS`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from microrobot_env import io as mrio
from microrobot_experiments.core import cli
from microrobot_experiments.sdpd_jobs.gait_xcheck_sdpd import (
    DRAG_CASES,
    drag_head,
    drag_preset,
    drag_pull,
)
from microrobot_experiments.sdpd_jobs.gait_xcheck_sdpd import Args as DragArgs
from sdpd.files import atomic_write_bytes
from sdpd.gait_table import read_gait_table
from sdpd.stokesian import bodies, swim

__all__ = [
    "CPU_BOX", "CASES", "FITTED_SLIP", "SDPD_ANISOTROPY_SLIP", "SDPD_CASES", "SDPD_DRAG_RADIUS",
    "SDPD_STEADY_DRAG_RADIUS",
    "SDPD_MELTED_DRAG_FIT", "Args", "main",
    "drag_rows", "sdpd_rows", "stokes_rows",
]  # fmt: skip

REPO = Path(__file__).resolve().parents[2]
CPU_BOX = (17.0, 12.0, 10.0)
OMEGAS = (0.6, 0.8, 1.0, 1.2)
_BOX15 = tuple(1.5 * b for b in CPU_BOX)
_LONG = {"transient_time": 100.0, "measure_beats": 20}
SDPD_DRAG_RADIUS = {"normal": 0.1665, "axial": 0.0865}
"""Bead radii at which the straight flagellum of the periodic bead model in the `cpu` box has the
drag per length SDPD gives it in that box (``results/gait_xcheck_drag.csv``, cases ``cpu`` and
``cpu_axial``: normal 822.5, axial 421.3; `sdpd.stokesian.bodies.radius_for_drag`, to 4 digits:
the column ``radius_matched`` of that table recomputes them, and a test checks the two agree)."""
SDPD_STEADY_DRAG_RADIUS = {"normal": 0.2478, "normal_box1.5": 0.1103}
"""The same for the normal drag of the pull run 20 time units (case ``cpu_t20``: 909.2; the
6-unit pull of case ``cpu`` ends before the flow has relaxed through the periodic box and
reads a drag 10 % lower), and in the 1.5x box, where the bead model has it at a radius of its
own (case ``cpu_box1.5_t20``: 566.4)."""

SDPD_MELTED_DRAG_FIT = {"radius": 1.1931, "eta": 55.89}
"""Bead radius and viscosity at which the periodic bead model in the `cpu` box has both steady
drags of the straight flagellum in the melted Table IV fluid (cases ``cpu_melt5000_t20``,
1117.7, and ``cpu_axial_melt5000_t20``, 596.8: a ratio of 1.873 that beads of 1.19 give;
`sdpd.stokesian.bodies.radius_and_eta_for_drags`, to 4 digits; a test recomputes them from the
drag table). The lattice fluid's ratio, 2.14, has no such fit."""

SDPD_ANISOTROPY_SLIP = 1.066
"""Axial slip (`StokesPreset.axial_slip`) at which the straight flagellum of the paper's beads
(radius 0.311, eta 100) in the `cpu` box has the melted SDPD flagellum's ratio of normal to
axial drag, 1117.7 / 596.8 = 1.873 (cases ``cpu_melt5000_t20``, ``cpu_axial_melt5000_t20``;
to 3 digits; a test recomputes it from the drag table)."""
FITTED_SLIP = 0.8
"""The axial slip at which the paper's beads swim as the melted SDPD robot (d0 = 12) does (the
gait fit over slips 0-1.4 of docs/stokesian.md, "The fluid slipping along the flagellum": best
0.8-0.85; 1.0 against the d0 = 24 table): fitted to SDPD's swimming, not measured."""


def _beads(box: tuple[float, ...], radius: float) -> tuple[str, dict[str, Any], tuple[float, ...]]:
    """A case of CASES: the periodic bead model in box with bead radius radius."""
    return ("stokes_periodic", {"box": box, "radius": radius}, OMEGAS)


CASES: dict[str, tuple[str, dict[str, Any], tuple[float, ...]]] = {
    "free": ("stokes_free", {}, OMEGAS),
    "periodic": ("stokes_periodic", {"box": CPU_BOX}, OMEGAS),
    "free_eta145": ("stokes_free", {"eta": 145.0}, OMEGAS),
    "periodic_eta145": ("stokes_periodic", {"box": CPU_BOX, "eta": 145.0}, OMEGAS),
    "periodic_box1.5": ("stokes_periodic", {"box": _BOX15}, OMEGAS),
    "free_pair_forces": ("stokes_free", {"sdpd_pair_forces": "cpu"}, OMEGAS),
    "periodic_pair_forces": (
        "stokes_periodic",
        {"box": CPU_BOX, "sdpd_pair_forces": "cpu"},
        OMEGAS,
    ),  # fmt: skip
    "free_converged": ("stokes_free", _LONG, OMEGAS),
    "periodic_converged": ("stokes_periodic", {"box": CPU_BOX, **_LONG}, OMEGAS),
    "periodic_a_sdpd_normal": _beads(CPU_BOX, SDPD_DRAG_RADIUS["normal"]),
    "periodic_a_sdpd_axial": _beads(CPU_BOX, SDPD_DRAG_RADIUS["axial"]),
    "periodic_a_sdpd_normal_t20": _beads(CPU_BOX, SDPD_STEADY_DRAG_RADIUS["normal"]),
    "periodic_box1.5_a_sdpd_normal": _beads(_BOX15, SDPD_DRAG_RADIUS["normal"]),
    "periodic_box1.5_a_sdpd_normal_t20": _beads(_BOX15, SDPD_STEADY_DRAG_RADIUS["normal"]),
    "periodic_box1.5_a_sdpd_normal_box1.5_t20": _beads(
        _BOX15, SDPD_STEADY_DRAG_RADIUS["normal_box1.5"]
    ),
    "periodic_box1.5_a_sdpd_axial": _beads(_BOX15, SDPD_DRAG_RADIUS["axial"]),
    "periodic_melt_fit": ("stokes_periodic", {"box": CPU_BOX, **SDPD_MELTED_DRAG_FIT}, OMEGAS),
    "periodic_box1.5_melt_fit": (
        "stokes_periodic",
        {"box": _BOX15, **SDPD_MELTED_DRAG_FIT},
        OMEGAS,
    ),  # fmt: skip
    "periodic_slip_sdpd": (
        "stokes_periodic",
        {"box": CPU_BOX, "axial_slip": SDPD_ANISOTROPY_SLIP},
        OMEGAS,
    ),  # fmt: skip
    "periodic_slip0.8": ("stokes_periodic", {"box": CPU_BOX, "axial_slip": FITTED_SLIP}, OMEGAS),
    "periodic_box1.5_slip0.8": (
        "stokes_periodic",
        {"box": _BOX15, "axial_slip": FITTED_SLIP},
        OMEGAS,
    ),  # fmt: skip
}
"""Stokesian cases: (model, changes of preset sdpd_cpu, frequencies)."""


@dataclass
class Args:
    """SDPD against Stokes (free and periodic) on the SDPD `cpu` robot."""

    cases: list[str] = field(default_factory=lambda: list(CASES))
    """Stokesian cases to run"""
    name: str = "gait_xcheck"
    """run folder under runs_dir"""
    runs_dir: str = "runs"
    """parent folder of the run folders (the SDPD drag results are read from it too)"""
    out: str = "results/gait_xcheck.csv"
    """the cross-check table"""
    drag_out: str = "results/gait_xcheck_drag.csv"
    """the drag table"""
    assemble_only: bool = False
    """no new runs: tables from the finished runs"""
    progress: bool = True
    """show a progress bar over the runs"""


def _box_text(box: Any) -> str:
    return "free" if box is None else "x".join(f"{b:g}" for b in box)


_SDPD_PROTOCOL = "SDPD cpu: d0 = 12, tau_r = 2, t < 40 skipped, 5 beats"
SDPD_CASES: dict[str, tuple[str, str, str]] = {
    "sdpd_cpu": (
        "results/sdpd_gaits_cpu_lattice.json",
        "",
        _SDPD_PROTOCOL + "; the fluid's lattice start",
    ),
    "sdpd_no_robot_pairs": (
        "results/sdpd_gaits_cpu_no_robot_pairs.json",
        "sdpd_gaits_cpu_bulk_no_robot_pairs",
        _SDPD_PROTOCOL + "; no pair forces between two robot particles (robot_pairs=False)",
    ),
    "sdpd_box1.5": (
        "results/sdpd_gaits_cpu_box1.5.json",
        "sdpd_gaits_cpu_bulk_box1.5",
        _SDPD_PROTOCOL + "; the box 1.5 x the cpu box along each axis (25.5 x 18 x 15)",
    ),
    "sdpd_rho10": (
        "results/sdpd_gaits_cpu_rho10.json",
        "sdpd_gaits_cpu_bulk_rho10",
        _SDPD_PROTOCOL + "; a fluid 3 x lighter at the same viscosity (rho = 10, Table IV: 30)",
    ),
    "sdpd_d0_24": (
        "results/sdpd_gaits_cpu_d0_24.json",
        "sdpd_gaits_cpu_bulk_d0-24",
        _SDPD_PROTOCOL.replace("d0 = 12", "d0 = 24") + "; twice the particles (spacing 0.347)",
    ),
    "sdpd_rho3": (
        "results/sdpd_gaits_cpu_rho3.json",
        "sdpd_gaits_cpu_bulk_rho3_dt0.0004",
        _SDPD_PROTOCOL + "; a fluid 10 x lighter at the same viscosity (rho = 3), dt 0.0004",
    ),
    "sdpd_rho3_beats10": (
        "results/sdpd_gaits_cpu_rho3_beats10.json",
        "sdpd_gaits_cpu_bulk_rho3_dt0.0004_beats10",
        _SDPD_PROTOCOL.replace("5 beats", "10 beats") + "; rho = 3, dt 0.0004, run 2 x longer",
    ),
    "sdpd_cpu_beats20": (
        "results/sdpd_gaits_cpu_beats20.json",
        "sdpd_gaits_cpu_bulk_beats20",
        _SDPD_PROTOCOL.replace("5 beats", "20 beats") + "; the shipped model, run 4 x longer",
    ),
    "sdpd_rho10_beats20": (
        "results/sdpd_gaits_cpu_rho10_beats20.json",
        "sdpd_gaits_cpu_bulk_rho10_beats20",
        _SDPD_PROTOCOL.replace("5 beats", "20 beats") + "; rho = 10, run 4 x longer",
    ),
    "sdpd_rho10_box1.5": (
        "results/sdpd_gaits_cpu_rho10_box1.5.json",
        "sdpd_gaits_cpu_bulk_box1.5_rho10",
        _SDPD_PROTOCOL.replace("5 beats", "10 beats")
        + "; rho = 10 in the box 1.5 x the cpu box along each axis (25.5 x 18 x 15)",
    ),
    "sdpd_rho10_box1.5_beats20": (
        "results/sdpd_gaits_cpu_rho10_box1.5_beats20.json",
        "sdpd_gaits_cpu_bulk_box1.5_rho10_beats20",
        _SDPD_PROTOCOL.replace("5 beats", "20 beats")
        + "; rho = 10 in the 1.5 x box, the 10-beat run continued",
    ),
    "sdpd_rho3_box1.5": (
        "results/sdpd_gaits_cpu_rho3_box1.5.json",
        "sdpd_gaits_cpu_bulk_box1.5_rho3_dt0.0004",
        _SDPD_PROTOCOL + "; rho = 3 (dt 0.0004) in the 1.5 x box",
    ),
    "sdpd_melt5000": (
        "results/sdpd_gaits_cpu_melt5000.json",
        "sdpd_gaits_cpu_bulk_melt5000",
        _SDPD_PROTOCOL + "; the fluid melted first (5,000 steps at k_B T = 1, the robot held)",
    ),
    "sdpd_melt5000_box1.5": (
        "results/sdpd_gaits_cpu_melt5000_box1.5.json",
        "sdpd_gaits_cpu_bulk_box1.5_melt5000",
        _SDPD_PROTOCOL + "; the fluid melted first, in the 1.5 x box",
    ),
    "sdpd_melt5000_rho10": (
        "results/sdpd_gaits_cpu_rho10_melt5000.json",
        "sdpd_gaits_cpu_bulk_rho10_melt5000",
        _SDPD_PROTOCOL + "; the fluid melted first, rho = 10",
    ),
    "sdpd_melt5000_beats20": (
        "results/sdpd_gaits_cpu_melt5000_beats20.json",
        "sdpd_gaits_cpu_bulk_melt5000_beats20",
        _SDPD_PROTOCOL.replace("5 beats", "20 beats") + "; the fluid melted first",
    ),
    "sdpd_melt5000_no_robot_pairs": (
        "results/sdpd_gaits_cpu_no_robot_pairs_melt5000.json",
        "sdpd_gaits_cpu_bulk_no_robot_pairs_melt5000",
        _SDPD_PROTOCOL + "; the fluid melted first; no pair forces between two robot particles",
    ),
}
"""SDPD cases: (the gait table read, from the repository root; the `sdpd_gait_table` run folder
under runs_dir whose gait_table.json is copied there first when it exists, "" none; protocol).
The cases of the lattice start ran with ``--preset cpu --melt-steps 0`` (``L`` below; the `cpu`
preset's start before it melted its fluid): `sdpd_no_robot_pairs` by ``NUMBA_NUM_THREADS=1
python -m microrobot_experiments.sdpd_jobs.gait_table L --no-robot-pairs --omegas 1.2 0.6``,
`sdpd_box1.5` by ``... L --box-scale 1.5 --omegas 1.2 --measure-beats 20``, `sdpd_rho10` by
``... L --rho 10 --omegas 1.2 0.6``, `sdpd_d0_24` by ``... L --d0 24 --omegas 1.2``,
`sdpd_rho3` by ``... L --rho 3 --dt-pref 0.0004 --omegas 1.2``, `sdpd_rho10_box1.5` by ``... L
--rho 10 --box-scale 1.5 --measure-beats 10 --omegas 1.2``, `sdpd_rho3_box1.5` by ``... L --rho
3 --dt-pref 0.0004 --box-scale 1.5 --omegas 1.2`` (their default run folders);
`sdpd_rho10_box1.5_beats20` resumes a copy of the `sdpd_rho10_box1.5` folder with ``... L --name
<folder> --measure-beats 20``; `sdpd_cpu_beats20`, `sdpd_rho10_beats20` and `sdpd_rho3_beats10`
resume copies of the `cpu`, `rho = 10` and `rho = 3` run folders with ``... L --name <folder>
--measure-beats 20 --omegas 1.2`` (10 for rho = 3); `sdpd_melt5000` by ``... --preset cpu
--melt-steps 5000 --omegas 1.2 0.6`` and `sdpd_melt5000_box1.5` by ``... --preset cpu
--melt-steps 5000 --box-scale 1.5 --omegas 1.2``; `sdpd_melt5000_rho10` by ``... --preset cpu
--rho 10 --melt-steps 5000`` (one run per frequency); `sdpd_melt5000_beats20` resumes a copy of
the `sdpd_melt5000` run folder with ``--name <folder>
--melt-steps 5000 --measure-beats 20 --omegas 0.6 1.2``; `sdpd_melt5000_no_robot_pairs` by
``... --preset cpu --no-robot-pairs --omegas 0.6``."""


def sdpd_rows(runs_dir: str | None = None) -> list[dict[str, Any]]:
    """The SDPD tables of SDPD_CASES as cross-check rows (a case whose table is missing has
    none). runs_dir: first copy each finished run's table from there into results/."""
    rows = []
    for case, (table, run, protocol) in SDPD_CASES.items():
        src = Path(runs_dir) / run / "gait_table.json" if runs_dir and run else None
        if src is not None and src.exists():
            atomic_write_bytes(REPO / table, src.read_bytes())
        if not (REPO / table).exists():
            continue
        t = read_gait_table(REPO / table)
        box = t.meta.get("preset_params", {}).get("box", list(CPU_BOX))
        rows += [{"model": "sdpd", "case": case, "box": _box_text(box), "eta": 100.0,
                  "omega": r.omega, "v": r.v, "v_se": r.v_err, "kappa": r.kappa,
                  "kappa_se": r.kappa_err, "tau": r.tau, "tau_se": r.tau_err,
                  "n_beats": r.n_beats, "t_start": r.t_start, "t_end": r.t_end,
                  "protocol": protocol, "what": table} for r in t.rows]  # fmt: skip
    return rows


def stokes_rows(args: Args) -> list[dict[str, Any]]:
    """Run (or resume, or only read with assemble_only) the Stokesian cases."""
    jobs = [(c, w) for c in args.cases for w in CASES[c][2]]
    rows = []
    for case, w in tqdm(jobs, disable=not args.progress, desc="xcheck", unit="run"):
        model, changes, _ = CASES[case]
        preset = swim.PRESETS["sdpd_cpu"].with_(**changes)
        folder = Path(args.runs_dir) / args.name / case / f"omega_{w:g}"
        res = swim.run_or_finished(preset, w, folder, args.assemble_only)
        if res is None:
            continue
        g = res.gait()
        rows.append({"model": model, "case": case, "box": _box_text(preset.box),
                     "eta": preset.eta, "omega": w, "v": g.v, "v_se": g.v_err,
                     "kappa": g.kappa, "kappa_se": g.kappa_err, "tau": g.tau,
                     "tau_se": g.tau_err, "n_beats": g.n_beats, "t_start": res.t_start,
                     "t_end": float(res.t[-1]),
                     "protocol": f"t < {preset.transient_time:g} skipped, "
                                 f"{preset.measure_beats} beats",
                     "what": f"preset sdpd_cpu + {json.dumps(changes)}; "
                             f"{res.meta.get('run_seconds', math.nan):.0f} s"})  # fmt: skip
    return rows


def _old_rows(path: str, columns: tuple[str, ...]) -> list[dict[str, str]]:
    """The rows of the table at path, [] if there is none."""
    return mrio.read_csv(path, columns=columns) if Path(path).exists() else []


def with_kept_rows(path: str, fresh: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The Stokesian rows in CASES order: the fresh ones, and for each (case, omega) not run
    now (not in --cases, or its run folder gone or unfinished) the row the table at path
    already holds, so that running one case, or assembling after the run folders were cleaned,
    never drops the others."""
    have = {(r["case"], float(r["omega"])): r for r in fresh}
    for r in _old_rows(path, ("model", "case", "omega")):
        if r["model"] != "sdpd" and r["case"] in CASES:
            have.setdefault((r["case"], float(r["omega"])), r)
    order = list(CASES)
    return [have[k] for k in sorted(have, key=lambda k: (order.index(k[0]), k[1]))]


_DRAG_COLUMNS = ("model", "case", "pull", "box", "d0", "force", "t_run", "xi", "xi_se",
                 "eta_felt", "radius_matched")  # fmt: skip


def _drag_row(**values: Any) -> dict[str, Any]:
    """One row of the drag table in its column order, blank where a value does not apply.
    The Stokes drags are rounded to 10 significant digits: their solves differ in the last
    digits between BLAS builds, and a rerun should not rewrite the committed table."""
    row = {"d0": "", "force": "", "t_run": "", "xi_se": 0.0, "eta_felt": "", "radius_matched": "",
           **values}  # fmt: skip
    if str(row.get("model", "")).startswith("stokes"):
        row["xi"] = float(f"{float(row['xi']):.10g}")
    if values.get("model") == "sdpd" and not row["t_run"]:
        row["t_run"] = DragArgs.t_run  # rows written before the column all ran the default
    return {k: row[k] for k in _DRAG_COLUMNS}


def drag_rows(args: Args) -> list[dict[str, Any]]:
    """Drag per length of the straight flagellum, pulled normal to it (free to rotate) or along
    it: SDPD (where run, else the row the table at args.drag_out has) and Stokes."""
    old = _old_rows(args.drag_out, ("model", "case"))
    params = swim.PRESETS["sdpd_cpu"].robot_params(1.0)
    a = swim.PRESETS["sdpd_cpu"].radius
    key = {"normal": "xi_y_free", "axial": "xi_par"}
    free = bodies.flagellum_drag(params, a, 100.0)
    rows = [_drag_row(model="stokes_free", case=case, pull=pull, box="free", xi=free[key[pull]])
            for case, pull in (("free", "normal"), ("free_axial", "axial"))]  # fmt: skip
    for case in DRAG_CASES:
        box, pull, head = drag_preset(case).box, drag_pull(case), drag_head(case)
        xi_p = bodies.flagellum_drag(params, a, 100.0, box=box, head=head)[key[pull]]
        rows.append(_drag_row(model="stokes_periodic", case=case, pull=pull,
                              box=_box_text(box), xi=xi_p))  # fmt: skip
        p = Path(args.runs_dir) / args.name / f"sdpd_drag_{case}.json"
        if not p.exists():  # run folder gone: keep the row the table has
            rows += [_drag_row(**r) for r in old if r["model"] == "sdpd" and r["case"] == case]
            continue
        d = mrio.read_json(p)
        rows.append(_drag_row(
            model="sdpd", case=case, pull=pull, box=_box_text(d["box"]), d0=d["d0"],
            force=d["F_r"], t_run=round(d["t"][-1], 6), xi=d["xi"], xi_se=d["xi_err"],
            # Stokes drag is linear in eta: the viscosity of the Stokes fluid whose periodic
            # drag in the same box equals SDPD's; and the bead radius that gives it at eta = 100
            eta_felt=100.0 * d["xi"] / xi_p,
            radius_matched=bodies.radius_for_drag(params, d["xi"], pull, tuple(d["box"]),
                                                  head=head),
        ))  # fmt: skip
    return rows


def main(args: Args) -> int:
    unknown = [c for c in args.cases if c not in CASES]
    if unknown:
        raise ValueError(f"--cases: {unknown} not among {sorted(CASES)}")
    rows = sdpd_rows(args.runs_dir) + with_kept_rows(args.out, stokes_rows(args))
    mrio.write_csv(args.out, rows)
    print(f"wrote {args.out} ({len(rows)} rows)")
    drag = drag_rows(args)
    mrio.write_csv(args.drag_out, drag)
    print(f"wrote {args.drag_out} ({len(drag)} rows)")
    return 0


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
