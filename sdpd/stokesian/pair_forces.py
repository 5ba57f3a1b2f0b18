"""The SDPD pair forces between the robot's own particles, as an extra force of the bead model.

In an SDPD run the robot's particles are SDPD particles: besides their springs, every two robot
particles closer than ``r_c`` push on each other with the conservative pair force of Eq. A1,
``(P_i / d_i^2 + P_j / d_j^2) F(r_ij) r_ij``, with the number density ``d_i = sum_j W(r_ij)``
(fluid and robot neighbours, self included) and the stiff equation of state ``P = P_0 (d /
d_0)^nu - P_b`` (``nu = 7``: a 1 % density deficit gives ``P = -250`` at Table IV's ``P_0 =
6400``, ``P_0 - P_b = 200``). The bead model has no such force. :class:`RobotPairForces` adds it:
the densities are the SDPD system's at the start of a run (:func:`initial_densities`, from
`sdpd.swim.build_system`), with the fluid's part frozen and the robot's own part following the
deformation, ``d_i(t) = d_i^fluid(0) + sum_{j in robot} W(r_ij(t))``. This isolates the robot's
own pair forces (the fluid's conservative forces on the robot are left out: in the bead model the
fluid acts through the mobility). The dissipative pair forces between robot particles are left
out too (they would make the overdamped dynamics implicit).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ..kernel import f_quintic_inv, w0_quintic, w_quintic
from ..params import FluidParams
from ..swim import build_system
from ..swim_presets import SwimPreset

__all__ = ["RobotPairForces", "initial_densities"]


def initial_densities(preset: SwimPreset, omega: float) -> tuple[NDArray, NDArray, FluidParams]:
    """(d_fluid, d_total) of the robot's particles (n,) in the SDPD system of preset at t = 0:
    the fluid particles' part of sum_j W(r_ij) and the whole sum (self included)."""
    system = build_system(preset, preset.schedule(omega))
    st, r = system.state, system.robot
    fluid = system.fluid
    pos = st.pos
    box = np.asarray(st.box, dtype=np.float64)
    rob = np.arange(r.offset, r.offset + r.n_particles)
    is_robot = np.zeros(len(pos), dtype=bool)
    is_robot[rob] = True
    h = fluid.rc / 3.0
    w0 = w0_quintic(h, 3)
    d_fluid = np.empty(len(rob))
    d_total = np.empty(len(rob))
    for n, i in enumerate(rob):
        dr = pos - pos[i]
        dr -= box * np.round(dr / box)
        dist = np.sqrt((dr * dr).sum(axis=1))
        near = dist < fluid.rc
        w = np.array([w_quintic(float(x), 1.0 / h, w0) for x in dist[near]])
        d_total[n] = w.sum()
        d_fluid[n] = w[~is_robot[near]].sum()
    return d_fluid, d_total, fluid


@njit(cache=True)
def _pair_forces(
    x: NDArray, pairs: NDArray, d_fluid: NDArray, rc: float, d0: float, p0: float, pb: float,
    nu: float, w0: float, forces: NDArray, dens: NDArray,
) -> None:  # fmt: skip
    n = x.shape[0]
    inv_h = 3.0 / rc
    self_w = w_quintic(0.0, inv_h, w0)
    for i in range(n):
        dens[i] = d_fluid[i] + self_w
    for m in range(pairs.shape[0]):
        i, j = pairs[m, 0], pairs[m, 1]
        dx = x[i, 0] - x[j, 0]
        dy = x[i, 1] - x[j, 1]
        dz = x[i, 2] - x[j, 2]
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        if r < rc:
            w = w_quintic(r, inv_h, w0)
            dens[i] += w
            dens[j] += w
    for m in range(pairs.shape[0]):
        i, j = pairs[m, 0], pairs[m, 1]
        dx = x[i, 0] - x[j, 0]
        dy = x[i, 1] - x[j, 1]
        dz = x[i, 2] - x[j, 2]
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        if r < rc and r > 0.0:
            pi = p0 * (dens[i] / d0) ** nu - pb
            pj = p0 * (dens[j] / d0) ** nu - pb
            fc = (pi / (dens[i] * dens[i]) + pj / (dens[j] * dens[j])) * f_quintic_inv(
                r, 1.0 / r, inv_h, w0
            )
            forces[i, 0] += fc * dx
            forces[i, 1] += fc * dy
            forces[i, 2] += fc * dz
            forces[j, 0] -= fc * dx
            forces[j, 1] -= fc * dy
            forces[j, 2] -= fc * dz


class RobotPairForces:
    """The SDPD conservative pair forces among the robot's particles (module docstring).

    ``compute(x, forces)`` adds them to forces (n, 3) for robot positions x (n, 3); pairs are
    the robot pairs closer than r_c + skin at the start."""

    def __init__(
        self, positions: NDArray, d_fluid: NDArray, fluid: FluidParams, skin: float = 0.4
    ) -> None:
        x = np.asarray(positions, dtype=np.float64)
        if d_fluid.shape != (x.shape[0],):
            raise ValueError(f"d_fluid: shape ({x.shape[0]},) expected, got {d_fluid.shape}")
        d = np.sqrt(((x[:, None] - x[None]) ** 2).sum(-1))
        i, j = np.nonzero(np.triu(d < fluid.rc + skin, 1))
        self.pairs = np.ascontiguousarray(np.stack([i, j], axis=1).astype(np.int64))
        self.d_fluid = np.ascontiguousarray(d_fluid, dtype=np.float64)
        self.fluid = fluid
        self.density = np.zeros(x.shape[0])

    def compute(self, x: NDArray, forces: NDArray) -> None:
        f = self.fluid
        _pair_forces(x, self.pairs, self.d_fluid, f.rc, f.d0, f.p0, f.pb, f.nu,
                     w0_quintic(f.rc / 3.0, 3), forces, self.density)  # fmt: skip

    def pressures(self) -> NDArray:
        """P_i at the densities of the last compute."""
        f = self.fluid
        return f.p0 * (self.density / f.d0) ** f.nu - f.pb
