"""The normal-drag calibration of the flagellum (Appendix): a straight flagellum without a head,
pulled normal to its axis through SDPD fluid by a total force F_r; its steady speed gives the
normal drag coefficient xi_perp = F_r / (L v).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .simulation import Simulation
from .state import FLUID
from .swim import build_system
from .swim_presets import PRESETS, SwimPreset

__all__ = ["normal_drag"]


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


def normal_drag(
    preset: SwimPreset | str,
    force_total: float = 1840.0,
    t_run: float = 4.0,
    seed: int = 0,
    progress: bool = True,
    sample_every: int = 25,
) -> dict[str, Any]:
    """Pull a straight flagellum (no head) normal to its axis (along y) with total force F_r.

    Returns the velocity of the flagellum relative to the fluid over time, its steady value
    (mean over the second half of the run, with the standard error of 4 blocks) and
    xi_perp = F_r / (L v) (Appendix; paper: F_r = 1840, v = 0.366, xi_perp = 502.7).
    """
    if isinstance(preset, str):
        preset = PRESETS[preset]
    if not (math.isfinite(force_total) and force_total > 0 and t_run > 0):
        raise ValueError(f"normal_drag: force_total={force_total!r}, t_run={t_run!r} must be > 0")
    system = build_system(preset, preset.schedule(1.0), seed=seed, head=False, dt=preset.dt_pref)
    st, r = system.state, system.robot
    ridx = np.arange(r.offset, r.offset + r.n_particles)
    fidx = np.flatnonzero(st.ptype == FLUID)
    pull = _PullForce(ridx, fidx, np.array([0.0, force_total, 0.0]))
    sim = Simulation(st, system.fluid, seed=seed, extra_forces=[r, pull])
    rows: list[tuple[float, float, float]] = []

    def sample(s: Simulation) -> None:
        v_r = s.state.vel[ridx].mean(axis=0)
        v_f = s.state.vel[fidx].mean(axis=0)
        rows.append((s.state.time, float(v_r[1] - v_f[1]), float(v_r[0] - v_f[0])))

    n_steps = int(round(t_run / system.fluid.dt))
    sim.run(n_steps, [(sample_every, sample)], progress=progress, desc="normal drag")
    arr = np.asarray(rows)
    late = arr[len(arr) // 2 :, 1]
    blocks = np.array([b.mean() for b in np.array_split(late, 4)])
    v = float(late.mean())
    v_err = float(blocks.std(ddof=1) / 2.0)
    L = r.params.n_segments * r.params.l_b
    return {
        "F_r": force_total,
        "v": v,
        "v_err": v_err,
        "xi_perp": force_total / (L * v),
        "xi_perp_err": force_total / (L * v * v) * v_err,
        "L": L,
        "t": arr[:, 0].tolist(),
        "v_t": arr[:, 1].tolist(),
        "v_axial_t": arr[:, 2].tolist(),
        "n_particles": st.n,
        "box": list(preset.box),
        "d0": preset.d0,
        "max_acoustic": sim.max_acoustic,
    }
