"""Rotne-Prager-Yamakawa mobility of equal beads, in free space and above a no-slip plane.

In Stokes flow the velocities of N beads are linear in the forces on them, ``U = M F``. The RPY
tensor is the Oseen tensor averaged over the surfaces of both spheres (Rotne & Prager, J. Chem.
Phys. 50, 4831, 1969; Yamakawa, J. Chem. Phys. 53, 436, 1970); written with ``mu0 = 1 / (6 pi eta
a)`` and ``r = x_i - x_j``, ``e = r / |r|``:

- self, ``M_ii = mu0 I``;
- ``|r| >= 2a``: ``M_ij = mu0 (3a / 4r) [(1 + 2a^2 / 3r^2) I + (1 - 2a^2 / r^2) e e]``;
- overlapping beads, ``|r| < 2a``: ``M_ij = mu0 [(1 - 9r / 32a) I + (3r / 32a) e e]`` (Rotne &
  Prager 1969; that the surface average gives exactly this for overlapping spheres is
  shown by Wajnryb, Mizerski, Zuk & Szymczak, J. Fluid Mech. 731, R3, 2013, and Zuk, Wajnryb,
  Mizerski & Szymczak, J. Fluid Mech. 741, R5, 2014). ``M`` is then positive definite for every
  configuration, so beads may overlap (the robot's filaments do).

Above a no-slip plane ``z = 0`` the Oseen tensor becomes Blake's (Proc. Camb. Phil. Soc. 70,
303, 1971): the free Stokeslet plus an image system (a Stokeslet, a source dipole and a Stokeslet
doublet at the mirror point). The image part is regular wherever both beads are above the plane
(``z > a``), so its surface average is exactly the Faxen operator ``(1 + a^2 / 6 lap_i)(1 + a^2 /
6 lap_j)`` applied to it; Swan & Brady (Phys. Fluids 19, 113306, 2007, appendices) wrote that out
in closed form. Added to the free RPY tensor (overlapping form included) it is the RPY-Blake
mobility used here. The self term gives the parallel / normal self-mobilities ``mu0 [1 - 9/16 s +
1/8 s^3 - 1/16 s^5]`` and ``mu0 [1 - 9/8 s + 1/2 s^3 - 1/8 s^5]`` with ``s = a / h`` (Swan &
Brady 2007). Positions must stay above ``z = a`` (checked).

Kernels: :func:`mobility_times_force` (matrix-free ``U = M F``, one pass over pairs, the time loop's
product) and :func:`mobility` (the dense ``3N x 3N`` matrix). :func:`add_axial_slip` (and its
dense :func:`axial_slip_matrix`) adds an optional extra self-mobility of the filament beads along
their filament, which lowers the chain's tangential drag (its normal drag hardly): a fluid that
slips along the flagellum (`StokesPreset.axial_slip`). :func:`oseen_tensor` and
:func:`blake_tensor` are the point-force Green's functions the tests average over sphere surfaces.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = [
    "mobility",
    "mobility_times_force",
    "self_mobility_wall",
    "oseen_tensor",
    "blake_tensor",
    "check_inputs",
]


@njit(cache=True, inline="always")
def _pair_block(
    rx: float, ry: float, rz: float, zi: float, zj: float, a: float, wall: bool
) -> tuple[float, float, float, float, float, float, float, float, float]:
    """M_ij for i != j in units of 1 / (8 pi eta a): (xx, xy, xz, yx, yy, yz, zx, zy, zz).

    r = x_i - x_j (lab units); zi, zj heights above the wall. Free RPY (overlapping form for
    r < 2a, Rotne & Prager 1969) plus, if wall, the Swan-Brady (2007) image part.
    """
    inva = 1.0 / a
    rx *= inva
    ry *= inva
    rz *= inva
    r2 = rx * rx + ry * ry + rz * rz
    r = math.sqrt(r2)
    if r >= 2.0:  # Rotne-Prager-Yamakawa, non-overlapping
        invr = 1.0 / r
        c1 = (1.0 + 2.0 / (3.0 * r2)) * invr
        c2 = (1.0 - 2.0 / r2) * invr * invr * invr
    else:  # overlapping beads (Rotne & Prager 1969; Wajnryb et al. 2013)
        c1 = 4.0 / 3.0 * (1.0 - 9.0 * r / 32.0)
        c2 = 4.0 / 3.0 * 3.0 / 32.0 / r if r > 0.0 else 0.0
    mxx = c1 + c2 * rx * rx
    mxy = c2 * rx * ry
    mxz = c2 * rx * rz
    myy = c1 + c2 * ry * ry
    myz = c2 * ry * rz
    mzz = c1 + c2 * rz * rz
    myx = mxy
    mzx = mxz
    mzy = myz
    if wall:
        # Swan & Brady (2007): R = x_i - image of x_j (scaled by a), h_hat = h_j / R_z.
        Rz = (zi + zj) * inva
        h_hat = zj * inva / Rz
        invR = 1.0 / math.sqrt(rx * rx + ry * ry + Rz * Rz)
        ex = rx * invR
        ey = ry * invR
        ez = Rz * invR
        ez2 = ez * ez
        invR3 = invR * invR * invR
        invR5 = invR3 * invR * invR
        hh = h_hat * (1.0 - h_hat)
        a5 = 1.0 - 5.0 * ez2
        f1 = -(3.0 * (1.0 + 2.0 * hh * ez2) * invR + 2.0 * (1.0 - 3.0 * ez2) * invR3
               - 2.0 * a5 * invR5) / 3.0  # fmt: skip
        f2 = -(3.0 * (1.0 - 6.0 * hh * ez2) * invR - 6.0 * a5 * invR3
               + 10.0 * (1.0 - 7.0 * ez2) * invR5) / 3.0  # fmt: skip
        f3 = ez * (3.0 * h_hat * (1.0 - 6.0 * (1.0 - h_hat) * ez2) * invR - 6.0 * a5 * invR3
                   + 10.0 * (2.0 - 7.0 * ez2) * invR5) * 2.0 / 3.0  # fmt: skip
        f4 = ez * (3.0 * h_hat * invR - 10.0 * invR5) * 2.0 / 3.0
        f5 = -(3.0 * h_hat * h_hat * ez2 * invR + 3.0 * ez2 * invR3
               + (2.0 - 15.0 * ez2) * invR5) * 4.0 / 3.0  # fmt: skip
        mxx += f1 + f2 * ex * ex
        mxy += f2 * ex * ey
        mxz += f2 * ex * ez + f3 * ex
        myx += f2 * ey * ex
        myy += f1 + f2 * ey * ey
        myz += f2 * ey * ez + f3 * ey
        mzx += f2 * ez * ex + f4 * ex
        mzy += f2 * ez * ey + f4 * ey
        mzz += f1 + f2 * ez2 + f3 * ez + f4 * ez + f5
    return mxx, mxy, mxz, myx, myy, myz, mzx, mzy, mzz


@njit(cache=True, inline="always")
def _self_block(z: float, a: float, wall: bool) -> tuple[float, float]:
    """(parallel, normal) self-mobility in units 1 / (8 pi eta a) (Swan & Brady 2007)."""
    par = 4.0 / 3.0
    nor = 4.0 / 3.0
    if wall:
        s = a / z
        s3 = s * s * s
        s5 = s3 * s * s
        par -= (9.0 * s - 2.0 * s3 + s5) / 12.0
        nor -= (9.0 * s - 4.0 * s3 + s5) / 6.0
    return par, nor


@njit(cache=True)
def mobility_times_force(
    pos: NDArray, force: NDArray, a: float, eta: float, wall: bool, out: NDArray
) -> None:
    """U = M(pos) F without forming M: out (n, 3) = velocities of beads at pos (n, 3) under
    forces force (n, 3). One pass over the pairs i < j, using M_ji = M_ij^T (M is symmetric)."""
    n = pos.shape[0]
    norm = 1.0 / (8.0 * math.pi * eta * a)
    for i in range(n):
        par, nor = _self_block(pos[i, 2], a, wall)
        out[i, 0] = par * force[i, 0]
        out[i, 1] = par * force[i, 1]
        out[i, 2] = nor * force[i, 2]
    for i in range(n):
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
        fix, fiy, fiz = force[i, 0], force[i, 1], force[i, 2]
        ux = 0.0
        uy = 0.0
        uz = 0.0
        for j in range(i + 1, n):
            m = _pair_block(xi - pos[j, 0], yi - pos[j, 1], zi - pos[j, 2], zi, pos[j, 2], a, wall)
            fx, fy, fz = force[j, 0], force[j, 1], force[j, 2]
            ux += m[0] * fx + m[1] * fy + m[2] * fz
            uy += m[3] * fx + m[4] * fy + m[5] * fz
            uz += m[6] * fx + m[7] * fy + m[8] * fz
            out[j, 0] += m[0] * fix + m[3] * fiy + m[6] * fiz  # M_ji = M_ij^T
            out[j, 1] += m[1] * fix + m[4] * fiy + m[7] * fiz
            out[j, 2] += m[2] * fix + m[5] * fiy + m[8] * fiz
        out[i, 0] += ux
        out[i, 1] += uy
        out[i, 2] += uz
    for i in range(n):
        out[i, 0] *= norm
        out[i, 1] *= norm
        out[i, 2] *= norm


@njit(cache=True)
def _dense(pos: NDArray, a: float, eta: float, wall: bool, out: NDArray) -> None:
    """The dense mobility (3n, 3n) of pos (n, 3), block (i, j) = M_ij."""
    n = pos.shape[0]
    norm = 1.0 / (8.0 * math.pi * eta * a)
    for i in range(n):
        par, nor = _self_block(pos[i, 2], a, wall)
        out[3 * i, 3 * i] = par * norm
        out[3 * i + 1, 3 * i + 1] = par * norm
        out[3 * i + 2, 3 * i + 2] = nor * norm
        for j in range(n):
            if j == i:
                continue
            m = _pair_block(
                pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1], pos[i, 2] - pos[j, 2],
                pos[i, 2], pos[j, 2], a, wall,
            )  # fmt: skip
            for p in range(3):
                for q in range(3):
                    out[3 * i + p, 3 * j + q] = m[3 * p + q] * norm


@njit(cache=True, inline="always")
def _filament_tangent(pos: NDArray, sections: NDArray, s: int, f: int) -> tuple:
    """Unit tangent of filament f at section s: the central difference of its neighbours along
    the filament (one-sided at both ends); sections (N + 1, 4) of bead indices."""
    last = sections.shape[0] - 1
    i0 = sections[max(s - 1, 0), f]
    i1 = sections[min(s + 1, last), f]
    tx = pos[i1, 0] - pos[i0, 0]
    ty = pos[i1, 1] - pos[i0, 1]
    tz = pos[i1, 2] - pos[i0, 2]
    inv = 1.0 / math.sqrt(tx * tx + ty * ty + tz * tz)
    return tx * inv, ty * inv, tz * inv


@njit(cache=True)
def add_axial_slip(
    pos: NDArray, sections: NDArray, mu: float, force: NDArray, out: NDArray
) -> None:
    """out_i += mu (t_i . F_i) t_i for every filament bead i, t_i its filament's unit tangent:
    an extra self-mobility mu along the filament, which lowers the bead chain's tangential drag
    and hardly its normal drag (a fluid that slips along the robot's surface). pos, force, out
    (n, 3); sections (N + 1, 4) bead indices. Positive semi-definite, so M + this stays
    positive definite."""
    for s in range(sections.shape[0]):
        for f in range(sections.shape[1]):
            tx, ty, tz = _filament_tangent(pos, sections, s, f)
            i = sections[s, f]
            c = mu * (tx * force[i, 0] + ty * force[i, 1] + tz * force[i, 2])
            out[i, 0] += c * tx
            out[i, 1] += c * ty
            out[i, 2] += c * tz


def check_axial_slip(axial_slip: float) -> None:
    """axial_slip (the filament beads' extra mobility along their filament, in units of the
    bead's 1 / (6 pi eta a)) must be finite and >= 0: a negative one could make M indefinite."""
    if not (math.isfinite(axial_slip) and axial_slip >= 0):
        raise ValueError(f"axial_slip={axial_slip!r}: must be finite and >= 0 (0: none)")


def axial_slip_matrix(pos: NDArray, sections: NDArray, mu: float) -> NDArray[np.float64]:
    """The dense (3n, 3n) matrix of :func:`add_axial_slip`: blocks mu t_i t_i^T on the diagonal."""
    x = np.ascontiguousarray(pos, dtype=np.float64)
    out = np.zeros((3 * x.shape[0], 3 * x.shape[0]))
    unit = np.zeros_like(x)
    for k in range(3):
        unit[:] = 0.0
        unit[:, k] = 1.0
        col = np.zeros_like(x)
        add_axial_slip(x, np.ascontiguousarray(sections, dtype=np.int64), float(mu), unit, col)
        for i in np.unique(sections):
            out[3 * i : 3 * i + 3, 3 * i + k] = col[i]
    return out


def check_inputs(pos: NDArray, radius: float, eta: float, wall: bool) -> NDArray[np.float64]:
    """Validate (n, 3) positions, radius > 0, eta > 0 and, above a wall, z > radius."""
    x = np.ascontiguousarray(pos, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 3 or x.shape[0] < 1:
        raise ValueError(f"positions: shape (n, 3) with n >= 1 expected, got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("positions: all entries must be finite")
    if not (math.isfinite(radius) and radius > 0):
        raise ValueError(f"radius={radius!r}: must be finite and > 0")
    if not (math.isfinite(eta) and eta > 0):
        raise ValueError(f"eta={eta!r}: must be finite and > 0")
    if wall and x[:, 2].min() <= radius:
        raise ValueError(
            f"positions: lowest bead at z={x[:, 2].min():.6g} <= radius={radius!r}; above the "
            "wall (z = 0) every bead must have z > radius"
        )
    return x


def mobility(
    positions: NDArray, radius: float, eta: float, wall: bool = False
) -> NDArray[np.float64]:
    """Dense RPY (wall=False) or RPY-Blake (wall=True, plane z = 0) mobility, (3N, 3N):
    velocity (3 i + p) per unit force (3 j + q)."""
    x = check_inputs(positions, radius, eta, wall)
    out = np.zeros((3 * x.shape[0], 3 * x.shape[0]))
    _dense(x, float(radius), float(eta), bool(wall), out)
    return out


def self_mobility_wall(height: NDArray | float, radius: float, eta: float) -> NDArray:
    """(parallel, normal) RPY-Blake self-mobility at height h above the wall (Swan & Brady
    2007): mu0 [1 - 9/16 s + 1/8 s^3 - 1/16 s^5], mu0 [1 - 9/8 s + 1/2 s^3 - 1/8 s^5], s = a/h."""
    s = radius / np.asarray(height, dtype=np.float64)
    mu0 = 1.0 / (6.0 * math.pi * eta * radius)
    par = mu0 * (1.0 - 9.0 / 16.0 * s + s**3 / 8.0 - s**5 / 16.0)
    nor = mu0 * (1.0 - 9.0 / 8.0 * s + s**3 / 2.0 - s**5 / 8.0)
    return np.stack([par, nor], axis=-1)


# --------------------------------------------------------------------------------------------------
# Point-force Green's functions (reference for the tests: their sphere averages are M)
# --------------------------------------------------------------------------------------------------


def oseen_tensor(r: NDArray, eta: float) -> NDArray[np.float64]:
    """Oseen tensor (I + e e) / (8 pi eta |r|) for separations r (..., 3) -> (..., 3, 3)."""
    r = np.asarray(r, dtype=np.float64)
    d = np.linalg.norm(r, axis=-1)[..., None, None]
    rr = r[..., :, None] * r[..., None, :]
    return (np.eye(3) / d + rr / d**3) / (8.0 * math.pi * eta)


def blake_tensor(
    x: NDArray, y: NDArray, eta: float, image_only: bool = False
) -> NDArray[np.float64]:
    """Blake's (1971) Green's function above the no-slip plane z = 0: velocity at x (..., 3) per
    unit force at y (..., 3), (..., 3, 3). With r = x - y, R = x - y*, y* = (y1, y2, -h), h = y3:

    8 pi eta G_ij = S_ij(r) - S_ij(R) + 2 h P_jj d/dR_j [h R_i / R^3 - (d_i3 / R + R_i R_3 / R^3)],

    S_ij(r) = d_ij / r + r_i r_j / r^3, P = diag(1, 1, -1) (Blake 1971). image_only drops
    the free Stokeslet S(r)."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    h = y[..., 2][..., None, None]
    R = x - y * np.array([1.0, 1.0, -1.0])
    Rn = np.linalg.norm(R, axis=-1)[..., None, None]
    Ri = R[..., :, None]  # index i
    Rk = R[..., None, :]  # index k (= j after the projection)
    eye = np.eye(3)
    d3i = eye[2][:, None]  # delta_i3 (column)
    d3k = eye[2][None, :]  # delta_3k (row)
    R3 = R[..., 2][..., None, None]
    # d/dR_k of the bracket B_i = h R_i / R^3 - d_i3 / R - R_i R_3 / R^3
    dB = (
        h * (eye / Rn**3 - 3.0 * Ri * Rk / Rn**5)
        + d3i * Rk / Rn**3
        - (eye * R3 + Ri * d3k) / Rn**3
        + 3.0 * Ri * R3 * Rk / Rn**5
    )
    G = -(eye / Rn + Ri * Rk / Rn**3) + 2.0 * h * dB * np.array([1.0, 1.0, -1.0])
    if not image_only:
        r = x - y
        G = G + 8.0 * math.pi * eta * oseen_tensor(r, eta)
    return G / (8.0 * math.pi * eta)
