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
   into the force on i, and the torque T_i = -1/2 sum_j r_ij x F_ij. The minus sign (not the
   paper's printed plus) makes orbital plus spin angular momentum a conserved quantity:
   sum_i r_i x F_i = sum_{i<j} r_ij x F_ij is cancelled exactly by sum_i T_i.

Each pair is evaluated once and added to i and subtracted from j, so F_ji = -F_ij to the last
bit and momentum is conserved to round-off. (The tests hold a full-list version, each pair
computed from both sides, as the reference these kernels are checked against.)

Random force: F~_ij = 2 sqrt(k_B T gamma_ij / dt) S_ij e_ij with S_ij the symmetric random
matrix of the pair (`sdpd.noise`); its covariance 2 k_B T gamma_ij (1 + e e) / dt matches the
dissipative matrix gamma_ij (1 + e e) (fluctuation-dissipation). With k_B T = 0 the noise is
skipped entirely.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from . import cells
from .cells import NeighbourList, PairList
from .kernel import f_quintic_inv, w_quintic
from .noise import hash_noise, pair_hash, step_key
from .pairdata import (
    PD_AP,
    PD_INVD,
    PD_VX,
    PD_VY,
    PD_VZ,
    PD_WIDTH,
    PD_WX,
    PD_WY,
    PD_WZ,
    PairConstants,
    own_row,
    pack,
    pair_constants,
)  # fmt: skip
from .params import FluidParams
from .walls import FROZEN, WallBoundary

__all__ = [
    "ForceBuffers",
    "compute",
    "prepare",
    "density_half",
    "forces_half",
    "pair_terms",
    "pair_force",
    "FASTMATH",
    "T_CONS",
    "T_DISS",
    "T_ROT",
    "T_GAMMA",
    "T_E",
]

T_CONS, T_DISS, T_ROT = 0, 3, 6
"""Offsets of the conservative, dissipative and rotational force (3 components each) in the
tuple `pair_terms` returns."""
T_GAMMA = 9
"""Offset of gamma_ij in the `pair_terms` tuple."""
T_E = 10
"""Offset of the unit vector e_ij (3 components) in the `pair_terms` tuple."""


FASTMATH = {"contract", "reassoc", "arcp", "nsz"}
"""The fastmath flags of the force pass: fused multiply-adds, reassociated sums (the vectorised
loop sums four pairs at a time), reciprocals and the sign of zero. Never "nnan" / "ninf": a
blown-up run must still give NaN and inf, which the stability checks catch."""


@njit(cache=True, inline="always")
def pair_terms(
    dx: float,
    dy: float,
    dz: float,
    inv_r: float,
    fk: float,
    own: tuple[float, ...],
    other: tuple[float, ...],
    cgamma: float,
) -> tuple[float, ...]:
    """The deterministic pair force F_ij of Eq. A1 on i from j, by part, for every kernel.

    (dx, dy, dz) = r_ij = r_i - r_j, inv_r = 1 / |r_ij| (0 for coincident particles: no force),
    fk = F(r) / r (`f_quintic_inv`); own, other: the packed rows (velocity, spin, 1/d, P/d^2)
    of i and j (`pairdata.own_row`).
    Returns conservative (P_i/d_i^2 + P_j/d_j^2) F_ij r_ij, dissipative -gamma_ij [v_ij + (e.v)
    e], rotational -gamma_ij (r_ij / 2) x (psi_i + psi_j) (3 components each), gamma_ij = cgamma
    F_ij (1/d_i)(1/d_j) (Eq. A2; the product commutes, so gamma_ij == gamma_ji to the last bit)
    and e_ij, at the offsets T_CONS, T_DISS, T_ROT, T_GAMMA, T_E. The total is (conservative +
    dissipative) + rotational, component by component.
    """
    vxi, vyi, vzi, wxi, wyi, wzi, ei, ai = own
    vxj, vyj, vzj, wxj, wyj, wzj, ej, aj = other
    ex = dx * inv_r
    ey = dy * inv_r
    ez = dz * inv_r
    fc = (ai + aj) * fk
    g = cgamma * fk * (ei * ej)
    vx = vxi - vxj
    vy = vyi - vyj
    vz = vzi - vzj
    ev = ex * vx + ey * vy + ez * vz
    wx = wxi + wxj
    wy = wyi + wyj
    wz = wzi + wzj
    hg = 0.5 * g
    return (
        fc * dx, fc * dy, fc * dz,
        -(g * (vx + ev * ex)), -(g * (vy + ev * ey)), -(g * (vz + ev * ez)),
        -(hg * (dy * wz - dz * wy)), -(hg * (dz * wx - dx * wz)), -(hg * (dx * wy - dy * wx)),
        g, ex, ey, ez,
    )  # fmt: skip


@njit(cache=True, inline="always")
def pair_force(
    terms: tuple[float, ...], s: tuple[float, ...], cnoise: float
) -> tuple[float, float, float]:
    """F_ij of Eq. A1 from the `pair_terms` of a pair plus its random force
    2 sqrt(k_B T gamma_ij / dt) S_ij . e_ij, with s = (Sxx, Syy, Szz, Sxy, Sxz, Syz) the pair's
    noise matrix (`noise.pair_noise`) and cnoise = 2 sqrt(k_B T / dt) (0: no noise)."""
    px = terms[T_CONS] + terms[T_DISS] + terms[T_ROT]
    py = terms[T_CONS + 1] + terms[T_DISS + 1] + terms[T_ROT + 1]
    pz = terms[T_CONS + 2] + terms[T_DISS + 2] + terms[T_ROT + 2]
    ex = terms[T_E]
    ey = terms[T_E + 1]
    ez = terms[T_E + 2]
    sxx, syy, szz, sxy, sxz, syz = s
    sg = cnoise * math.sqrt(terms[T_GAMMA])
    px += sg * (sxx * ex + sxy * ey + sxz * ez)
    py += sg * (sxy * ex + syy * ey + syz * ez)
    pz += sg * (sxz * ex + syz * ey + szz * ez)
    return px, py, pz


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def density_half(
    xpos: NDArray[np.float64],
    pl: PairList,
    pc: PairConstants,
    dens: NDArray[np.float64],
    aP: NDArray[np.float64],
    invd: NDArray[np.float64],
    hcount: NDArray[np.int64],
    cindex: NDArray[np.int64],
    creal: NDArray[np.int64],
) -> None:
    """d_i = W(0) + sum_j W_ij; P_i = P_0 (d_i/d_0)^nu - P_b; aP_i = P_i / d_i^2 (Eq. A1, EoS);
    invd_i = 1 / d_i, over the half list: each pair once, W_ij added to d_i and d_j.

    xpos (n_ext, 3): positions of real and ghost particles (`cells.extended_positions`); pl: the
    neighbour list (`NeighbourList.arrays`); pc: `pairdata.PairConstants`. Writes dens, aP,
    invd (n,).

    Slabs of one colour run in parallel, colours in turn (sdpd.cells.NeighbourList), so the
    scatter into d_j is race-free and its order fixed by the build. Writes the half neighbours
    within r_c to cindex[hstart[i] : hstart[i] + hcount[i]] (extended indices) and their real
    indices to creal (same places), so the force pass reads no src[e] before the neighbour's row.

    Pair groups (pl.group, `PairList.with_groups`): a pair of two particles of the same nonzero
    group (the robot's own particles, `ParticleState.group`) is left out of that list, so the
    force pass (and the stress passes) never see it; its W_ij still counts in both densities.
    """
    src, hstart, hindex, group = pl.src, pl.hstart, pl.hindex, pl.group
    slab_start, slab_members = pl.slab_start, pl.slab_members
    colour_start, colour_slabs = pl.colour_start, pl.colour_slabs
    grouped = group.shape[0] > 0
    rc2, inv_h, w0, d0, p0, pb, nu = pc.rc2, pc.inv_h, pc.w0, pc.d0, pc.p0, pc.pb, pc.nu
    n = hstart.shape[0] - 1
    wself = w_quintic(0.0, inv_h, w0)
    cap = 1
    for i in range(n):
        cap = max(cap, hstart[i + 1] - hstart[i])
    for i in prange(n):
        dens[i] = wself
    for c in range(colour_start.shape[0] - 1):
        for q in prange(colour_start[c], colour_start[c + 1]):
            rr = np.empty(cap)  # per slab: r^2, W and neighbour of one row's pairs within r_c
            ww = np.empty(cap)
            ee = np.empty(cap, dtype=np.int64)
            sl = colour_slabs[q]
            for m in range(slab_start[sl], slab_start[sl + 1]):
                i = slab_members[m]
                xi = xpos[i, 0]
                yi = xpos[i, 1]
                zi = xpos[i, 2]
                k0 = hstart[i]
                cnt = 0
                for k in range(hstart[i + 1] - k0):  # gather r^2, keep the pairs within r_c
                    e = hindex[k0 + k]
                    ue = np.uint64(e)  # unsigned: no negative-index wraparound test
                    dx = xi - xpos[ue, 0]
                    dy = yi - xpos[ue, 1]
                    dz = zi - xpos[ue, 2]
                    r2 = dx * dx + dy * dy + dz * dz
                    # written always, kept by advancing cnt only when inside (no branch on
                    # r2 < rc2, which is taken about half the time, at random); a NaN position
                    # (a blow-up) is never inside, so it stays out of its neighbours'
                    # densities and the stability check names the particle that blew up
                    rr[cnt] = r2
                    ee[cnt] = e
                    cnt += r2 < rc2
                acc = 0.0
                for k in range(cnt):  # W, vectorised
                    w = w_quintic(math.sqrt(rr[k]), inv_h, w0)
                    ww[k] = w
                    acc += w
                cp = k0
                gi = group[i] if grouped else 0
                if gi == 0:
                    for k in range(cnt):  # scatter W into d_j; the force pass's pairs
                        e = ee[k]
                        jr = src[np.uint64(e)]
                        dens[jr] += ww[k]
                        cindex[cp + k] = e
                        creal[cp + k] = jr
                    cp += cnt
                else:
                    for k in range(cnt):  # the same, leaving out the pairs of i's own group
                        e = ee[k]
                        jr = src[np.uint64(e)]
                        dens[jr] += ww[k]
                        cindex[cp] = e
                        creal[cp] = jr
                        cp += group[jr] != gi
                hcount[i] = cp - k0
                dens[i] += acc
    for i in prange(n):
        s = dens[i]
        p = p0 * (s / d0) ** nu - pb  # equation of state
        aP[i] = p / (s * s)
        invd[i] = 1.0 / s


_G_DX, _G_PD, _G_WIDTH = 0, 3, 11
"""Rows of the gathered neighbour block of `forces_half`: r_ij (3), the neighbour's packed row
(PD_WIDTH)."""


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def forces_half(
    xpos: NDArray[np.float64],
    pl: PairList,
    pd: NDArray[np.float64],
    hcount: NDArray[np.int64],
    cindex: NDArray[np.int64],
    creal: NDArray[np.int64],
    pc: PairConstants,
    key: np.uint64,
    force: NDArray[np.float64],
    torque: NDArray[np.float64],
) -> None:
    """Force F_i = sum_j F_ij (Eq. A1) and torque T_i = -1/2 sum_j r_ij x F_ij (Eq. A3 with the
    angular-momentum-conserving sign) of every real particle, (n, 3) each, into force, torque.

    Over the half list: each pair computed once, +F_ij into i and -F_ij into j, and
    -1/2 r_ij x F_ij into the torques of both (r_ji x F_ji = r_ij x F_ij). Same colouring as
    `density_half`; the neighbours are those it wrote to cindex and creal. pd (n, PD_WIDTH):
    `pack`ed velocity, spin, 1/d and P/d^2; pc: `pairdata.PairConstants` (cnoise 0: no noise);
    key: step key of the counter-based random numbers (`sdpd.noise`).

    Each row of i runs in three loops: gather (the neighbours' r_ij, packed rows and noise
    matrices into a block of contiguous columns), compute (the pair forces, a loop of pure
    arithmetic that the compiler vectorises, four pairs per instruction), scatter (-F_ij and
    the torque into j). Kept whole: the hoisted i-values and the scatter into j are one loop
    nest."""
    hstart = pl.hstart
    slab_start, slab_members = pl.slab_start, pl.slab_members
    colour_start, colour_slabs = pl.colour_start, pl.colour_slabs
    inv_h, w0, cgamma, cnoise = pc.inv_h, pc.w0, pc.cgamma, pc.cnoise
    n = hstart.shape[0] - 1
    noise = cnoise > 0.0
    cap = 1
    for i in range(n):
        cap = max(cap, hcount[i])
    for i in prange(n):
        for c in range(3):
            force[i, c] = 0.0
            torque[i, c] = 0.0
    for col in range(colour_start.shape[0] - 1):
        for q in prange(colour_start[col], colour_start[col + 1]):
            blk = np.zeros((_G_WIDTH, cap))  # per slab: the gathered neighbours of one row
            zz = np.zeros(cap, dtype=np.uint64)  # and their pair hashes (noise)
            out = np.empty((6, cap))
            sl = colour_slabs[q]
            for mm in range(slab_start[sl], slab_start[sl + 1]):
                i = slab_members[mm]
                xi = xpos[i, 0]
                yi = xpos[i, 1]
                zi = xpos[i, 2]
                own = own_row(pd, i)
                k0 = hstart[i]
                cnt = hcount[i]
                for m in range(cnt):  # gather
                    e = np.uint64(cindex[k0 + m])
                    jj = creal[k0 + m]
                    j = np.uint64(jj)
                    blk[_G_DX, m] = xi - xpos[e, 0]
                    blk[_G_DX + 1, m] = yi - xpos[e, 1]
                    blk[_G_DX + 2, m] = zi - xpos[e, 2]
                    for c in range(PD_WIDTH):
                        blk[_G_PD + c, m] = pd[j, c]
                    if noise:
                        zz[m] = pair_hash(key, i, jj)
                fx = 0.0
                fy = 0.0
                fz = 0.0
                tx = 0.0
                ty = 0.0
                tz = 0.0
                for m in range(cnt):  # compute: no loads but the block's, vectorised
                    dx = blk[_G_DX, m]
                    dy = blk[_G_DX + 1, m]
                    dz = blk[_G_DX + 2, m]
                    r2 = dx * dx + dy * dy + dz * dz
                    r = math.sqrt(r2)
                    inv_r = 1.0 / r if r2 > 0.0 else 0.0  # coincident particles: no force
                    fk = f_quintic_inv(r, inv_r, inv_h, w0)
                    other = (
                        blk[_G_PD + PD_VX, m], blk[_G_PD + PD_VY, m], blk[_G_PD + PD_VZ, m],
                        blk[_G_PD + PD_WX, m], blk[_G_PD + PD_WY, m], blk[_G_PD + PD_WZ, m],
                        blk[_G_PD + PD_INVD, m], blk[_G_PD + PD_AP, m],
                    )  # fmt: skip
                    s = hash_noise(zz[m])  # noise off: cnoise = 0, so no random force
                    terms = pair_terms(dx, dy, dz, inv_r, fk, own, other, cgamma)
                    px, py, pz = pair_force(terms, s, cnoise)
                    # -1/2 r_ij x F_ij for both i and j (the conserving sign)
                    qx = -0.5 * (dy * pz - dz * py)
                    qy = -0.5 * (dz * px - dx * pz)
                    qz = -0.5 * (dx * py - dy * px)
                    fx += px
                    fy += py
                    fz += pz
                    tx += qx
                    ty += qy
                    tz += qz
                    out[0, m] = px
                    out[1, m] = py
                    out[2, m] = pz
                    out[3, m] = qx
                    out[4, m] = qy
                    out[5, m] = qz
                for m in range(cnt):  # scatter: F_ji = -F_ij (Newton's third law, exactly)
                    j = np.uint64(creal[k0 + m])
                    force[j, 0] -= out[0, m]
                    force[j, 1] -= out[1, m]
                    force[j, 2] -= out[2, m]
                    torque[j, 0] += out[3, m]
                    torque[j, 1] += out[4, m]
                    torque[j, 2] += out[5, m]
                force[i, 0] += fx
                force[i, 1] += fy
                force[i, 2] += fz
                torque[i, 0] += tx
                torque[i, 1] += ty
                torque[i, 2] += tz


class ForceBuffers:
    """Scratch arrays of one force evaluation (pressure factors, compact neighbour list)."""

    def __init__(self, n: int, m: int) -> None:
        self.aP = np.empty(n)
        self.invd = np.empty(n)
        self.ccount = np.empty(n, dtype=np.int64)
        self.cindex = np.empty(max(m, 1), dtype=np.int64)
        self.creal = np.empty(max(m, 1), dtype=np.int64)
        self.xpos = np.empty((0, 3))
        self.pd = np.empty((n, PD_WIDTH))

    def fits(self, n: int, m: int) -> bool:
        return self.aP.shape[0] == n and self.cindex.shape[0] >= m


def prepare(
    pos: NDArray[np.float64],
    vel: NDArray[np.float64],
    spin: NDArray[np.float64],
    nlist: NeighbourList,
    params: FluidParams,
    *,
    density: NDArray[np.float64] | None = None,
    buffers: ForceBuffers | None = None,
    ptype: NDArray[np.int64] | None = None,
    boundary: WallBoundary = FROZEN,
    group: NDArray[np.int64] | None = None,
) -> ForceBuffers:
    """The density pass and what the pair loops read: returns the buffers, holding xpos, the
    packed rows pd (wall rows as `boundary` gives them) and the half rows within r_c
    (ccount, cindex); the densities go into `density` when given. Shared by `compute` and the
    stress passes (`sdpd.stress`), so they see the solver's own densities and pair list.
    group: (n,) pair groups (`ParticleState.group`; None: none), see `density_half`."""
    n = pos.shape[0]
    if nlist.cutoff < params.rc or nlist.start.shape[0] != n + 1:
        raise ValueError(
            f"nlist must cover cutoff >= rc={params.rc} for {n} particles, got cutoff "
            f"{nlist.cutoff} for {nlist.start.shape[0] - 1}"
        )
    density = np.empty(n) if density is None else density
    m = nlist.half_index.shape[0]  # the compact list holds at most the half list
    if buffers is None or not buffers.fits(n, m):
        buffers = ForceBuffers(n, m)
    xpos = cells.extended_positions(nlist, pos, buffers.xpos)
    buffers.xpos = xpos
    if group is not None and group.shape != (n,):
        raise ValueError(f"group must have shape ({n},), got {group.shape}")
    pl = nlist.arrays.with_groups(group)
    pc = pair_constants(params)
    density_half(xpos, pl, pc, density, buffers.aP, buffers.invd, buffers.ccount, buffers.cindex,
                 buffers.creal)  # fmt: skip
    pack(vel, spin, buffers.invd, buffers.aP, buffers.pd)
    boundary.apply(xpos, pl, pos, vel, spin, ptype, pc, buffers.pd)
    return buffers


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
    ptype: NDArray[np.int64] | None = None,
    boundary: WallBoundary = FROZEN,
    group: NDArray[np.int64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Densities, pair forces and torques of all particles: returns (force, torque, density).

    pos, vel, spin: (n, 3); nlist: a list with cutoff >= params.rc built for positions within
    (cutoff - rc) / 2 of these. Outputs are written into the given arrays when passed. The random
    force uses (seed, step); with params.kbt == 0 it is off. boundary: how wall particles enter
    the pair forces (`sdpd.walls`: `FrozenWalls`, the default, `MirrorWalls`, `NoSlipPlanes`;
    the no-slip ones need ptype). buffers: scratch arrays, reused between calls
    (buffers.ccount: half rows within r_c). group: (n,) pair groups, two particles of the same
    nonzero group exert no pair force on each other (`density_half`; None: every pair acts).
    """
    n = pos.shape[0]
    density = np.empty(n) if density is None else density
    buffers = prepare(pos, vel, spin, nlist, params, density=density, buffers=buffers,
                      ptype=ptype, boundary=boundary, group=group)  # fmt: skip
    force = np.empty((n, 3)) if force is None else force
    torque = np.empty((n, 3)) if torque is None else torque
    forces_half(
        buffers.xpos, nlist.arrays, buffers.pd, buffers.ccount, buffers.cindex, buffers.creal,
        pair_constants(params), step_key(seed, step), force, torque,
    )  # fmt: skip
    return force, torque, density
