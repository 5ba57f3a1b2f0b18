"""What the pair loops read besides positions: the packed row of a neighbour and the constants.

The force loops read, for every neighbour j, its velocity, spin, 1/d_j and P_j/d_j^2. They are
packed into one 64-byte row of an (n, PD_WIDTH) array (`pack`), so a neighbour costs one cache
line. The columns are named here; kernels index `pd[j, PD_AP]`, never a bare column number.
No-slip walls overwrite the velocity and spin columns of wall particles (`sdpd.walls`).

`PairConstants` holds the scalars of the pair loops (cutoff, kernel, equation of state, friction
and noise prefactors), derived once from the `FluidParams` (`pair_constants`) and passed to
every kernel as one argument (numba passes a NamedTuple by value).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from .kernel import w0_quintic
from .params import FluidParams

__all__ = [
    "PD_VX", "PD_VY", "PD_VZ", "PD_WX", "PD_WY", "PD_WZ", "PD_INVD", "PD_AP", "PD_WIDTH", "pack",
    "own_row", "PairConstants", "pair_constants",
]  # fmt: skip

PD_VX, PD_VY, PD_VZ = 0, 1, 2
"""Velocity v_j (as the pair forces see it: no-slip walls get their ghost velocity)."""
PD_WX, PD_WY, PD_WZ = 3, 4, 5
"""Spin psi_j."""
PD_INVD = 6
"""1 / d_j, the inverse number density."""
PD_AP = 7
"""P_j / d_j^2, the pressure factor of the conservative force."""
PD_WIDTH = 8
"""Columns of a packed row (8 float64: one 64-byte cache line)."""


@njit(cache=True, parallel=True)
def pack(
    vel: NDArray[np.float64],
    spin: NDArray[np.float64],
    invd: NDArray[np.float64],
    aP: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """out[i] = (v_i, psi_i, 1/d_i, P_i/d_i^2), (n, PD_WIDTH)."""
    for i in prange(vel.shape[0]):
        out[i, PD_VX] = vel[i, 0]
        out[i, PD_VY] = vel[i, 1]
        out[i, PD_VZ] = vel[i, 2]
        out[i, PD_WX] = spin[i, 0]
        out[i, PD_WY] = spin[i, 1]
        out[i, PD_WZ] = spin[i, 2]
        out[i, PD_INVD] = invd[i]
        out[i, PD_AP] = aP[i]


@njit(cache=True, inline="always")
def own_row(pd: NDArray[np.float64], i: int) -> tuple[float, ...]:
    """The packed row of particle i as a tuple (v, psi, 1/d, P/d^2), hoisted out of a pair loop."""
    return (
        pd[i, PD_VX], pd[i, PD_VY], pd[i, PD_VZ], pd[i, PD_WX], pd[i, PD_WY], pd[i, PD_WZ],
        pd[i, PD_INVD], pd[i, PD_AP],
    )  # fmt: skip


class PairConstants(NamedTuple):
    """The scalars of the pair loops (Eqs. A1-A4), one kernel argument."""

    rc2: float
    """r_c^2: pairs at r^2 >= rc2 do not interact."""
    inv_h: float
    """1 / h, h = r_c / 3."""
    w0: float
    """Normalisation of the quintic kernel (3D)."""
    d0: float
    p0: float
    pb: float
    nu: float
    """Equation of state P = p0 (d / d0)^nu - pb."""
    cgamma: float
    """20 eta / 7, the friction prefactor of Eq. A2."""
    cnoise: float
    """2 sqrt(k_B T / dt) of the random force; 0: no noise."""


def pair_constants(params: FluidParams) -> PairConstants:
    """The `PairConstants` of a fluid."""
    h = params.h
    return PairConstants(
        rc2=params.rc**2, inv_h=1.0 / h, w0=w0_quintic(h, 3), d0=params.d0, p0=params.p0,
        pb=params.pb, nu=params.nu, cgamma=params.gamma_prefactor,
        cnoise=2.0 * math.sqrt(params.kbt / params.dt) if params.kbt > 0 else 0.0,
    )  # fmt: skip
