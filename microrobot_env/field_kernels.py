"""The jitted formulas of the chemoattractant fields (:mod:`microrobot_env.fields`).

A field reduces to an integer kind (:data:`LINEAR`, :data:`RADIAL`, :data:`GAUSSIAN`: its
class's ``kind_id``) and a parameter vector ``p`` (``Field.params()``); :func:`field_value` and
:func:`field_direction` evaluate one point inside the step kernel, :func:`field_values` and
:func:`field_directions` a batch of points for ``Field.concentration`` and
``Field.gradient_direction``. Kept apart from the descriptions so that checking settings
compiles nothing.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = [
    "GAUSSIAN",
    "LINEAR",
    "RADIAL",
    "field_direction",
    "field_directions",
    "field_value",
    "field_values",
]

LINEAR, RADIAL, GAUSSIAN = 0, 1, 2
"""The kind ids of the kernels: each field class of :mod:`microrobot_env.fields` carries its
own as ``kind_id`` (the same numbers, tested), so that module needs no numba."""


@njit(cache=True)
def field_value(kind: int, p: NDArray[np.float64], x: float, y: float, z: float) -> float:
    """Concentration at ``(x, y, z)`` for a field given by ``kind`` and parameters ``p``."""
    if kind == LINEAR:
        return p[1] + p[0] * (p[2] * x + p[3] * y + p[4] * z)
    dx, dy, dz = x - p[2], y - p[3], z - p[4]
    d2 = dx * dx + dy * dy + dz * dz
    if kind == RADIAL:
        return p[1] - p[0] * math.sqrt(d2)
    return p[1] + p[0] * math.exp(-0.5 * d2 / (p[5] * p[5]))


@njit(cache=True)
def field_direction(
    kind: int, p: NDArray[np.float64], x: float, y: float, z: float, out: NDArray[np.float64]
) -> None:
    """Unit gradient direction at ``(x, y, z)`` written into ``out`` (3,).

    At a source itself the direction is undefined; ``out`` is then set to zero.
    """
    if kind == LINEAR:
        s = 1.0 if p[0] > 0 else -1.0
        out[0], out[1], out[2] = s * p[2], s * p[3], s * p[4]
        return
    dx, dy, dz = p[2] - x, p[3] - y, p[4] - z
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d == 0.0:
        out[0], out[1], out[2] = 0.0, 0.0, 0.0
        return
    out[0], out[1], out[2] = dx / d, dy / d, dz / d


@njit(cache=True)
def field_values(kind: int, p: NDArray[np.float64], r: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.empty(r.shape[0])
    for i in range(r.shape[0]):
        out[i] = field_value(kind, p, r[i, 0], r[i, 1], r[i, 2])
    return out


@njit(cache=True)
def field_directions(
    kind: int, p: NDArray[np.float64], r: NDArray[np.float64]
) -> NDArray[np.float64]:
    out = np.empty_like(r)
    for i in range(r.shape[0]):
        field_direction(kind, p, r[i, 0], r[i, 1], r[i, 2], out[i])
    return out
