"""The packed per-particle row the pair loops read of a neighbour.

The force loops read, for every neighbour j, its velocity, spin, 1/d_j and P_j/d_j^2. They are
packed into one 64-byte row of an (n, PD_WIDTH) array (`pack`), so a neighbour costs one cache
line. The columns are named here; kernels index `pd[j, PD_AP]`, never a bare column number.
No-slip walls overwrite the velocity and spin columns of wall particles (`sdpd.walls`).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

__all__ = [
    "PD_VX", "PD_VY", "PD_VZ", "PD_WX", "PD_WY", "PD_WZ", "PD_INVD", "PD_AP", "PD_WIDTH", "pack",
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
