"""SDPD: smoothed dissipative particle dynamics with angular-momentum conservation.

The particle solver of Mo et al., Phys. Rev. E 108, 044408 (2023), Appendix (Eqs. A1-A4,
Table IV). One module per concept; docs/sdpd_solver.md ("Layout") has the map: `params`,
`state`, `kernel`; neighbour search `binning`, `slabs`, `cells`; `noise`, `pairdata`, `walls`,
`forces`; `integrate`, `checks`, `simulation`; output `files`, `io`; `systems`, `body_forces`,
`profiles`, `stress` and the `validation` flows; the robot (`springs`, `robot`,
`robot_mechanics`), its runs (`swim_presets`, `swim`, `swim_result`, `drag`), `analysis`,
`calibrate`, `gait_table`; `cost` (run-size estimates).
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
