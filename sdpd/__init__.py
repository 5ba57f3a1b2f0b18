"""SDPD: smoothed dissipative particle dynamics with angular-momentum conservation.

The particle solver of Mo et al., Phys. Rev. E 108, 044408 (2023), Appendix (Eqs. A1-A4,
Table IV), with the errata of SPEC.md section 8. Modules: `params` (Table IV), `state`
(particles), `kernel` (quintic spline), `cells` (neighbour lists), `forces` (pair forces),
`integrate` (velocity Verlet), `simulation` (run loop, checks, checkpoints), `io` (XYZ
snapshots, checkpoints), `flows` (builders and validation set-ups).
"""

from .params import PRESETS, TABLE_IV, FluidParams, NeighbourParams, StabilityLimits
from .simulation import Simulation, StabilityError
from .state import BODY, FLUID, WALL, ParticleState

__all__ = [
    "BODY",
    "FLUID",
    "WALL",
    "PRESETS",
    "TABLE_IV",
    "FluidParams",
    "NeighbourParams",
    "ParticleState",
    "Simulation",
    "StabilityError",
    "StabilityLimits",
]
