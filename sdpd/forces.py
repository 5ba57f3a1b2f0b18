"""SDPD pair forces (paper Eqs. A1-A2), densities and the equation of state.

Two passes over the half neighbour list (over real and ghost particles, so no minimum image is
needed; see `sdpd.cells` for the slab colouring that makes the scatter into both particles of a
pair race-free and independent of the thread count):

1. `density_half`: number density d_i = sum_j W_ij (self term included), the pressure
   P_i = P_0 (d_i / d_0)^nu - P_b, the factor P_i / d_i^2, and a compact per-step list of the
   neighbours closer than r_c (the Verlet list holds r_c + skin).
2. `forces_half`: for every pair, with r_ij = r_i - r_j, e_ij = r_ij / r_ij,
   v_ij = v_i - v_j and F_ij = -W'(r_ij) / r_ij (sdpd.kernel), the four forces of Eq. A1,

       F^C_ij = (P_i / d_i^2 + P_j / d_j^2) F_ij r_ij
       F^D_ij = -gamma_ij [v_ij + (e_ij . v_ij) e_ij]
       F^R_ij = -gamma_ij (r_ij / 2) x (psi_i + psi_j)
       F~_ij  = sigma_ij (dW^S_ij + tr[dW_ij] / 3 1) . e_ij / dt,

   gamma_ij = (20 eta / 7) F_ij / (d_i d_j), sigma_ij = 2 sqrt(k_B T gamma_ij) (Eq. A2), summed
   into the force on i, and the torque T_i = -1/2 sum_j r_ij x F_ij. The minus sign (SPEC 8.2,
   not the paper's printed plus) makes orbital plus spin angular momentum a conserved quantity:
   sum_i r_i x F_i = sum_{i<j} r_ij x F_ij is cancelled exactly by sum_i T_i.

Each pair is evaluated once and added to i and subtracted from j, so F_ji = -F_ij to the last
bit and momentum is conserved to round-off. (`density_pressure` and `pair_forces` are the
full-list versions, each pair computed from both sides; they are kept as a reference.)

Random force. dW^S + tr[dW]/3 1 is the symmetric part of a 3 x 3 matrix of independent Wiener
increments of variance dt: a symmetric matrix S sqrt(dt) with unit-variance diagonal and
variance-1/2 off-diagonal entries, so F~_ij = 2 sqrt(k_B T gamma_ij / dt) S_ij e_ij. Its
covariance, 2 k_B T gamma_ij (1 + e e) / dt, matches the dissipative matrix gamma_ij (1 + e e)
(fluctuation-dissipation). S_ij is drawn from a counter-based generator: splitmix64 of a key
made of (seed, step) and the unordered pair (min(i, j), max(i, j)), so (i, j) and (j, i) see the
same matrix, and runs are reproducible for any loop order or thread count. The entries are
uniform with the right variance (as in DPD, Groot & Warren 1997): a weakly first-order Wiener
increment, cheaper than Gaussian numbers: one 64-bit hash per pair gives six 10-bit uniforms
(1024 levels; a weak first-order scheme needs only the first two moments). With k_B T = 0 the
noise is skipped entirely.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from . import cells
from .cells import NeighbourList
from .kernel import f_quintic_inv, w0_quintic, w_quintic
from .params import FluidParams
from .state import WALL

__all__ = [
    "ForceBuffers",
    "compute",
    "density_pressure",
    "pair_forces",
    "density_half",
    "forces_half",
    "pack",
    "wall_ghost_velocities",
    "NoSlipPlanes",
    "step_key",
    "pair_noise_matrix",
    "splitmix64",
]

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
    """Bits shift .. shift + 9 of z as a zero-mean uniform number of variance 1 (1024 levels)."""
    return (np.float64(np.int64((z >> shift) & _LOW10)) - 511.5) * _SCALE10


@njit(cache=True, inline="always")
def _noise(key: np.uint64, i: int, j: int) -> tuple[float, float, float, float, float, float]:
    """Symmetric noise matrix (Sxx, Syy, Szz, Sxy, Sxz, Syz) of the unordered pair {i, j}:
    one splitmix64 hash of (key, min(i, j), max(i, j)) cut into six 10-bit uniforms; variance 1
    on the diagonal, 1/2 off it."""
    lo = i if i < j else j
    hi = j if i < j else i
    z = _mix(key ^ ((np.uint64(lo) << _S32) | np.uint64(hi)))
    return (
        _u10(z, _SH0),
        _u10(z, _SH1),
        _u10(z, _SH2),
        _u10(z, _SH3) * _INV_SQRT2,
        _u10(z, _SH4) * _INV_SQRT2,
        _u10(z, _SH5) * _INV_SQRT2,
    )


@njit(cache=True)
def _noise_matrices(
    key: np.uint64, ii: NDArray[np.int64], jj: NDArray[np.int64]
) -> NDArray[np.float64]:
    out = np.empty((ii.shape[0], 3, 3))
    for k in range(ii.shape[0]):
        sxx, syy, szz, sxy, sxz, syz = _noise(key, ii[k], jj[k])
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


@njit(cache=True, inline="always")
def pair_terms(
    pd: NDArray[np.float64],
    j: int,
    dx: float,
    dy: float,
    dz: float,
    inv_r: float,
    fk: float,
    vxi: float,
    vyi: float,
    vzi: float,
    wxi: float,
    wyi: float,
    wzi: float,
    ei: float,
    ai: float,
    cgamma: float,
) -> tuple[float, ...]:
    """The deterministic pair force F_ij of Eq. A1 on i from j, by part, for every kernel.

    (dx, dy, dz) = r_ij = r_i - r_j, inv_r = 1 / |r_ij|, fk = F(r) / r (`f_quintic_inv`); the
    i-values (velocity, spin, 1/d_i, P_i/d_i^2) come hoisted, j's are read from pd (`pack`).
    Returns conservative (P_i/d_i^2 + P_j/d_j^2) F_ij r_ij, dissipative -gamma_ij [v_ij + (e.v)
    e], rotational -gamma_ij (r_ij / 2) x (psi_i + psi_j) (3 components each), gamma_ij = cgamma
    F_ij (1/d_i)(1/d_j) (Eq. A2; the product commutes, so gamma_ij == gamma_ji to the last bit)
    and e_ij. The total is (conservative + dissipative) + rotational, component by component.
    """
    ex = dx * inv_r
    ey = dy * inv_r
    ez = dz * inv_r
    fc = (ai + pd[j, 7]) * fk
    g = cgamma * fk * (ei * pd[j, 6])
    vx = vxi - pd[j, 0]
    vy = vyi - pd[j, 1]
    vz = vzi - pd[j, 2]
    ev = ex * vx + ey * vy + ez * vz
    wx = wxi + pd[j, 3]
    wy = wyi + pd[j, 4]
    wz = wzi + pd[j, 5]
    hg = 0.5 * g
    return (
        fc * dx, fc * dy, fc * dz,
        -(g * (vx + ev * ex)), -(g * (vy + ev * ey)), -(g * (vz + ev * ez)),
        -(hg * (dy * wz - dz * wy)), -(hg * (dz * wx - dx * wz)), -(hg * (dx * wy - dy * wx)),
        g, ex, ey, ez,
    )  # fmt: skip


@njit(cache=True, inline="always")
def _pair_force(
    terms: tuple[float, ...], key: np.uint64, i: int, jj: int, cnoise: float, noise: bool
) -> tuple[float, float, float]:
    """F_ij of Eq. A1 from the `pair_terms` of the pair (i, jj) (real ids), plus its random force
    2 sqrt(k_B T gamma_ij / dt) S_ij . e_ij when noise is on."""
    px = terms[0] + terms[3] + terms[6]
    py = terms[1] + terms[4] + terms[7]
    pz = terms[2] + terms[5] + terms[8]
    if noise:
        g = terms[9]
        ex = terms[10]
        ey = terms[11]
        ez = terms[12]
        sxx, syy, szz, sxy, sxz, syz = _noise(key, i, jj)
        sg = cnoise * math.sqrt(g)
        px += sg * (sxx * ex + sxy * ey + sxz * ez)
        py += sg * (sxy * ex + syy * ey + syz * ez)
        pz += sg * (sxz * ex + syz * ey + szz * ez)
    return px, py, pz


@njit(cache=True, parallel=True)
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
    for i in prange(n):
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


@njit(cache=True, parallel=True)
def pack(
    vel: NDArray[np.float64],
    spin: NDArray[np.float64],
    invd: NDArray[np.float64],
    aP: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """out[i] = (v_i, psi_i, 1/d_i, P_i/d_i^2), (n, 8): what the force loop reads of a neighbour,
    in one 64-byte row."""
    for i in prange(vel.shape[0]):
        for c in range(3):
            out[i, c] = vel[i, c]
            out[i, 3 + c] = spin[i, c]
        out[i, 6] = invd[i]
        out[i, 7] = aP[i]


@njit(cache=True, parallel=True)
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
    """Force F_i = sum_j F_ij (Eq. A1) and torque T_i = -1/2 sum_j r_ij x F_ij (Eq. A3 with the
    sign of SPEC 8.2) of every real particle, (n, 3) each, written into force and torque.

    xpos (n_ext, 3): real and ghost positions; src (n_ext,): real particle of each extended
    index; pd (n, 8): `pack`ed velocity, spin, 1/d and P/d^2; cgamma = 20 eta / 7 (Eq. A2);
    cnoise = 2 sqrt(k_B T / dt), 0 for no noise; key: step key of the counter-based random
    numbers. The neighbours of i are cindex[start[i] : start[i] + ccount[i]] (extended indices).
    """
    n = start.shape[0] - 1
    noise = cnoise > 0.0
    for i in prange(n):
        xi = xpos[i, 0]
        yi = xpos[i, 1]
        zi = xpos[i, 2]
        vxi = pd[i, 0]
        vyi = pd[i, 1]
        vzi = pd[i, 2]
        wxi = pd[i, 3]
        wyi = pd[i, 4]
        wzi = pd[i, 5]
        ei = pd[i, 6]
        ai = pd[i, 7]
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
            terms = pair_terms(
                pd, j, dx, dy, dz, inv_r, fk, vxi, vyi, vzi, wxi, wyi, wzi, ei, ai, cgamma
            )
            px, py, pz = _pair_force(terms, key, i, jj, cnoise, noise)
            fx += px
            fy += py
            fz += pz
            # r_ij x F_ij, for T_i = -1/2 sum_j r_ij x F_ij (SPEC 8.2)
            tx += dy * pz - dz * py
            ty += dz * px - dx * pz
            tz += dx * py - dy * px
        force[i, 0] = fx
        force[i, 1] = fy
        force[i, 2] = fz
        torque[i, 0] = -0.5 * tx
        torque[i, 1] = -0.5 * ty
        torque[i, 2] = -0.5 * tz


@njit(cache=True, parallel=True)
def density_half(
    xpos: NDArray[np.float64],
    src: NDArray[np.int64],
    hstart: NDArray[np.int64],
    hindex: NDArray[np.int64],
    slab_start: NDArray[np.int64],
    slab_members: NDArray[np.int64],
    colour_start: NDArray[np.int64],
    colour_slabs: NDArray[np.int64],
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
    hcount: NDArray[np.int64],
    cindex: NDArray[np.int64],
) -> None:
    """`density_pressure` over the half list: each pair once, W_ij added to d_i and d_j.

    Slabs of one colour run in parallel, colours in turn (sdpd.cells.NeighbourList), so the
    scatter into d_j is race-free and its order fixed by the build. Writes the half neighbours
    within r_c to cindex[hstart[i] : hstart[i] + hcount[i]].
    """
    n = hstart.shape[0] - 1
    wself = w_quintic(0.0, inv_h, w0)
    for i in prange(n):
        dens[i] = wself
    for c in range(colour_start.shape[0] - 1):
        for q in prange(colour_start[c], colour_start[c + 1]):
            sl = colour_slabs[q]
            for m in range(slab_start[sl], slab_start[sl + 1]):
                i = slab_members[m]
                xi = xpos[i, 0]
                yi = xpos[i, 1]
                zi = xpos[i, 2]
                acc = 0.0
                cp = hstart[i]
                for k in range(hstart[i], hstart[i + 1]):
                    e = np.uint64(hindex[k])  # unsigned: no negative-index wraparound test
                    dx = xi - xpos[e, 0]
                    dy = yi - xpos[e, 1]
                    dz = zi - xpos[e, 2]
                    r2 = dx * dx + dy * dy + dz * dz
                    if r2 < rc2:
                        w = w_quintic(math.sqrt(r2), inv_h, w0)
                        acc += w
                        dens[src[e]] += w
                        cindex[cp] = np.int64(e)
                        cp += 1
                hcount[i] = cp - hstart[i]
                dens[i] += acc
    for i in prange(n):
        s = dens[i]
        p = p0 * (s / d0) ** nu - pb  # equation of state
        aP[i] = p / (s * s)
        invd[i] = 1.0 / s


@njit(cache=True, parallel=True)
def forces_half(
    xpos: NDArray[np.float64],
    src: NDArray[np.int64],
    pd: NDArray[np.float64],
    hstart: NDArray[np.int64],
    hcount: NDArray[np.int64],
    cindex: NDArray[np.int64],
    slab_start: NDArray[np.int64],
    slab_members: NDArray[np.int64],
    colour_start: NDArray[np.int64],
    colour_slabs: NDArray[np.int64],
    inv_h: float,
    w0: float,
    cgamma: float,
    cnoise: float,
    key: np.uint64,
    force: NDArray[np.float64],
    torque: NDArray[np.float64],
) -> None:
    """`pair_forces` over the half list: each pair computed once, +F_ij into i and -F_ij into j,
    and -1/2 r_ij x F_ij into the torques of both (r_ji x F_ji = r_ij x F_ij). Same colouring
    as `density_half`; the neighbours are those it wrote to cindex."""
    n = hstart.shape[0] - 1
    noise = cnoise > 0.0
    for i in prange(n):
        for c in range(3):
            force[i, c] = 0.0
            torque[i, c] = 0.0
    for col in range(colour_start.shape[0] - 1):
        for q in prange(colour_start[col], colour_start[col + 1]):
            sl = colour_slabs[q]
            for m in range(slab_start[sl], slab_start[sl + 1]):
                i = slab_members[m]
                xi = xpos[i, 0]
                yi = xpos[i, 1]
                zi = xpos[i, 2]
                vxi = pd[i, 0]
                vyi = pd[i, 1]
                vzi = pd[i, 2]
                wxi = pd[i, 3]
                wyi = pd[i, 4]
                wzi = pd[i, 5]
                ei = pd[i, 6]
                ai = pd[i, 7]
                fx = 0.0
                fy = 0.0
                fz = 0.0
                tx = 0.0
                ty = 0.0
                tz = 0.0
                k0 = hstart[i]
                for k in range(k0, k0 + hcount[i]):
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
                    terms = pair_terms(
                        pd, j, dx, dy, dz, inv_r, fk, vxi, vyi, vzi, wxi, wyi, wzi, ei, ai, cgamma
                    )
                    px, py, pz = _pair_force(terms, key, i, jj, cnoise, noise)
                    fx += px
                    fy += py
                    fz += pz
                    force[j, 0] -= px  # F_ji = -F_ij (Newton's third law, exactly)
                    force[j, 1] -= py
                    force[j, 2] -= pz
                    # -1/2 r_ij x F_ij for both i and j (SPEC 8.2)
                    qx = -0.5 * (dy * pz - dz * py)
                    qy = -0.5 * (dz * px - dx * pz)
                    qz = -0.5 * (dx * py - dy * px)
                    tx += qx
                    ty += qy
                    tz += qz
                    torque[j, 0] += qx
                    torque[j, 1] += qy
                    torque[j, 2] += qz
                force[i, 0] += fx
                force[i, 1] += fy
                force[i, 2] += fz
                torque[i, 0] += tx
                torque[i, 1] += ty
                torque[i, 2] += tz


@njit(cache=True, parallel=True)
def wall_ghost_velocities(
    xpos: NDArray[np.float64],
    src: NDArray[np.int64],
    start: NDArray[np.int64],
    index: NDArray[np.int64],
    ptype: NDArray[np.int64],
    vel: NDArray[np.float64],
    spin: NDArray[np.float64],
    rc2: float,
    inv_h: float,
    w0: float,
    pd: NDArray[np.float64],
    axis: int = -1,
    lo: float = 0.0,
    hi: float = 0.0,
    ratio_max: float = 1.0,
) -> None:
    """No-slip walls: for every wall particle w with moving neighbours within r_c, set its
    velocity in pd (the pair forces only) to 2 u_w - <v> and its spin to <psi>, with <.> the
    kernel-weighted (Shepard) average over its non-wall neighbours (Adami, Hu & Adams,
    J. Comput. Phys. 231, 7057 (2012)); the prescribed u_w = vel[w] itself is not changed.

    axis >= 0: planar walls beyond the fluid's lo <= x_axis < hi (`NoSlipPlanes`). The velocity
    is then extrapolated linearly through the wall surface, u_w - beta (<v> - u_w) with
    beta = min(d / <h>, ratio_max), d the wall particle's depth below its surface and <h> the
    Shepard mean height of its fluid neighbours above it: exact for a linear shear flow where
    beta <= ratio_max (the mirror rule, beta = 1, is exact only for d = <h>). A wall particle
    whose fluid neighbours all sit on its surface (<h> = 0) gets the mirror rule. `compute`
    refuses planes with wall particles between them."""
    n = start.shape[0] - 1
    for w in prange(n):
        if ptype[w] != 1:
            continue
        xw = xpos[w, 0]
        yw = xpos[w, 1]
        zw = xpos[w, 2]
        sw = 0.0
        sv0 = 0.0
        sv1 = 0.0
        sv2 = 0.0
        sp0 = 0.0
        sp1 = 0.0
        sp2 = 0.0
        sh = 0.0
        below = axis >= 0 and xpos[w, axis] < lo
        for k in range(start[w], start[w + 1]):
            e = index[k]
            j = src[e]
            if ptype[j] == WALL:
                continue
            dx = xw - xpos[e, 0]
            dy = yw - xpos[e, 1]
            dz = zw - xpos[e, 2]
            r2 = dx * dx + dy * dy + dz * dz
            if r2 < rc2:
                wt = w_quintic(math.sqrt(r2), inv_h, w0)
                sw += wt
                sv0 += wt * vel[j, 0]
                sv1 += wt * vel[j, 1]
                sv2 += wt * vel[j, 2]
                sp0 += wt * spin[j, 0]
                sp1 += wt * spin[j, 1]
                sp2 += wt * spin[j, 2]
                if axis >= 0:
                    xj = xpos[e, axis]
                    sh += wt * ((xj - lo) if below else (hi - xj))
        if sw > 0.0:
            if axis >= 0 and sh > 0.0:
                xa = xpos[w, axis]
                beta = min(((lo - xa) if below else (xa - hi)) * sw / sh, ratio_max)
                pd[w, 0] = vel[w, 0] - beta * (sv0 / sw - vel[w, 0])
                pd[w, 1] = vel[w, 1] - beta * (sv1 / sw - vel[w, 1])
                pd[w, 2] = vel[w, 2] - beta * (sv2 / sw - vel[w, 2])
            else:
                pd[w, 0] = 2.0 * vel[w, 0] - sv0 / sw
                pd[w, 1] = 2.0 * vel[w, 1] - sv1 / sw
                pd[w, 2] = 2.0 * vel[w, 2] - sv2 / sw
            pd[w, 3] = sp0 / sw
            pd[w, 4] = sp1 / sw
            pd[w, 5] = sp2 / sw


@dataclass(frozen=True)
class NoSlipPlanes:
    """Planar no-slip walls for `wall_ghost_velocities`' linear extrapolation.

    The fluid occupies lo <= x_axis < hi; wall particles lie below lo or above hi. ratio_max
    caps the extrapolation factor d / <h> of the deepest wall particles, whose few fluid
    neighbours sit at the edge of their kernel (default 4: exact for wall particles down to
    about 0.35 r_c below the surface with the quintic kernel, h = r_c / 3).
    """

    axis: int
    lo: float
    hi: float
    ratio_max: float = 4.0

    def __post_init__(self) -> None:
        if self.axis not in (0, 1, 2):
            raise ValueError(f"NoSlipPlanes.axis must be 0, 1 or 2, got {self.axis!r}")
        if not (math.isfinite(self.lo) and math.isfinite(self.hi) and self.hi > self.lo):
            raise ValueError(f"NoSlipPlanes needs finite lo < hi, got {self.lo!r}, {self.hi!r}")
        check_ratio_max("NoSlipPlanes.ratio_max", self.ratio_max)


def check_ratio_max(name: str, value: object) -> None:
    """Refuse an extrapolation cap that is not a finite number >= 1 (bools and strings too)."""
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not (number and math.isfinite(value) and value >= 1.0):  # type: ignore[arg-type,operator]
        raise ValueError(f"{name} must be a finite number >= 1, got {value!r}")


class ForceBuffers:
    """Scratch arrays of one force evaluation (pressure factors, compact neighbour list)."""

    def __init__(self, n: int, m: int) -> None:
        self.aP = np.empty(n)
        self.invd = np.empty(n)
        self.ccount = np.empty(n, dtype=np.int64)
        self.cindex = np.empty(max(m, 1), dtype=np.int64)
        self.xpos = np.empty((0, 3))
        self.pd = np.empty((n, 8))

    def fits(self, n: int, m: int) -> bool:
        return self.aP.shape[0] == n and self.cindex.shape[0] >= m


def compute(
    pos: NDArray[np.float64],
    vel: NDArray[np.float64],
    spin: NDArray[np.float64],
    box: NDArray[np.float64],
    periodic: NDArray[np.bool_],
    nlist: NeighbourList,
    params: FluidParams,
    *,
    seed: int = 0,
    step: int = 0,
    force: NDArray[np.float64] | None = None,
    torque: NDArray[np.float64] | None = None,
    density: NDArray[np.float64] | None = None,
    buffers: ForceBuffers | None = None,
    full: bool = False,
    ptype: NDArray[np.int64] | None = None,
    no_slip_walls: bool | NoSlipPlanes = False,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Densities, pair forces and torques of all particles: returns (force, torque, density).

    pos, vel, spin: (n, 3); nlist: a list with cutoff >= params.rc built for positions within
    (cutoff - rc) / 2 of these. Outputs are written into the given arrays when passed. The random
    force uses (seed, step); with params.kbt == 0 it is off. full=True uses the full-list
    reference kernels (each pair from both sides; same forces to round-off, about 2x slower);
    buffers.ccount then counts full rather than half rows. no_slip_walls (needs ptype): wall
    particles enter the pair forces with mirrored velocities (`wall_ghost_velocities`), or, given
    `NoSlipPlanes`, with velocities extrapolated linearly through planar walls; the full-list
    reference has no such option.
    """
    n = pos.shape[0]
    if nlist.cutoff < params.rc or nlist.start.shape[0] != n + 1:
        raise ValueError(
            f"nlist must cover cutoff >= rc={params.rc} for {n} particles, got cutoff "
            f"{nlist.cutoff} for {nlist.start.shape[0] - 1}"
        )
    force = np.empty((n, 3)) if force is None else force
    torque = np.empty((n, 3)) if torque is None else torque
    density = np.empty(n) if density is None else density
    m = nlist.index.shape[0]
    if buffers is None or not buffers.fits(n, m):
        buffers = ForceBuffers(n, m)
    xpos = cells.extended_positions(nlist, pos, buffers.xpos)
    buffers.xpos = xpos
    h = params.h
    w0 = w0_quintic(h, 3)
    nl = nlist
    cnoise = 2.0 * math.sqrt(params.kbt / params.dt) if params.kbt > 0 else 0.0
    key = step_key(seed, step)
    if full:
        density_pressure(
            xpos, nl.start, nl.index, params.rc**2, 1.0 / h, w0, params.d0, params.p0,
            params.pb, params.nu, density, buffers.aP, buffers.invd, buffers.ccount,
            buffers.cindex,
        )  # fmt: skip
        pack(vel, spin, buffers.invd, buffers.aP, buffers.pd)
        pair_forces(
            xpos, nl.ext_src, buffers.pd, nl.start, buffers.ccount, buffers.cindex, 1.0 / h, w0,
            params.gamma_prefactor, cnoise, key, force, torque,
        )  # fmt: skip
        return force, torque, density
    density_half(
        xpos, nl.ext_src, nl.half_start, nl.half_index, nl.slab_start, nl.slab_members,
        nl.colour_start, nl.colour_slabs, params.rc**2, 1.0 / h, w0, params.d0, params.p0,
        params.pb, params.nu, density, buffers.aP, buffers.invd, buffers.ccount, buffers.cindex,
    )  # fmt: skip
    pack(vel, spin, buffers.invd, buffers.aP, buffers.pd)
    if no_slip_walls:
        if ptype is None:
            raise ValueError("no_slip_walls=True needs ptype")
        pl = no_slip_walls if isinstance(no_slip_walls, NoSlipPlanes) else None
        if pl is not None:
            x = pos[ptype == WALL, pl.axis]
            inside = (x >= pl.lo) & (x < pl.hi)
            if inside.any():
                raise ValueError(
                    f"NoSlipPlanes(axis={pl.axis}, lo={pl.lo}, hi={pl.hi}): {int(inside.sum())} "
                    f"wall particles lie between the planes (e.g. at {float(x[inside][0])!r}); "
                    "walls must lie below lo or at/above hi"
                )
        wall_ghost_velocities(
            xpos, nl.ext_src, nl.start, nl.index, ptype, vel, spin, params.rc**2, 1.0 / h, w0,
            buffers.pd, -1 if pl is None else pl.axis, 0.0 if pl is None else pl.lo,
            0.0 if pl is None else pl.hi, 1.0 if pl is None else pl.ratio_max,
        )  # fmt: skip
    forces_half(
        xpos, nl.ext_src, buffers.pd, nl.half_start, buffers.ccount, buffers.cindex, nl.slab_start,
        nl.slab_members, nl.colour_start, nl.colour_slabs, 1.0 / h, w0, params.gamma_prefactor,
        cnoise, key, force, torque,
    )  # fmt: skip
    return force, torque, density
