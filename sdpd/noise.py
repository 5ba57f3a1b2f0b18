"""Counter-based random numbers of the SDPD random pair force (paper Eq. A2).

The random force of a pair is sigma_ij (dW^S_ij + tr[dW_ij] / 3 1) . e_ij / dt, with dW^S +
tr[dW]/3 1 the symmetric part of a 3 x 3 matrix of independent Wiener increments of variance dt:
a symmetric matrix S sqrt(dt) with unit-variance diagonal and variance-1/2 off-diagonal entries.
S_ij is drawn from a counter-based generator: splitmix64 of a key made of (seed, step) and the
unordered pair (min(i, j), max(i, j)), so (i, j) and (j, i) see the same matrix and runs are
reproducible for any loop order or thread count. The entries are uniform with the right variance
(as in DPD, Groot & Warren 1997): one 64-bit hash per pair gives six 10-bit uniforms (1024
levels; a weak first-order scheme needs only the first two moments).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["splitmix64", "step_key", "pair_hash", "hash_noise", "pair_noise", "pair_noise_matrix"]

_MASK64 = (1 << 64) - 1
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S32 = np.uint64(32)
_SH0, _SH1, _SH2, _SH3, _SH4, _SH5 = (np.uint64(10 * k) for k in range(6))
_LOW10 = np.uint64(1023)
# uniform on the 1024 levels (k + 1/2) / 1024 - 1/2, scaled to variance 1
_SCALE10 = math.sqrt(12.0) / 1024.0 / math.sqrt(1.0 - 1.0 / 1024**2)
_INV_SQRT2 = 1.0 / math.sqrt(2.0)


def splitmix64(x: int) -> int:
    """splitmix64 finaliser of a Python int (64-bit wrap), for keys computed outside numba."""
    z = (x + 0x9E3779B97F4A7C15) & _MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return z ^ (z >> 31)


def step_key(seed: int, step: int) -> np.uint64:
    """64-bit key of the random pair forces at `step` of a run seeded with `seed`."""
    return np.uint64(splitmix64(splitmix64(seed & _MASK64) ^ (step & _MASK64)))


@njit(cache=True, inline="always")
def _mix(z: np.uint64) -> np.uint64:
    z = z + _GOLDEN
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@njit(cache=True, inline="always")
def _u10(z: np.uint64, shift: np.uint64) -> float:
    """Bits shift .. shift + 9 of z as a zero-mean uniform number of variance 1 (1024 levels).
    (Through int32, exact for 10 bits: a conversion the compiler vectorises.)"""
    return (np.float64(np.int32((z >> shift) & _LOW10)) - 511.5) * _SCALE10


@njit(cache=True, inline="always")
def pair_hash(key: np.uint64, i: int, j: int) -> np.uint64:
    """The 64-bit hash of the unordered pair {i, j} at the step of `key`: splitmix64 of
    (key, min(i, j), max(i, j))."""
    lo = min(i, j)  # min / max, not a branch on i < j (random in the half list)
    hi = max(i, j)
    return _mix(key ^ ((np.uint64(lo) << _S32) | np.uint64(hi)))


@njit(cache=True, inline="always")
def hash_noise(z: np.uint64) -> tuple[float, float, float, float, float, float]:
    """The symmetric noise matrix (Sxx, Syy, Szz, Sxy, Sxz, Syz) of a pair hash: six 10-bit
    uniforms; variance 1 on the diagonal, 1/2 off it."""
    return (
        _u10(z, _SH0),
        _u10(z, _SH1),
        _u10(z, _SH2),
        _u10(z, _SH3) * _INV_SQRT2,
        _u10(z, _SH4) * _INV_SQRT2,
        _u10(z, _SH5) * _INV_SQRT2,
    )


@njit(cache=True, inline="always")
def pair_noise(key: np.uint64, i: int, j: int) -> tuple[float, float, float, float, float, float]:
    """Symmetric noise matrix (Sxx, Syy, Szz, Sxy, Sxz, Syz) of the unordered pair {i, j}:
    one splitmix64 hash of (key, min(i, j), max(i, j)) cut into six 10-bit uniforms; variance 1
    on the diagonal, 1/2 off it (`hash_noise` of `pair_hash`)."""
    return hash_noise(pair_hash(key, i, j))


@njit(cache=True)
def _noise_matrices(
    key: np.uint64, ii: NDArray[np.int64], jj: NDArray[np.int64]
) -> NDArray[np.float64]:
    out = np.empty((ii.shape[0], 3, 3))
    for k in range(ii.shape[0]):
        sxx, syy, szz, sxy, sxz, syz = pair_noise(key, ii[k], jj[k])
        out[k, 0, 0] = sxx
        out[k, 1, 1] = syy
        out[k, 2, 2] = szz
        out[k, 0, 1] = out[k, 1, 0] = sxy
        out[k, 0, 2] = out[k, 2, 0] = sxz
        out[k, 1, 2] = out[k, 2, 1] = syz
    return out


def pair_noise_matrix(
    seed: int, step: int, i: NDArray[np.int64], j: NDArray[np.int64]
) -> NDArray[np.float64]:
    """The symmetric random matrices S_ij (k, 3, 3) the force loop uses for pairs (i[k], j[k])."""
    return _noise_matrices(
        step_key(seed, step), np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64)
    )
