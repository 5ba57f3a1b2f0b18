"""The drag calibration of the flagellum (Appendix): a straight flagellum without a head, pulled
through SDPD fluid by a total force F_r; its steady speed v gives the drag per length F_r / (L v):
normal to its axis the Appendix's xi_perp, along it the tangential xi_par (their ratio is what
drives a beating flagellum: docs/stokesian.md, "Which way the robot swims").
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from .simulation import Simulation
from .state import FLUID
from .swim import build_system, fluid_layer_order
from .swim_presets import SwimPreset, resolve
from .systems import check_melt, melt

__all__ = ["PULLS", "normal_drag", "pulled_drag"]

PULLS = {"normal": 1, "axial": 0}
"""Pull directions of the drag test and the lab axis each pulls along (the flagellum lies along
x; normal is along y, as in the Appendix)."""


class _PullForce:
    """Total force F spread evenly over the robot's particles, and -F spread over the fluid, so
    the periodic system's momentum stays zero (the drag test's load and its counter-force)."""

    def __init__(self, robot_idx: NDArray, fluid_idx: NDArray, total: NDArray) -> None:
        self.robot_idx = robot_idx
        self.fluid_idx = fluid_idx
        self.f_robot = np.asarray(total, dtype=np.float64) / len(robot_idx)
        self.f_fluid = -np.asarray(total, dtype=np.float64) / len(fluid_idx)

    def compute(self, pos: NDArray, t: float, forces_out: NDArray) -> None:
        forces_out[self.robot_idx] += self.f_robot
        forces_out[self.fluid_idx] += self.f_fluid


def pulled_drag(
    preset: SwimPreset | str,
    pull: str = "normal",
    force_total: float = 1840.0,
    t_run: float = 4.0,
    seed: int = 0,
    progress: bool = True,
    sample_every: int = 25,
    melt_steps: int = 0,
    melt_kbt: float = 1.0,
    head: bool = False,
    shells: tuple[float, ...] = (),
) -> dict[str, Any]:
    """Pull a straight flagellum (no head) with total force F_r, normal to its axis (along y) or
    along it (x), free to rotate; head=True pulls the whole robot, head and straight flagellum,
    the force spread over all its particles (the head's share of the drag is the difference).

    Returns the velocity of the flagellum relative to the fluid along the pull over time, its
    steady value (mean over the second half of the run, with the standard error of 4 blocks)
    and the drag per length xi = F_r / (L v), also under the name xi_perp (normal) or xi_par
    (axial) (Appendix: F_r = 1840 normal gives v = 0.366, xi_perp = 502.7); xi stays per
    flagellum length with the head.

    melt_steps > 0: first run the fluid that many steps at k_B T = melt_kbt with the flagellum
    held by its bonds and no pull (`sdpd.systems.melt`), so that the pull starts from a fluid
    without the starting lattice; the result records the fluid's lattice order
    (`sdpd.systems.layer_order` along z) at the start, after the melt and at the end.

    shells: increasing distances r_0 < r_1 < ... from the nearest pulled particle (minimum
    image); each sample then also records, for the fluid particles in each shell [r_k, r_k+1),
    their mean velocity along the pull relative to the whole fluid's, as a fraction of the
    pulled body's (1: the fluid there moves with the body, as at a no-slip surface; 0: with the
    bulk), and the result their means over the second half (`shell_fraction`, `shell_count`).
    """
    if pull not in PULLS:
        raise ValueError(f"pulled_drag: pull={pull!r}: choose one of {sorted(PULLS)}")
    preset = resolve(preset)
    if not (math.isfinite(force_total) and force_total > 0 and t_run > 0):
        raise ValueError(f"pulled_drag: force_total={force_total!r}, t_run={t_run!r} must be > 0")
    check_melt(melt_steps, melt_kbt)
    edges = np.asarray(shells, dtype=np.float64)
    if edges.size and (edges.size < 2 or edges[0] < 0 or np.any(np.diff(edges) <= 0)
                       or not np.all(np.isfinite(edges))):  # fmt: skip
        raise ValueError(f"pulled_drag: shells={list(shells)!r}: give two or more increasing "
                         "distances >= 0 (or none)")  # fmt: skip
    n_samples = int(round(t_run / preset.dt_pref)) // sample_every
    if n_samples < 8:
        raise ValueError(
            f"pulled_drag: t_run={t_run!r} gives {n_samples} samples of the speed (one per "
            f"{sample_every} steps of {preset.dt_pref}); the steady mean and its error need >= 8"
        )
    system = build_system(preset, preset.schedule(1.0), seed=seed, head=head, straight=True,
                          dt=preset.dt_pref)  # fmt: skip
    st, r = system.state, system.robot
    orders = {"start": fluid_layer_order(system)}
    if melt_steps:
        st = melt(st, system.fluid, n_steps=melt_steps, kbt=melt_kbt, seed=seed,
                  extra_forces=(r,), progress=progress)  # fmt: skip
        orders["melted"] = fluid_layer_order(system)
    ridx = np.arange(r.offset, r.offset + r.n_particles)
    fidx = np.flatnonzero(st.ptype == FLUID)
    axis = PULLS[pull]
    total = np.zeros(3)
    total[axis] = force_total
    sim = Simulation(st, system.fluid, seed=seed, extra_forces=[r, _PullForce(ridx, fidx, total)])
    rows: list[tuple[float, float, float]] = []
    shell_rows: list[tuple[NDArray, NDArray]] = []

    def sample(s: Simulation) -> None:
        dv = s.state.vel[ridx].mean(axis=0) - s.state.vel[fidx].mean(axis=0)
        rows.append((s.state.time, float(dv[axis]), float(dv[1 - axis])))
        if edges.size:
            shell_rows.append(_shell_fractions(s.state, ridx, fidx, axis, edges, dv[axis]))

    n_steps = int(round(t_run / system.fluid.dt))
    sim.run(n_steps, [(sample_every, sample)], progress=progress, desc=f"{pull} drag")
    orders["end"] = fluid_layer_order(system)
    arr = np.asarray(rows)
    late = arr[len(arr) // 2 :, 1]
    blocks = np.array([b.mean() for b in np.array_split(late, 4)])
    v = float(late.mean())
    v_err = float(blocks.std(ddof=1) / 2.0)
    L = r.params.n_segments * r.params.l_b
    xi, xi_err = force_total / (L * v), force_total / (L * v * v) * v_err
    out = {
        "pull": pull,
        "F_r": force_total,
        "v": v,
        "v_err": v_err,
        "xi": xi,
        "xi_err": xi_err,
        "head": head,
        "n_pulled": len(ridx),
        "L": L,
        "t": arr[:, 0].tolist(),
        "v_t": arr[:, 1].tolist(),
        # the velocity along the other of x and y (y for an axial pull, x for a normal one)
        "v_cross_t": arr[:, 2].tolist(),
        "n_particles": st.n,
        "box": list(preset.box),
        "d0": preset.d0,
        "max_acoustic": sim.max_acoustic,
        "melt_steps": melt_steps,
        "melt_kbt": melt_kbt if melt_steps else None,
        "layer_order": orders,
    }
    if edges.size:
        half = shell_rows[len(shell_rows) // 2 :]
        out["shells"] = edges.tolist()
        fr = np.array([f for f, _ in half])
        seen = np.sum(~np.isnan(fr), axis=0)  # samples with fluid in the shell
        out["shell_fraction"] = np.where(seen > 0, np.nansum(fr, axis=0) / np.maximum(seen, 1),
                                         np.nan).tolist()  # fmt: skip
        out["shell_count"] = np.mean([c for _, c in half], axis=0).tolist()
    name = "xi_perp" if pull == "normal" else "xi_par"
    out.update({name: xi, f"{name}_err": xi_err})
    return out


def _shell_fractions(state: Any, ridx: NDArray, fidx: NDArray, axis: int, edges: NDArray,
                     dv: float) -> tuple[NDArray, NDArray]:  # fmt: skip
    """Per shell [edges[k], edges[k+1]) of distance to the nearest body particle (minimum
    image): the fluid's mean velocity along axis there minus the whole fluid's, over dv (the
    body's velocity relative to the fluid), and the number of fluid particles in it."""
    wrapped = state.wrapped_positions()
    tree = cKDTree(wrapped[ridx], boxsize=state.box)
    dist, _ = tree.query(wrapped[fidx], distance_upper_bound=float(edges[-1]))
    u = state.vel[fidx, axis] - state.vel[fidx, axis].mean()
    k = np.digitize(dist, edges) - 1  # shell index: -1 inside the first edge, beyond the last
    inside = (k >= 0) & (k < edges.size - 1)
    count = np.bincount(k[inside], minlength=edges.size - 1).astype(np.float64)
    total = np.bincount(k[inside], weights=u[inside], minlength=edges.size - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(count > 0, total / count / dv, np.nan)
    return frac, count


def normal_drag(preset: SwimPreset | str, **options: Any) -> dict[str, Any]:
    """The Appendix's test: `pulled_drag` normal to the axis (xi_perp = F_r / (L v)); options
    are its keyword arguments (force_total, t_run, seed, progress, sample_every)."""
    return pulled_drag(preset, "normal", **options)
