"""SDPD: smoothed dissipative particle dynamics with angular-momentum conservation.

The particle solver of Mo et al., Phys. Rev. E 108, 044408 (2023), Appendix (Eqs. A1-A4,
Table IV). The module map is in docs/sdpd_solver.md ("Layout"): parameters (`params`),
particles (`state`), systems (`systems`), the kernel, neighbour search (`cells`, `binning`),
pair noise (`noise`), forces (`forces`, `pairdata`), walls (`walls`), integration
(`integrate`), the run loop (`simulation`, `checks`), output (`io`, `files`), analysis
(`profiles`, `stress`, `analysis`), the validation flows (`validation`), the robot and its
swimming runs (`robot`, `swim`) and gait tables (`gait_table`).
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
