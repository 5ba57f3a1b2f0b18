"""Velocity profiles of flows and their analysis: binning, blocked errors, the analytic profile
of reverse Poiseuille flow and the viscosity fitted to it.

A `ReversePoiseuilleForce` (+g e_x below L/2, -g above, periodic along z) drives the steady
profile

    u(z) = (rho g / (2 eta)) z (L/2 - z),  0 <= z < L/2,  and -u(z - L/2) above,

which is linear in 1 / eta, so eta follows from a one-parameter least-squares fit.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .state import FLUID, ParticleState

__all__ = [
    "velocity_profile",
    "block_profile",
    "profile_blocks",
    "reverse_poiseuille_profile",
    "fit_reverse_poiseuille",
    "check_averaging",
]


def velocity_profile(
    state: ParticleState,
    *,
    flow_axis: int = 0,
    grad_axis: int = 2,
    lo: float,
    hi: float,
    nbins: int,
    types: tuple[int, ...] = (FLUID,),
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Bin centres (nbins,), mean flow velocity per bin and particle counts, binning the
    (periodically wrapped) grad_axis coordinate over [lo, hi)."""
    sel = np.isin(state.ptype, types)
    z = state.wrapped_positions()[sel, grad_axis]
    u = state.vel[sel, flow_axis]
    edges = np.linspace(lo, hi, nbins + 1)
    idx = np.clip(np.searchsorted(edges, z, side="right") - 1, 0, nbins - 1)
    inside = (z >= lo) & (z < hi)
    cnt = np.bincount(idx[inside], minlength=nbins)
    s = np.bincount(idx[inside], weights=u[inside], minlength=nbins)
    return 0.5 * (edges[1:] + edges[:-1]), s / np.maximum(cnt, 1), cnt


def block_profile(
    u: NDArray[np.float64], c: NDArray[np.float64], nblocks: int = 10
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Count-weighted time average of binned profiles and its blocked standard error.

    u, c: (n_samples, nbins) per-sample bin means and counts, in time order. The samples are cut
    into nblocks contiguous blocks (correlated samples stay in one block); the error is the
    spread of the block means over sqrt(nblocks). Returns (mean, sem), (nbins,) each.
    """
    u = np.asarray(u, dtype=np.float64)
    c = np.asarray(c, dtype=np.float64)
    if u.ndim != 2 or u.shape != c.shape:
        raise ValueError(f"u, c must be equal (n_samples, nbins) arrays, got {u.shape}, {c.shape}")
    if not 2 <= nblocks <= u.shape[0]:
        raise ValueError(f"nblocks must be in [2, n_samples={u.shape[0]}], got {nblocks!r}")
    blocks = profile_blocks(u, c, nblocks)
    return _count_mean(u, c), np.std(blocks, axis=0, ddof=1) / np.sqrt(nblocks)


def _count_mean(u: NDArray[np.float64], c: NDArray[np.float64]) -> NDArray[np.float64]:
    return (u * c).sum(axis=0) / np.maximum(c.sum(axis=0), 1)


def profile_blocks(
    u: NDArray[np.float64], c: NDArray[np.float64], nblocks: int
) -> list[NDArray[np.float64]]:
    """The count-weighted mean profile of each of nblocks contiguous blocks of samples."""
    pieces = zip(np.array_split(u, nblocks), np.array_split(c, nblocks), strict=True)
    return [_count_mean(ub, cb) for ub, cb in pieces]


def reverse_poiseuille_profile(
    z: NDArray[np.float64], g: float, L: float, rho: float, eta: float
) -> NDArray[np.float64]:
    """Analytic steady profile of `body_forces.ReversePoiseuilleForce` (module docstring)."""
    zz = np.mod(z, L)
    up = rho * g / (2 * eta) * zz * (0.5 * L - zz)
    dn = -rho * g / (2 * eta) * (zz - 0.5 * L) * (L - zz)
    return np.where(zz < 0.5 * L, up, dn)


def fit_reverse_poiseuille(
    z: NDArray[np.float64], u: NDArray[np.float64], g: float, L: float, rho: float
) -> float:
    """Least-squares eta from a measured reverse-Poiseuille profile (u is linear in 1/eta)."""
    shape = reverse_poiseuille_profile(z, g, L, rho, 1.0)
    inv_eta = float(np.dot(shape, u) / np.dot(shape, shape))
    return 1.0 / inv_eta


def check_averaging(n_steps: int, n_avg: int, sample_every: int) -> None:
    """Refuse an averaging window that holds fewer than two profile samples."""
    if not 2 * sample_every <= n_avg <= n_steps:
        raise ValueError(
            f"n_avg must be in [2 sample_every, n_steps] = [{2 * sample_every}, {n_steps}] "
            f"(two profile samples at least), got {n_avg!r}"
        )
