"""Geometry, stiffness and actuation of the microrobot (Table IV, Eq. 1): `RobotParams`."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

__all__ = ["RobotParams"]


@dataclass(frozen=True)
class RobotParams:
    """Geometry, stiffness and actuation of the microrobot (Table IV, Eq. 1). SDPD units."""

    head_radius: float = 1.2
    """R_h, radius of the spherical head [length]."""
    flagellum_length: float = 10.0
    """L, length of the flagellum [length]; the number of segments is round(L / l_b)."""
    k_l: float = 16000.0
    """Spring constant of every spring (Table IV) [energy / length^2]."""
    l_b: float = 0.437
    """Rest length of a filament spring when straight and at rest (Eq. 1) [length]."""
    amplitude: float = 0.16
    """A, actuation amplitude of the rest length of filaments 1 and 3 (Eq. 1) [length]."""
    wave_number: float = 0.942
    """k, wave number of the actuation wave along the flagellum (Eq. 1) [1 / length]."""
    b1: float = 0.05
    """Intrinsic-curvature offset of filaments 1, 3 (in the beating plane, Eq. 1) [length]."""
    b2: float = 0.015
    """Intrinsic-curvature offset of filaments 2, 4 (out of the beating plane, Eq. 1) [length]."""
    omega: float = 1.0
    """Beating frequency omega (Table IV: 0.6, 0.8, 1.0, 1.2) [1 / time]."""
    tau_r: float = 10.0
    """Relaxation time of the ramp C (1 - exp(-t / tau_r)) of A, b1, b2 (Appendix) [time]."""
    filament_spacing: float = 1.2
    """D, distance between opposite filaments (1-3 and 2-4); not given in the paper. The default
    1.2 keeps the cross-section edge D / sqrt 2 = 0.85 below the cutoff r_c = 1 (no fluid between
    the filaments) and gives a fluid-free bending stiffness of about 5200, the nearest such
    geometry gets to the paper's 7938.6 (docs/sdpd_robot.md) [length]."""
    head_spacing: float = 0.322
    """Lattice spacing of the head particles; the default 30^(-1/3) matches the fluid number
    density d0 = 30 of Table IV [length]."""
    head_bond_cutoff: float = 1.8
    """Head particles closer than head_bond_cutoff * head_spacing are tied (edges, face and body
    diagonals of the cubic lattice) [dimensionless]."""
    junction_cutoff: float = 0.9
    """Beads of flagellum section 0 are tied to the head particles within this distance [length]."""
    mass: float = 1.0
    """Mass of every robot particle (Table IV) [mass]."""

    def __post_init__(self) -> None:
        positive = (
            "head_radius",
            "flagellum_length",
            "k_l",
            "l_b",
            "filament_spacing",
            "head_spacing",
            "head_bond_cutoff",
            "junction_cutoff",
            "mass",
        )
        for name in positive:
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"RobotParams.{name}={value!r}: must be finite and > 0")
        for name in ("amplitude", "wave_number", "b1", "b2", "omega"):
            value = getattr(self, name)
            if not np.isfinite(value):
                raise ValueError(f"RobotParams.{name}={value!r}: must be finite")
        if not (self.tau_r >= 0 and np.isfinite(self.tau_r)):
            raise ValueError(f"RobotParams.tau_r={self.tau_r!r}: must be finite and >= 0")
        lmin = self.l_b - abs(self.amplitude) - abs(self.b1)
        if lmin <= 0 or self.l_b - abs(self.b2) <= 0:
            raise ValueError(
                f"RobotParams: l_b={self.l_b} with amplitude={self.amplitude}, b1={self.b1}, "
                f"b2={self.b2} gives a non-positive rest length; need l_b > |A| + |b1| and |b2|"
            )
        if self.n_segments < 2:
            raise ValueError(
                f"RobotParams.flagellum_length={self.flagellum_length!r}: needs at least 2 "
                f"segments of l_b={self.l_b}"
            )

    @property
    def n_segments(self) -> int:
        """N, number of flagellum segments, round(L / l_b) (23 for Table IV)."""
        return int(round(self.flagellum_length / self.l_b))

    @property
    def n_sections(self) -> int:
        """N + 1 cross-sections of four beads each."""
        return self.n_segments + 1

    @property
    def edge(self) -> float:
        """s = D / sqrt(2), edge of the square cross-section [length]."""
        return self.filament_spacing / math.sqrt(2.0)

    @property
    def period(self) -> float:
        """Beat period 2 pi / omega [time]."""
        return 2.0 * math.pi / abs(self.omega) if self.omega != 0 else math.inf

    def with_(self, **changes: float) -> RobotParams:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)
