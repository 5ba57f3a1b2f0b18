"""The held robot: its centre of mass kept where it was built while it beats, and the force that
holds it (the beating robot's stall thrust).

A free swimmer in Stokes flow moves at the speed at which the fluid's thrust on its beating
shape balances the drag of its motion; held in place, the same beat pushes on the fluid with
the stall force, which the holder takes. Measured in both solvers at the same beat, the stall
force tells how hard each fluid lets the beat push, apart from how each resists the motion
(the pulled drags, `sdpd.drag`): docs/stokesian.md, "The thrust, held in place".

`Hold` is a constraint (`sdpd.integrate.Constraint`, applied after each drift): it removes the
robot's total momentum p (its particles' mean velocity), gives it to the fluid evenly so the
periodic system's momentum is conserved (the holder's force is balanced by an even body force on
the fluid, as the drag test's pull is), and moves the robot back by its centre of mass's drift
of that step. The momentum removed per step is dt times the force of the fluid on the robot
(its springs and its own pair forces cancel in the sum), so `impulse`, the running sum, over
time is the mean stall force; the robot stays free to turn.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .state import ParticleState

__all__ = ["Hold"]


class Hold:
    """Keep the centre of mass of particles `robot` (a slice) at `anchor` (3,); the momentum taken
    from them goes to the particles `fluid` (index array) and is summed in `impulse` (3,)
    (momentum units, lab frame: the time integral of the fluid's force on the robot)."""

    def __init__(self, robot: slice, fluid: NDArray[np.int64], anchor: NDArray) -> None:
        self.robot = robot
        self.fluid = np.asarray(fluid, dtype=np.int64)
        if self.fluid.size == 0:
            raise ValueError("Hold: no fluid particles to give the robot's momentum to")
        self.anchor = np.asarray(anchor, dtype=np.float64).copy()
        self.impulse = np.zeros(3)

    def apply(self, state: ParticleState) -> None:
        m = state.mass[self.robot]
        p = m @ state.vel[self.robot]
        state.vel[self.robot] -= p / m.sum()
        state.vel[self.fluid] += p / state.mass[self.fluid].sum()
        com = m @ state.pos[self.robot] / m.sum()
        state.pos[self.robot] -= com - self.anchor
        self.impulse += p
