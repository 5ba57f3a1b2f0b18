"""Spring and actuation kernels of the bead-spring microrobot (`sdpd.robot`).

All springs are harmonic, U = k_l / 2 (r - l0)^2 (`harmonic_springs`). The rest lengths of the
four filaments follow the actuation of Eq. 1 with its amplitude and offsets ramped in as
C (1 - exp(-t / tau_r)) (`ramp`, `filament_rest_lengths`); the face diagonals follow the
filaments (`diagonal_rest_lengths`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["harmonic_springs", "ramp", "filament_rest_lengths", "diagonal_rest_lengths"]


@njit(cache=True)
def harmonic_springs(
    pos: NDArray, pairs: NDArray, rest: NDArray, k: float, box: NDArray, forces: NDArray
) -> float:
    """Add harmonic spring forces ``F_i = -k (r - l0) e_ij``, ``F_j = -F_i`` into ``forces``.

    pos (n, 3), pairs (m, 2) int, rest (m,), box (3,) periodic lengths (0 = not periodic, minimum
    image otherwise), forces (n, 3) accumulated in place. Returns the energy sum k/2 (r - l0)^2.
    """
    energy = 0.0
    for s in range(pairs.shape[0]):
        i = pairs[s, 0]
        j = pairs[s, 1]
        dx = pos[i, 0] - pos[j, 0]
        dy = pos[i, 1] - pos[j, 1]
        dz = pos[i, 2] - pos[j, 2]
        if box[0] > 0.0:
            dx -= box[0] * np.rint(dx / box[0])
        if box[1] > 0.0:
            dy -= box[1] * np.rint(dy / box[1])
        if box[2] > 0.0:
            dz -= box[2] * np.rint(dz / box[2])
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        stretch = r - rest[s]
        energy += 0.5 * k * stretch * stretch
        if r > 0.0:
            f = -k * stretch / r
            forces[i, 0] += f * dx
            forces[i, 1] += f * dy
            forces[i, 2] += f * dz
            forces[j, 0] -= f * dx
            forces[j, 1] -= f * dy
            forces[j, 2] -= f * dz
    return energy


@njit(cache=True)
def ramp(t: float, tau_r: float) -> float:
    """C(t) / C = 1 - exp(-t / tau_r) for t >= 0 (Appendix); 1 when tau_r = 0, 0 for t < 0."""
    if t <= 0.0:
        return 0.0
    if tau_r <= 0.0:
        return 1.0
    return 1.0 - math.exp(-t / tau_r)


@njit(cache=True)
def filament_rest_lengths(
    t: float,
    l_b: float,
    amplitude: float,
    wave_number: float,
    b1: float,
    b2: float,
    omega: float,
    tau_r: float,
    out: NDArray,
) -> None:
    """Rest lengths of the four filaments' springs at time t, Eq. 1 with the ramp of A, b1, b2.

    out (4, N): row f - 1 for filament f, column i - 1 for segment i = 1 .. N (from the head):
    l_1 = l_b + C (A sin(k l_b i - omega t) + b1), l_2 = l_b + C b2, l_3 = l_b - C (A sin + b1),
    l_4 = l_b - C b2, with C = 1 - exp(-t / tau_r).
    """
    c = ramp(t, tau_r)
    n = out.shape[1]
    for s in range(n):
        i = s + 1
        act = c * (amplitude * math.sin(wave_number * l_b * i - omega * t) + b1)
        out[0, s] = l_b + act
        out[1, s] = l_b + c * b2
        out[2, s] = l_b - act
        out[3, s] = l_b - c * b2


@njit(cache=True)
def diagonal_rest_lengths(fil_rest: NDArray, edge: float, out: NDArray) -> None:
    """Rest lengths of the face-diagonal springs, sqrt(s^2 + l_a l_b) (isosceles trapezoid).

    fil_rest (4, N) from filament_rest_lengths; out (8, N): rows 2 f and 2 f + 1 are the two
    diagonals of the face between filaments f and f + 1 (mod 4), segment s.
    """
    n = fil_rest.shape[1]
    e2 = edge * edge
    for f in range(4):
        g = (f + 1) % 4
        for s in range(n):
            d = math.sqrt(e2 + fil_rest[f, s] * fil_rest[g, s])
            out[2 * f, s] = d
            out[2 * f + 1, s] = d
