"""SDPD runs of the solver cross-check (docs/stokesian.md, "Cross-check"): the drag of the
straight flagellum (the Appendix's test, `sdpd.drag.pulled_drag`) pulled normal to its axis in
the `cpu` box, in a box 1.5 times as large and at a finer fluid spacing, and pulled along its
axis in the `cpu` box, for comparison with the periodic Stokesian mobility of the same beads in
the same box.

    NUMBA_NUM_THREADS=1 nohup python -m microrobot_experiments.sdpd_jobs.gait_xcheck_sdpd \
        > sdpd.log 2>&1 &

One JSON per case in ``runs/gait_xcheck/sdpd_drag_<case>.json``, written atomically when the
case ends; a rerun skips the cases that are done (resumable per case). ``--smoke`` runs the
`smoke` preset for seconds.

    NUMBA_NUM_THREADS=1 python -m microrobot_experiments.sdpd_jobs.gait_xcheck_sdpd --densities

instead writes ``runs/gait_xcheck/robot_densities.json``: the number densities and pressures of
the robot's particles (head, flagellum), of the fluid within r_c of the robot and of the rest of
the fluid in the swimming system of the `cpu` preset at omega = 1.2, at t = 0 and after
``--density-steps`` steps, with the conservative (pressure) pair forces among the robot's own
particles against those of the fluid on them (a few minutes).
"""

from __future__ import annotations

import json
import math
import os
import resource
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from microrobot_env import io as mrio
from microrobot_experiments.core import cli
from sdpd import Simulation, swim
from sdpd.cost import estimate
from sdpd.drag import pulled_drag
from sdpd.kernel import grad_factor
from sdpd.swim_presets import PRESETS, SwimPreset, with_

__all__ = ["DRAG_CASES", "drag_head", "drag_preset", "drag_pull", "robot_densities", "main"]

SHELLS = (0.0, 0.3, 0.45, 0.6, 0.8, 1.0, 1.5, 2.0, 3.0)
"""Distances from the nearest flagellum particle of the shells whose fluid velocity the `_shells`
cases record (`sdpd.drag.pulled_drag(shells=...)`: how much fluid moves with the pulled
flagellum, along and across its axis)."""

DRAG_CASES: dict[str, dict[str, object]] = {
    "cpu": {},
    "cpu_box1.5": {"box_scale": 1.5},
    "cpu_d0_24": {"d0": 24.0},
    "cpu_force0.25": {"force_scale": 0.25},
    "cpu_axial": {"pull": "axial"},
    "cpu_rho10": {"rho": 10.0},
    "cpu_axial_rho10": {"pull": "axial", "rho": 10.0},
    "cpu_axial_d0_24": {"pull": "axial", "d0": 24.0},
    "cpu_t20": {"t_run": 20.0},
    "cpu_rho10_t20": {"rho": 10.0, "t_run": 20.0},
    "cpu_box1.5_rho10_t20": {"rho": 10.0, "box_scale": 1.5, "t_run": 20.0},
    "cpu_box1.5_t20": {"box_scale": 1.5, "t_run": 20.0},
    "cpu_axial_t20": {"pull": "axial", "t_run": 20.0},
    "cpu_box1.5_rho10_t40": {"rho": 10.0, "box_scale": 1.5, "t_run": 40.0},
    "cpu_melt_rho10_t20": {"rho": 10.0, "t_run": 20.0, "melt_steps": 2000},
    "cpu_box1.5_melt_rho10_t20": {"rho": 10.0, "box_scale": 1.5, "t_run": 20.0, "melt_steps": 2000},
    "cpu_melt5000_t20": {"t_run": 20.0, "melt_steps": 5000},
    "cpu_axial_melt5000_t20": {"pull": "axial", "t_run": 20.0, "melt_steps": 5000},
    "cpu_axial_head_melt5000_t20": {"pull": "axial", "t_run": 20.0, "melt_steps": 5000,
                                    "head": True},
    "cpu_axial_head_melt5000_rho10_t20": {"pull": "axial", "t_run": 20.0, "melt_steps": 5000,
                                          "head": True, "rho": 10.0},
    "cpu_melt5000_t20_shells": {"t_run": 20.0, "melt_steps": 5000, "shells": SHELLS},
    "cpu_axial_melt5000_t20_shells": {"pull": "axial", "t_run": 20.0, "melt_steps": 5000,
                                      "shells": SHELLS},
    "cpu_d0_24_melt5000_t20_shells": {"d0": 24.0, "t_run": 20.0, "melt_steps": 5000,
                                      "shells": SHELLS},
    "cpu_axial_d0_24_melt5000_t20_shells": {"pull": "axial", "d0": 24.0, "t_run": 20.0,
                                            "melt_steps": 5000, "shells": SHELLS},
}  # fmt: skip
"""Cases of the SDPD drag test: the `cpu` preset pulled normal to the flagellum, its box scaled
by box_scale, its resolution d0 changed, the pulling force scaled by force_scale (linearity:
inertia), the pull along the flagellum (pull = "axial": xi_par), a lighter fluid of the same
viscosity (rho: less inertia), or run for t_run time units instead of --t-run (the `_t20` and
`_t40` cases: in a periodic box the pulled flagellum's speed relaxes as its flow reaches the
periodic images, which takes of order (L/2)^2 rho / eta, longer than the default 6 time units in
the larger box or the heavier fluid), or from a melted fluid (melt_steps at k_B T = 1 before the
pull, `sdpd.drag.pulled_drag`: the athermal fluid otherwise keeps its starting lattice), or the
whole straight robot, head included (head: the head's share of the drag; and at rho = 10, the
drag the held robot's thrust in that fluid is divided by, `thrust`), or recording the fluid's
velocity in shells around the flagellum (shells: `SHELLS`)."""


def drag_pull(case: str) -> str:
    """Which way a drag case pulls the flagellum: "normal" or "axial" (`sdpd.drag.PULLS`)."""
    return str(DRAG_CASES[case].get("pull", "normal"))


def drag_head(case: str) -> bool:
    """Whether a drag case pulls the whole robot (head and flagellum) or the flagellum alone."""
    return bool(DRAG_CASES[case].get("head", False))


def drag_preset(case: str, smoke: bool = False) -> SwimPreset:
    """The swimming preset whose fluid a drag case uses."""
    if case not in DRAG_CASES:
        raise ValueError(f"case={case!r}: choose one of {sorted(DRAG_CASES)}")
    base = PRESETS["smoke" if smoke else "cpu"]
    spec = DRAG_CASES[case]
    s = float(spec.get("box_scale", 1.0))  # type: ignore[arg-type]
    box = tuple(s * b for b in base.box)
    return with_(base, box=box, d0=float(spec.get("d0", base.d0)),  # type: ignore[arg-type]
                 rho=float(spec.get("rho", base.rho)))  # type: ignore[arg-type]  # fmt: skip


@dataclass
class Args:
    """SDPD drag runs of the solver cross-check (one at a time, resumable per case)."""

    out: str = "runs/gait_xcheck"
    """output folder"""
    cases: list[str] = field(default_factory=lambda: list(DRAG_CASES))
    """drag cases to run, in order"""
    t_run: float = 6.0
    """simulated time per drag run (mean over its second half)"""
    force: float = 1840.0
    """total pulling force F_r (Appendix: 1840)"""
    smoke: bool = False
    """seconds-long check on the smoke preset"""
    progress: bool = True
    """show progress bars"""
    densities: bool = False
    """instead of the drag runs: the robot particles' densities and pressures (module docstring)"""
    density_steps: int = 500
    """with --densities: steps run before the second look"""


def _stats(x: np.ndarray) -> dict[str, float]:
    q = np.percentile(x, [0, 5, 50, 95, 100]) if x.size else [math.nan] * 5
    return dict(zip(("min", "p5", "median", "p95", "max"), map(float, q), strict=True))


def robot_densities(sim: Simulation, system: swim.System) -> dict[str, object]:
    """Densities d / d0 and pressures P of the robot's head and flagellum particles, of the fluid
    within r_c of the robot and of the rest, at the simulation's state (its last force pass), and
    the net conservative pair force on each robot particle from the robot's own particles and
    from the fluid (|sum_j (P_i/d_i^2 + P_j/d_j^2) F(r_ij) r_ij|)."""
    st, fl, r = sim.state, system.fluid, system.robot
    d = st.density
    P = fl.p0 * (d / fl.d0) ** fl.nu - fl.pb
    idx = r.offset + np.arange(r.n_particles)
    box = st.box
    wrapped = st.wrapped_positions()
    tree = cKDTree(wrapped, boxsize=box)
    near = np.unique(np.concatenate(tree.query_ball_point(wrapped[idx], fl.rc)))
    fluid = np.arange(r.offset)  # build_system: fluid first, then the robot (then walls)
    near_fluid = np.intersect1d(near, fluid)
    far_fluid = np.setdiff1d(fluid, near_fluid)
    # conservative pair forces on the robot's particles, split by the partner's kind
    pos = st.pos
    f_own = np.zeros((r.n_particles, 3))
    f_fluid = np.zeros((r.n_particles, 3))
    pair_f = []
    for k, i in enumerate(idx):
        js = np.asarray(tree.query_ball_point(pos[i] % box, fl.rc), dtype=np.int64)
        js = js[js != i]
        dx = pos[i] - pos[js]
        dx -= box * np.rint(dx / box)
        rr = np.linalg.norm(dx, axis=1)
        fc = (P[i] / d[i] ** 2 + P[js] / d[js] ** 2) * grad_factor(rr, fl.rc)
        f = fc[:, None] * dx
        own = (js >= r.offset) & (js < r.offset + r.n_particles)
        f_own[k] = f[own].sum(axis=0)
        f_fluid[k] = f[~own].sum(axis=0)
        pair_f.append(fc[own] * rr[own])  # signed: > 0 pushes the pair apart
    pf = np.concatenate(pair_f)
    head, flag = r.head, r.flagellum
    out: dict[str, object] = {"t": st.time, "step": st.step, "d0": fl.d0,
                              "P_at_d0": fl.p0 - fl.pb}  # fmt: skip
    for name, sel in (("head", idx[head]), ("flagellum", idx[flag]),
                      ("fluid_near_robot", near_fluid), ("fluid_far", far_fluid)):  # fmt: skip
        out[name] = {"n": int(sel.size), "d_over_d0": _stats(d[sel] / fl.d0), "P": _stats(P[sel])}
    out["robot_robot_pair_force"] = _stats(pf)
    for name, part in (("head", head), ("flagellum", flag)):
        out[f"net_on_{name}_from_robot"] = _stats(np.linalg.norm(f_own[part], axis=1))
        out[f"net_on_{name}_from_fluid"] = _stats(np.linalg.norm(f_fluid[part], axis=1))
    return out


def densities_main(args: Args) -> int:
    """The --densities diagnostic (module docstring)."""
    preset = PRESETS["smoke" if args.smoke else "cpu"]
    omega = 3.0 if args.smoke else 1.2
    steps = 20 if args.smoke else args.density_steps
    out = Path(args.out) / f"robot_densities{'_smoke' if args.smoke else ''}.json"
    result = {}
    for label, p in (("robot_pairs", preset), ("no_robot_pairs", with_(preset, robot_pairs=False))):
        system = swim.build_system(p, p.schedule(omega))
        sim = Simulation(system.state, system.fluid, extra_forces=[system.robot],
                         constraints=system.constraints)  # fmt: skip
        sim.run(0, progress=False)  # the first force pass: densities at t = 0
        first = robot_densities(sim, system)
        sim.run(steps, progress=args.progress, desc=f"densities {label}")
        result[label] = {"t0": first, "later": robot_densities(sim, system)}
    result.update(preset=preset.name, omega=omega, steps=steps)
    mrio.write_json(out, result)
    print(json.dumps(result, indent=1), flush=True)
    return 0


def main(args: Args) -> int:
    if args.densities:
        return densities_main(args)
    for case in args.cases:
        if case not in DRAG_CASES:
            raise ValueError(f"--cases: {case!r} is not one of {sorted(DRAG_CASES)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_run, force = (0.4, 552.0) if args.smoke else (args.t_run, args.force)
    for case in args.cases:
        path = out / f"sdpd_drag_{case}{'_smoke' if args.smoke else ''}.json"
        if path.exists():
            print(f"{case}: done ({path})", flush=True)
            continue
        preset = drag_preset(case, args.smoke)
        f_case = force * float(DRAG_CASES[case].get("force_scale", 1.0))  # type: ignore[arg-type]
        t_case = t_run if args.smoke else float(DRAG_CASES[case].get("t_run", t_run))  # type: ignore[arg-type]
        cost = estimate(preset.n_particles(), round(t_case / preset.dt_pref))
        print(f"{case}: box {preset.box}, d0 {preset.d0}: {cost}", flush=True)
        wall0, cpu0 = time.time(), resource.getrusage(resource.RUSAGE_SELF).ru_utime
        melt_steps = int(DRAG_CASES[case].get("melt_steps", 0))  # type: ignore[call-overload]
        res = pulled_drag(preset, drag_pull(case), force_total=f_case, t_run=t_case,
                          progress=args.progress, head=drag_head(case),
                          shells=tuple(DRAG_CASES[case].get("shells", ())),  # type: ignore[arg-type]
                          melt_steps=min(melt_steps, 20) if args.smoke else melt_steps)  # fmt: skip
        res.update(case=case, wall_seconds=time.time() - wall0,
                   cpu_seconds=resource.getrusage(resource.RUSAGE_SELF).ru_utime - cpu0,
                   numba_threads=os.environ.get("NUMBA_NUM_THREADS", ""))  # fmt: skip
        mrio.write_json(path, res)
        keys = ("case", "pull", "v", "v_err", "xi", "xi_err", "wall_seconds", "cpu_seconds")
        print(json.dumps({k: res[k] for k in keys}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
