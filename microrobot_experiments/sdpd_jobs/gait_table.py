"""Gait table from SDPD swimming runs (Figs. 2, 3): one run per beating frequency, then the table.

    NUMBA_NUM_THREADS=1 python -m microrobot_experiments.sdpd_jobs.gait_table --preset cpu --ship

runs the robot at each frequency (bulk, or near a wall with `--wall`), each in
`runs/<name>/omega_<w>/` with checkpoints (`checkpoint.npz`) and samples (`result.npz`), so an
interrupted or `--max-beats`-limited invocation resumes where it stopped. Then it writes
`runs/<name>/gait_table.json` (+ `.csv`): per frequency the beat-averaged speed, curvature and
torsion of the centre of mass (body-frame estimate, sdpd.analysis) with standard errors over the
beats after the start-up transient, the preset, resolution, units, command and commit. `--ship`
copies the table to `microrobot_env/data/sdpd_gaits_<bulk|wall>.json`, where the environment's
loader finds it (an existing shipped table only with `--force`). `--assemble-only` rebuilds the
table from finished runs without simulating. The estimated cost (particle-steps and minutes at
the solver's measured speed, `sdpd.cost`) is printed before the runs start; `--snapshot-every N`
writes extended-XYZ frames of robot and fluid that OVITO and ASE read.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from microrobot_env import checks
from microrobot_experiments.core import cli
from sdpd import swim
from sdpd.cost import estimate
from sdpd.files import GAIT_TABLE_SOURCES, atomic_write_bytes, git_commit
from sdpd.gait_table import GaitTable, write_gait_table

REPO = Path(__file__).resolve().parents[2]


@dataclass
class Args:
    """Measure a gait table with SDPD swimming runs."""

    preset: str = "tiny"
    """swimming preset of sdpd.swim.PRESETS: paper, cpu, tiny or smoke"""
    omegas: tuple[float, ...] = (0.6, 0.8, 1.0, 1.2)
    """beating frequencies (Table IV)"""
    wall: bool = False
    """near a wall at the bottom of the box (Fig. 3) instead of bulk (Fig. 2)"""
    name: str = ""
    """run folder under runs_dir; default sdpd_gaits_<preset>_<bulk|wall>, with _no_robot_pairs,
    _box<scale>, _d0-<d0>, _rho<rho> and _dt<dt_pref> for those options and _melt<steps> when
    the fluid is melted (the cpu and paper presets' default: _melt5000)"""
    runs_dir: str = "runs"
    """parent folder of the run folders"""
    seed: int = 0
    """seed of the fluid lattice jitter and of the random pair forces"""
    measure_beats: int | None = None
    """override the preset's measured beats (extends finished runs; the runs resume)"""
    robot_pairs: bool = True
    """SDPD pair forces between two particles of the robot; --no-robot-pairs leaves them out
    (the preset's robot_pairs=False; docs/stokesian.md, "Cross-check")"""
    box_scale: float = 1.0
    """scale the preset's box by this factor along each axis (the robot and resolution kept; the
    cross-check's box-size runs, docs/stokesian.md); not with --ship"""
    d0: float | None = None
    """override the preset's number density of fluid, robot and wall particles (a finer fluid:
    the cross-check's resolution runs, docs/stokesian.md); not with --ship"""
    rho: float | None = None
    """override the mass density of fluid, robot and wall (Table IV: 30; a lighter fluid has
    less inertia at the same viscosity: the cross-check's inertia runs); not with --ship"""
    dt_pref: float | None = None
    """override the preset's preferred time step (Table IV: 0.002; each beat is a whole number
    of steps near it): a lighter fluid needs a shorter one for the viscous limit; not with --ship"""
    melt_steps: int | None = None
    """override the preset's steps at k_B T = 1 that melt the fluid's starting lattice before
    each run, the robot held fixed (cpu and paper: 5,000; 0 starts from the lattice;
    docs/stokesian.md, "The melted fluid"); not with --ship"""
    max_beats: int | None = None
    """simulate at most this many beats per frequency in this invocation (then resume later)"""
    assemble_only: bool = False
    """do not simulate; build the table from the runs present"""
    ship: bool = False
    """copy the table to microrobot_env/data/sdpd_gaits_<bulk|wall>.json"""
    force: bool = False
    """with --ship: overwrite a shipped table that exists (refused otherwise, before any run)"""
    snapshot_every: int = 0
    """steps between extended-XYZ frames of robot and fluid (omega_<w>/traj.xyz; OVITO, ASE)"""
    smoke: bool = False
    """seconds-long check: smoke preset, two high frequencies, into runs/<name>_smoke"""
    progress: bool = True
    """show progress bars"""


def run_dir(args: Args) -> Path:
    env = "wall" if args.wall else "bulk"
    melt_steps = preset_of(args).melt_steps
    variant = (
        ("" if args.robot_pairs else "_no_robot_pairs")
        + ("" if args.box_scale == 1.0 else f"_box{args.box_scale:g}")
        + ("" if args.d0 is None else f"_d0-{args.d0:g}")
        + ("" if args.rho is None else f"_rho{args.rho:g}")
        + ("" if args.dt_pref is None else f"_dt{args.dt_pref:g}")
        + ("" if melt_steps == 0 else f"_melt{melt_steps}")
    )
    name = args.name or f"sdpd_gaits_{args.preset}_{env}{variant}"
    return Path(args.runs_dir) / (name + ("_smoke" if args.smoke else ""))


def preset_of(args: Args) -> swim.SwimPreset:
    p = swim.PRESETS[args.preset]
    if args.measure_beats is not None:
        p = swim.with_(p, measure_beats=args.measure_beats)
    if not args.robot_pairs:
        p = swim.with_(p, robot_pairs=False)
    if args.box_scale != 1.0:
        p = swim.with_(p, box=tuple(args.box_scale * b for b in p.box))
    if args.d0 is not None:
        p = swim.with_(p, d0=args.d0)
    if args.rho is not None:
        p = swim.with_(p, rho=args.rho)
    if args.dt_pref is not None:
        p = swim.with_(p, dt_pref=args.dt_pref)
    if args.melt_steps is not None:
        p = swim.with_(p, melt_steps=args.melt_steps)
    return p


def shipped_path(environment: str) -> Path:
    return REPO / "microrobot_env" / "data" / f"sdpd_gaits_{environment}.json"


def simulate(args: Args) -> None:
    out = run_dir(args)
    c = preset_of(args).cost(tuple(args.omegas))
    cost = estimate(c["particles"], c["steps"])
    print(f"{args.preset}: {len(args.omegas)} runs of ~{c['particles']:,} particles, "
          f"{c['steps']:,} steps in all: {cost} (from the start; resumed runs need less)",
          flush=True)  # fmt: skip
    for w in args.omegas:
        t0 = time.perf_counter()
        res = swim.run_swim(
            preset_of(args), w, wall=args.wall, out_dir=out / f"omega_{w:g}", seed=args.seed,
            progress=args.progress, max_beats=args.max_beats, snapshot_every=args.snapshot_every,
        )  # fmt: skip
        print(
            f"omega={w:g}: t={res.t[-1]:.2f} complete={res.meta['complete']} "
            f"({time.perf_counter() - t0:.0f} s)",
            flush=True,
        )


def assemble(args: Args) -> Path | None:
    out = run_dir(args)
    rows, runs = [], {}
    for w in args.omegas:
        p = out / f"omega_{w:g}" / "result.npz"
        if not p.exists():
            continue
        res = swim.load_result(p)
        res.meta["preset"] = preset_of(args).to_dict()
        skip, total = preset_of(args).beats(w)
        res.meta["skip_beats"], res.meta["total_beats"] = skip, total
        res.meta["complete"] = bool(res.t[-1] >= total * res.period - 1e-6 * res.period)
        if not res.meta.get("complete"):
            print(f"omega={w:g}: run not finished (t={res.t[-1]:.2f}); left out of the table")
            continue
        rows.append(swim.result_to_row(res))
        runs[f"{w:g}"] = {
            "n_particles": res.meta["n_particles"],
            "n_robot": res.meta["n_robot"],
            "dt": res.meta["dt"],
            "steps_per_beat": res.meta["steps_per_beat"],
            "skip_beats": res.meta["skip_beats"],
            "total_beats": res.meta["total_beats"],
            "max_acoustic": res.meta.get("max_acoustic"),
        }
    if not rows:
        print("no finished runs: no table")
        return None
    preset = preset_of(args)
    meta = {
        "preset": args.preset,
        "preset_params": preset.to_dict(),
        "resolution": {
            "d0": preset.d0,
            "box": list(preset.box),
            "particle_spacing": preset.d0 ** (-1 / 3),
            "paper": {"d0": 30.0, "box": [25.0, 25.0, 20.0], "particles": 375000},
        },
        "runs": runs,
        "estimator": "body-frame twist (U, W) of the centre of mass per beat, averaged over the "
        "beats after the start-up transient -> v=|U|, kappa=|WxU|/|U|^2, tau=W.U/|U|^2; "
        "leave-one-beat-out jackknife errors (sdpd.analysis.estimate_gait)",
        "command": "python -m microrobot_experiments.sdpd_jobs.gait_table "
        + " ".join(sys.argv[1:]),
        "commit": git_commit(REPO, GAIT_TABLE_SOURCES),
        "args": asdict(args),
    }
    table = GaitTable(rows, environment="wall" if args.wall else "bulk", meta=meta)
    path = write_gait_table(out / "gait_table.json", table)
    print(table.to_csv())
    if args.ship and not args.smoke:
        dst = shipped_path(table.environment)
        dst.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(dst, path.read_bytes())
        atomic_write_bytes(dst.with_suffix(".csv"), path.with_suffix(".csv").read_bytes())
        print(f"shipped to {dst}")
    return path


def main(args: Args) -> Path | None:
    if args.smoke:
        args.preset, args.omegas = "smoke", (3.0, 4.0)
    checks.choice("preset", args.preset, sorted(swim.PRESETS))
    if not args.omegas or any(not (math.isfinite(w) and w > 0) for w in args.omegas):
        raise ValueError(f"omegas={args.omegas!r}: frequencies must be finite and > 0")
    if args.snapshot_every < 0:
        raise ValueError(f"snapshot_every={args.snapshot_every!r}: must be >= 0 steps")
    if not (math.isfinite(args.box_scale) and args.box_scale >= 1.0):
        raise ValueError(
            f"box_scale={args.box_scale!r}: must be finite and >= 1 (the preset's box holds the "
            "robot; a smaller one need not)"
        )
    if args.d0 is not None and not (math.isfinite(args.d0) and args.d0 > 0):
        raise ValueError(f"d0={args.d0!r}: the number density must be finite and > 0")
    if args.rho is not None and not (math.isfinite(args.rho) and args.rho > 0):
        raise ValueError(f"rho={args.rho!r}: the mass density must be finite and > 0")
    if args.dt_pref is not None and not (math.isfinite(args.dt_pref) and args.dt_pref > 0):
        raise ValueError(f"dt_pref={args.dt_pref!r}: the time step must be finite and > 0")
    if args.melt_steps is not None and (
        not isinstance(args.melt_steps, int) or args.melt_steps < 0
    ):
        raise ValueError(f"melt_steps={args.melt_steps!r}: must be an int >= 0 steps")
    if args.ship and (args.d0 is not None or args.rho is not None or args.dt_pref is not None):
        raise ValueError(
            f"d0={args.d0!r}, rho={args.rho!r}, dt_pref={args.dt_pref!r} with --ship: the shipped "
            "tables are the presets' own fluid and step; run it into its own --name"
        )
    own = swim.PRESETS[args.preset].melt_steps
    if args.ship and args.melt_steps not in (None, own):
        raise ValueError(
            f"melt_steps={args.melt_steps!r} with --ship: the shipped tables are the presets' own "
            f"start ({own} for {args.preset}); run it into its own --name"
        )
    if args.ship and args.box_scale != 1.0:
        raise ValueError(
            f"box_scale={args.box_scale!r} with --ship: the shipped tables are the presets' own "
            "boxes; run it into its own --name"
        )
    dst = shipped_path("wall" if args.wall else "bulk")
    if args.ship and not args.smoke and dst.exists() and not args.force:
        print(f"warning: --ship would overwrite the shipped table {dst}", file=sys.stderr)
        raise SystemExit(f"refusing to overwrite {dst}: add --force to replace it")
    if not args.assemble_only:
        simulate(args)
    return assemble(args)


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
