"""Body forces that drive the validation flows (the `ExtraForce` protocol of `sdpd.integrate`).

`ConstantBodyForce`: a uniform acceleration (Poiseuille flow between walls).
`ReversePoiseuilleForce`: +g in one half of a periodic box, -g in the other (Backer et al.,
J. Chem. Phys. 122, 154503, 2005); its steady profile is `profiles.reverse_poiseuille_profile`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .state import FLUID

__all__ = ["ConstantBodyForce", "ReversePoiseuilleForce"]


@dataclass
class ConstantBodyForce:
    """Adds m_i * accel to the force of every particle of the given types (ExtraForce)."""

    mass: NDArray[np.float64]
    ptype: NDArray[np.int64]
    accel: tuple[float, float, float]
    types: tuple[int, ...] = (FLUID,)

    def __post_init__(self) -> None:
        sel = np.isin(self.ptype, self.types)
        self._f = np.where(sel[:, None], self.mass[:, None] * np.asarray(self.accel)[None, :], 0.0)

    def compute(self, pos: NDArray[np.float64], t: float, forces_out: NDArray[np.float64]) -> None:
        forces_out += self._f


@dataclass
class ReversePoiseuilleForce:
    """+g e_x on particles with (z mod L_z) < L_z / 2, -g e_x above (ExtraForce).

    g: acceleration; L: box length along `grad_axis`; flow along `flow_axis`."""

    mass: NDArray[np.float64]
    g: float
    L: float
    flow_axis: int = 0
    grad_axis: int = 2

    def compute(self, pos: NDArray[np.float64], t: float, forces_out: NDArray[np.float64]) -> None:
        z = np.mod(pos[:, self.grad_axis], self.L)
        forces_out[:, self.flow_axis] += np.where(z < 0.5 * self.L, self.g, -self.g) * self.mass
