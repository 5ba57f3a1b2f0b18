"""The quintic spline smoothing kernel of the paper's Eq. A4 and its gradient factor.

    W(q) = w0 * [(3-q)^5 - 6 (2-q)^5 + 15 (1-q)^5]   0 <= q < 1
              [(3-q)^5 - 6 (2-q)^5]                1 <= q < 2
              [(3-q)^5]                            2 <= q < 3
              0                                    q >= 3,       q = r / h, h = r_c / 3,

with w0 = 1 / (120 pi h^3) in 3D and 7 / (478 pi h^2) in 2D. The gradient factor F is defined by
grad_i W_ij = -r_ij F_ij (Appendix), i.e. F(r) = -W'(r) / r >= 0, which stays finite at r = 0:
F(0) = 120 w0 / h^2.

The jitted scalar functions `w_quintic` and `f_quintic` are what the force loops inline; the
vectorised `weight` and `grad_factor` are for tests and analysis.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

__all__ = ["w0_quintic", "w_quintic", "f_quintic", "f_quintic_inv", "weight", "grad_factor"]


def w0_quintic(h: float, dim: int = 3) -> float:
    """Normalisation w0 of Eq. A4 for smoothing length h in `dim` = 2 or 3 dimensions."""
    if not h > 0:
        raise ValueError(f"h must be > 0, got {h!r}")
    if dim == 3:
        return 1.0 / (120.0 * math.pi * h**3)
    if dim == 2:
        return 7.0 / (478.0 * math.pi * h**2)
    raise ValueError(f"dim must be 2 or 3, got {dim!r}")


@njit(cache=True, inline="always")
def w_quintic(r: float, inv_h: float, w0: float) -> float:
    """W(r) of Eq. A4 (scalar), given 1/h and w0.

    Branch-free: with a = max(3 - q, 0), b = max(2 - q, 0), c = max(1 - q, 0) the three cases of
    Eq. A4 are the single expression a^5 - 6 b^5 + 15 c^5 (neighbour distances are random, so
    branches on q would be mispredicted half the time).
    """
    q = r * inv_h
    a = max(3.0 - q, 0.0)
    b = max(2.0 - q, 0.0)
    c = max(1.0 - q, 0.0)
    a2 = a * a
    b2 = b * b
    c2 = c * c
    return w0 * (a2 * a2 * a - 6.0 * (b2 * b2 * b) + 15.0 * (c2 * c2 * c))


@njit(cache=True, inline="always")
def f_quintic(r: float, inv_h: float, w0: float) -> float:
    """F(r) = -W'(r) / r of Eq. A4 (scalar, >= 0), given 1/h and w0.

    -W'(r) = (5 w0 / h) [a^4 - 6 b^4 + 15 c^4] with a, b, c as in `w_quintic`. Below q = 1e-8 the
    limit F(0) = 120 w0 / h^2 is returned (the bracket is 24 q + O(q^2)).
    """
    q = r * inv_h
    if q < 1e-8:
        return 120.0 * w0 * inv_h * inv_h
    a = max(3.0 - q, 0.0)
    b = max(2.0 - q, 0.0)
    c = max(1.0 - q, 0.0)
    a2 = a * a
    b2 = b * b
    c2 = c * c
    return 5.0 * w0 * inv_h * (a2 * a2 - 6.0 * (b2 * b2) + 15.0 * (c2 * c2)) / r


@njit(cache=True, inline="always")
def f_quintic_inv(r: float, inv_r: float, inv_h: float, w0: float) -> float:
    """`f_quintic` for r > 0 given 1/r as well (saves a division in the force loop)."""
    q = r * inv_h
    a = max(3.0 - q, 0.0)
    b = max(2.0 - q, 0.0)
    c = max(1.0 - q, 0.0)
    a2 = a * a
    b2 = b * b
    c2 = c * c
    return 5.0 * w0 * inv_h * (a2 * a2 - 6.0 * (b2 * b2) + 15.0 * (c2 * c2)) * inv_r


@njit(cache=True)
def _weight_array(
    r: NDArray[np.float64], inv_h: float, w0: float, out: NDArray[np.float64]
) -> None:
    for k in range(r.shape[0]):
        out[k] = w_quintic(r[k], inv_h, w0)


@njit(cache=True)
def _grad_array(r: NDArray[np.float64], inv_h: float, w0: float, out: NDArray[np.float64]) -> None:
    for k in range(r.shape[0]):
        out[k] = f_quintic(r[k], inv_h, w0)


def weight(r: ArrayLike, rc: float = 1.0, dim: int = 3) -> NDArray[np.float64]:
    """W(r) of Eq. A4 for distances r (any shape), cutoff rc (h = rc / 3), dim 2 or 3."""
    h = rc / 3.0
    w0 = w0_quintic(h, dim)
    r = np.asarray(r, dtype=np.float64)
    out = np.empty(r.size)
    _weight_array(np.ascontiguousarray(r.ravel()), 1.0 / h, w0, out)
    return out.reshape(r.shape)


def grad_factor(r: ArrayLike, rc: float = 1.0, dim: int = 3) -> NDArray[np.float64]:
    """F(r) = -W'(r) / r for distances r (any shape), cutoff rc, dim 2 or 3."""
    h = rc / 3.0
    w0 = w0_quintic(h, dim)
    r = np.asarray(r, dtype=np.float64)
    out = np.empty(r.size)
    _grad_array(np.ascontiguousarray(r.ravel()), 1.0 / h, w0, out)
    return out.reshape(r.shape)
