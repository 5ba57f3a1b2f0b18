"""Brute-force references the SDPD tests check the production kernels against.

- `brute_force`: the O(n^2) minimum-image neighbour list, for `sdpd.cells.build`.
- `compute_full`: densities, forces and torques over the *full* neighbour list, each pair
  computed from both sides (`density_pressure`, `pair_forces`), single-threaded: the reference
  for the production half-list kernels `sdpd.forces.density_half` / `forces_half`, which compute
  each pair once and scatter it into both particles. The pair formula (`forces.pair_terms`) is
  shared, so the two differ only in the summation (half vs. full list) and agree to round-off.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from sdpd import cells, forces
from sdpd.kernel import f_quintic_inv, w0_quintic, w_quintic
from sdpd.noise import pair_noise, step_key
from sdpd.pairdata import own_row, pack


@njit(cache=True)
def density_pressure(
    xpos: NDArray[np.float64],
    start: NDArray[np.int64],
    index: NDArray[np.int64],
    rc2: float,
    inv_h: float,
    w0: float,
    d0: float,
    p0: float,
    pb: float,
    nu: float,
    dens: NDArray[np.float64],
    aP: NDArray[np.float64],
    invd: NDArray[np.float64],
    ccount: NDArray[np.int64],
    cindex: NDArray[np.int64],
) -> None:
    """d_i = W(0) + sum_j W_ij; P_i = P_0 (d_i/d_0)^nu - P_b; aP_i = P_i / d_i^2 (Eq. A1, EoS);
    invd_i = 1 / d_i, for the n real particles.

    xpos (n_ext, 3): positions of real and ghost particles (`cells.extended_positions`);
    start (n + 1,), index (m,): Verlet list of extended indices. Writes dens, aP, invd (n,) and
    the neighbours within r_c: cindex[start[i] : start[i] + ccount[i]] (extended indices).
    """
    n = start.shape[0] - 1
    wself = w_quintic(0.0, inv_h, w0)
    for i in range(n):
        xi = xpos[i, 0]
        yi = xpos[i, 1]
        zi = xpos[i, 2]
        s = wself
        c = start[i]
        for k in range(start[i], start[i + 1]):
            e = np.uint64(index[k])  # unsigned: no negative-index wraparound test
            dx = xi - xpos[e, 0]
            dy = yi - xpos[e, 1]
            dz = zi - xpos[e, 2]
            r2 = dx * dx + dy * dy + dz * dz
            if r2 < rc2:
                s += w_quintic(math.sqrt(r2), inv_h, w0)
                cindex[c] = np.int64(e)
                c += 1
        ccount[i] = c - start[i]
        dens[i] = s
        p = p0 * (s / d0) ** nu - pb
        aP[i] = p / (s * s)
        invd[i] = 1.0 / s


@njit(cache=True)
def pair_forces(
    xpos: NDArray[np.float64],
    src: NDArray[np.int64],
    pd: NDArray[np.float64],
    start: NDArray[np.int64],
    ccount: NDArray[np.int64],
    cindex: NDArray[np.int64],
    inv_h: float,
    w0: float,
    cgamma: float,
    cnoise: float,
    key: np.uint64,
    force: NDArray[np.float64],
    torque: NDArray[np.float64],
) -> None:
    """Force F_i = sum_j F_ij (Eq. A1) and torque T_i = -1/2 sum_j r_ij x F_ij (Eq. A3,
    conserving sign) of every real particle, (n, 3) each, written into force and torque.

    xpos (n_ext, 3): real and ghost positions; src (n_ext,): real particle of each extended
    index; pd (n, 8): `pack`ed velocity, spin, 1/d and P/d^2; cgamma = 20 eta / 7 (Eq. A2);
    cnoise = 2 sqrt(k_B T / dt), 0 for no noise; key: step key of the counter-based random
    numbers. The neighbours of i are cindex[start[i] : start[i] + ccount[i]] (extended indices).
    """
    n = start.shape[0] - 1
    noise = cnoise > 0.0
    for i in range(n):
        xi = xpos[i, 0]
        yi = xpos[i, 1]
        zi = xpos[i, 2]
        own = own_row(pd, i)
        fx = 0.0
        fy = 0.0
        fz = 0.0
        tx = 0.0
        ty = 0.0
        tz = 0.0
        k0 = start[i]
        for k in range(k0, k0 + ccount[i]):
            # unsigned indices: numba skips the negative-index wraparound test
            e = np.uint64(cindex[k])
            jj = src[e]
            j = np.uint64(jj)
            dx = xi - xpos[e, 0]
            dy = yi - xpos[e, 1]
            dz = zi - xpos[e, 2]
            r2 = dx * dx + dy * dy + dz * dz
            if r2 == 0.0:
                continue  # coincident particles: no direction, no force
            r = math.sqrt(r2)
            inv_r = 1.0 / r
            fk = f_quintic_inv(r, inv_r, inv_h, w0)
            terms = forces.pair_terms(dx, dy, dz, inv_r, fk, own, own_row(pd, j), cgamma)
            s = pair_noise(key, i, jj) if noise else (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            px, py, pz = forces.pair_force(terms, s, cnoise)
            fx += px
            fy += py
            fz += pz
            # r_ij x F_ij, for T_i = -1/2 sum_j r_ij x F_ij
            tx += dy * pz - dz * py
            ty += dz * px - dx * pz
            tz += dx * py - dy * px
        force[i, 0] = fx
        force[i, 1] = fy
        force[i, 2] = fz
        torque[i, 0] = -0.5 * tx
        torque[i, 1] = -0.5 * ty
        torque[i, 2] = -0.5 * tz


@njit(cache=True)
def _brute(pos, L, cut2):  # type: ignore[no-untyped-def]
    n = pos.shape[0]
    counts = np.zeros(n + 1, dtype=np.int64)
    rows = []
    for i in range(n):
        row = []
        for j in range(n):
            if j != i:
                r2 = 0.0
                for a in range(3):
                    d = pos[i, a] - pos[j, a]
                    if L[a] > 0.0:
                        d -= L[a] * np.rint(d / L[a])  # minimum image, any number of boxes apart
                    r2 += d * d
                if r2 < cut2:
                    row.append(j)
        counts[i + 1] = counts[i] + len(row)
        rows.append(row)
    index = np.empty(counts[n], dtype=np.int64)
    for i in range(n):
        for m in range(len(rows[i])):
            index[counts[i] + m] = rows[i][m]
    return counts, index


def brute_force(
    pos: NDArray[np.float64], box: NDArray[np.float64], periodic: NDArray[np.bool_], cutoff: float
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """All-pairs O(n^2) minimum-image reference for `build`: (start, real indices) with rows
    increasing, to compare with `build(...).start` and `.real_index`. For tests only."""
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    L, _ = cells.min_image_arrays(np.asarray(box, float), np.asarray(periodic, bool))
    return _brute(pos, L, cutoff * cutoff)


def compute_full(pos, vel, spin, box, periodic, nlist, params, *, seed=0, step=0, buffers=None):  # type: ignore[no-untyped-def]
    """(force, torque, density) from the full-list reference kernels (no no-slip walls);
    buffers (a `forces.ForceBuffers`) receive xpos, pd and the full rows within r_c."""
    n = pos.shape[0]
    force, torque, density = np.empty((n, 3)), np.empty((n, 3)), np.empty(n)
    buf = buffers if buffers is not None else forces.ForceBuffers(n, nlist.index.shape[0])
    buf.xpos = cells.extended_positions(nlist, pos)
    h = params.h
    w0 = w0_quintic(h, 3)
    cnoise = 2.0 * math.sqrt(params.kbt / params.dt) if params.kbt > 0 else 0.0
    density_pressure(
        buf.xpos, nlist.start, nlist.index, params.rc**2, 1.0 / h, w0, params.d0, params.p0,
        params.pb, params.nu, density, buf.aP, buf.invd, buf.ccount, buf.cindex,
    )  # fmt: skip
    pack(vel, spin, buf.invd, buf.aP, buf.pd)
    pair_forces(
        buf.xpos, nlist.ext_src, buf.pd, nlist.start, buf.ccount, buf.cindex, 1.0 / h, w0,
        params.gamma_prefactor, cnoise, step_key(seed, step), force, torque,
    )  # fmt: skip
    return force, torque, density
