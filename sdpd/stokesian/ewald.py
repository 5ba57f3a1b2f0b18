"""Rotne-Prager-Yamakawa mobility in a periodic box: Ewald summation (Beenakker 1986).

The SDPD runs are periodic, so the robot there feels the flow of its periodic images. This
module sums the RPY tensor over the images of a box ``L_x x L_y x L_z`` by Beenakker's splitting
(C. W. J. Beenakker, J. Chem. Phys. 85, 1581, 1986): the Oseen tensor is split by Hasimoto's
function into a real-space part that decays like ``erfc(xi r)`` and a smooth part summed in
Fourier space, and the Faxen operator ``1 + a^2 / 3 lap`` of the far-field RPY form is applied
to both. With ``mu0 = 1 / (6 pi eta a)``, ``r`` a separation vector, ``e = r / |r|``:

- real space, per image: ``mu0 [A(r) I + B(r) e e]`` (:func:`real_coeffs`, Beenakker's Eq. 5,
  derived here as ``(3a / 4) [(h'' + h'/r) I - (h'' - h'/r) e e]`` with ``h = (1 + a^2/3 lap)
  (r erfc(xi r))``);
- Fourier space: ``mu0 (6 pi a / V) sum_{k != 0} (1 - a^2 k^2 / 3) (1 + k^2 / 4 xi^2 + k^4 /
  8 xi^4) exp(-k^2 / 4 xi^2) / k^2 (I - k k / k^2) cos(k . r)``; the ``k = 0`` term is left out
  (the mean fluid velocity is zero; a net force is balanced by a mean pressure gradient, as in
  Hasimoto 1959 and in the SDPD box, whose total momentum is zero);
- self: ``mu0 (1 - 6 xi a / sqrt(pi) + 40 xi^3 a^3 / (3 sqrt(pi))) I`` plus the other images.

The overlapping-bead branch of the free RPY tensor (``|r| < 2a``, Rotne & Prager 1969) is kept:
for every image closer than ``2a`` the difference between the overlapping form and the far-field
form is added in real space, so the sum is the periodic sum of exactly the free mobility of
:mod:`~sdpd.stokesian.rpy` (positive definite: each Fourier mode carries ``(sin ka / ka)^2 >= 0``).
The result does not depend on the splitting parameter ``xi`` (the tests check 1e-10); for one
sphere in a cube it is Hasimoto's ``mu0 (1 - 2.837297 a / L + 4 pi / 3 (a / L)^3)``.

:func:`periodic_mobility` forms the dense ``3N x 3N`` matrix. For the time loop
:class:`PeriodicTable` tabulates the smooth image part ``Delta M(r) = M_periodic(r) - M_free(r)``
(regular for ``|r_alpha| < L_alpha``) once on a grid by the same Ewald sum (its Fourier part by
FFT), and :func:`periodic_times_force` computes ``U = M F`` matrix-free: the exact free RPY pair
tensor plus ``Delta M`` interpolated (tricubic, Lagrange) at each pair separation; the tests
bound the difference to the dense Ewald matrix.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .rpy import _pair_block, check_inputs
from .rpy import mobility as free_mobility

__all__ = [
    "mobility",
    "check_box",
    "real_coeffs",
    "periodic_mobility",
    "PeriodicTable",
    "periodic_times_force",
    "span_on_circle",
]

_SQPI = math.sqrt(math.pi)
_CUT = 7.0
"""xi r_cut = k_cut / (2 xi): erfc(7) = 4e-23, exp(-49) = 5e-22 (times polynomial factors)."""


def span_on_circle(x: NDArray, length: float) -> tuple[float, float]:
    """(span, start) of the shortest arc of a circle of circumference length that holds all the
    coordinates x (taken modulo length): span = length - largest gap between sorted points."""
    w = np.sort(np.mod(np.asarray(x, dtype=np.float64), length))
    if len(w) == 1:
        return 0.0, float(w[0])
    gaps = np.diff(np.concatenate([w, [w[0] + length]]))
    k = int(np.argmax(gaps))
    return float(length - gaps[k]), float(w[(k + 1) % len(w)])


def check_box(box: Sequence[float], positions: NDArray, radius: float) -> NDArray[np.float64]:
    """Validate box = (L_x, L_y, L_z) for beads of radius at positions (n, 3).

    The beads, taken modulo the box, must fit in it with a bead diameter to spare along every
    axis (span_alpha + 2 a < L_alpha, span from :func:`span_on_circle`), so that no bead overlaps
    a periodic image of another or of itself. Returns the box as an array."""
    b = np.asarray(box, dtype=np.float64)
    if b.shape != (3,) or not np.all(np.isfinite(b)) or b.min() <= 0:
        raise ValueError(f"box={tuple(box)!r}: three finite lengths > 0 expected (L_x, L_y, L_z)")
    for k, name in enumerate("xyz"):
        span, _ = span_on_circle(positions[:, k], b[k])
        if span + 2.0 * radius >= b[k]:
            raise ValueError(
                f"box={tuple(float(v) for v in b)!r} is too small for the robot: along {name} "
                f"its beads span {span:.4g} (+ 2 radius = {span + 2 * radius:.4g}) >= "
                f"L_{name} = {b[k]:.4g}; the robot would overlap its periodic images. Use a "
                "larger box."
            )
    return b


@njit(cache=True, inline="always")
def real_coeffs(r: float, xi: float, a: float) -> tuple[float, float]:
    """Beenakker's real-space tensor mu0 [A I + B e e] at distance r > 0: (A, B)."""
    x2 = xi * xi
    r2 = r * r
    ec = math.erfc(xi * r)
    g = math.exp(-x2 * r2) * xi / _SQPI
    a3 = a * a * a
    A = (ec * (0.75 * a / r + 0.5 * a3 / (r2 * r))
         + g * (4.0 * a3 * x2 * x2 * x2 * r2 * r2 - 20.0 * a3 * x2 * x2 * r2 + 14.0 * a3 * x2
                + a3 / r2 + 3.0 * a * x2 * r2 - 4.5 * a))  # fmt: skip
    B = (ec * (0.75 * a / r - 1.5 * a3 / (r2 * r))
         + g * (-4.0 * a3 * x2 * x2 * x2 * r2 * r2 + 16.0 * a3 * x2 * x2 * r2 - 2.0 * a3 * x2
                - 3.0 * a3 / r2 - 3.0 * a * x2 * r2 + 1.5 * a))  # fmt: skip
    return A, B


@njit(cache=True, inline="always")
def _far_coeffs(r: float, a: float) -> tuple[float, float]:
    """Far-field RPY mu0 (3a / 4r) [(1 + 2a^2 / 3r^2) I + (1 - 2a^2 / r^2) e e]: (A, B)."""
    q = a * a / (r * r)
    return 0.75 * a / r * (1.0 + 2.0 / 3.0 * q), 0.75 * a / r * (1.0 - 2.0 * q)


@njit(cache=True, inline="always")
def _overlap_coeffs(r: float, a: float) -> tuple[float, float]:
    """Overlapping RPY mu0 [(1 - 9r / 32a) I + (3r / 32a) e e]: (A, B)."""
    return 1.0 - 9.0 * r / (32.0 * a), 3.0 * r / (32.0 * a)


def _self_constant(xi: float, a: float) -> float:
    return 1.0 - 6.0 * xi * a / _SQPI + 40.0 / 3.0 * (xi * a) ** 3 / _SQPI


@njit(cache=True)
def _real_sum(
    r0: NDArray, box: NDArray, xi: float, a: float, rcut: float, skip_zero: bool, out: NDArray
) -> None:
    """out (3, 3) += sum over images n of the real-space tensor at r0 + n L (mu0 units), with the
    overlap correction for images closer than 2a; skip_zero drops n = 0 (the self term)."""
    # start from the nearest image (the sum runs over all of them)
    x0 = r0[0] - box[0] * round(r0[0] / box[0])
    y0 = r0[1] - box[1] * round(r0[1] / box[1])
    z0 = r0[2] - box[2] * round(r0[2] / box[2])
    nx = int(math.ceil(rcut / box[0])) + 1
    ny = int(math.ceil(rcut / box[1])) + 1
    nz = int(math.ceil(rcut / box[2])) + 1
    for i in range(-nx, nx + 1):
        for j in range(-ny, ny + 1):
            for k in range(-nz, nz + 1):
                if skip_zero and i == 0 and j == 0 and k == 0:
                    continue
                rx = x0 + i * box[0]
                ry = y0 + j * box[1]
                rz = z0 + k * box[2]
                d = math.sqrt(rx * rx + ry * ry + rz * rz)
                if d >= rcut:
                    continue
                if d < 1e-9 * a:  # coincident beads: the limit of real + overlap - far
                    c = 1.0 - 6.0 * xi * a / _SQPI + 40.0 / 3.0 * (xi * a) ** 3 / _SQPI
                    for p in range(3):
                        out[p, p] += c
                    continue
                A, B = real_coeffs(d, xi, a)
                if d < 2.0 * a:
                    A1, B1 = _overlap_coeffs(d, a)
                    A2, B2 = _far_coeffs(d, a)
                    A += A1 - A2
                    B += B1 - B2
                e = (rx / d, ry / d, rz / d)
                for p in range(3):
                    out[p, p] += A
                    for q in range(3):
                        out[p, q] += B * e[p] * e[q]


@njit(cache=True)
def _real_dense(x: NDArray, box: NDArray, xi: float, a: float, rcut: float, out: NDArray) -> None:
    """The real-space sums of every pair into out (n, 3, n, 3) (mu0 units, no self constant)."""
    n = x.shape[0]
    blk = np.zeros((3, 3))
    for i in range(n):
        for j in range(i, n):
            blk[:] = 0.0
            _real_sum(x[i] - x[j], box, xi, a, rcut, i == j, blk)
            for p in range(3):
                for q in range(3):
                    out[i, p, j, q] = blk[p, q]
                    out[j, q, i, p] = blk[p, q]


def _kvectors(box: NDArray, kcut: float) -> NDArray[np.float64]:
    """Wave vectors 2 pi m / L with 0 < |k| < kcut, one of each pair +-k."""
    m = [np.arange(-int(kcut * L / (2 * math.pi)) - 1, int(kcut * L / (2 * math.pi)) + 2)
         for L in box]  # fmt: skip
    g = np.stack(np.meshgrid(*m, indexing="ij"), axis=-1).reshape(-1, 3)
    half = (g[:, 0] > 0) | ((g[:, 0] == 0) & (g[:, 1] > 0))
    half |= (g[:, 0] == 0) & (g[:, 1] == 0) & (g[:, 2] > 0)
    k = g[half] * (2 * math.pi / box)
    return k[np.linalg.norm(k, axis=1) < kcut]


def _fourier_weight(k2: NDArray, xi: float, a: float, volume: float) -> NDArray:
    """Scalar Fourier coefficient (mu0 units) of Beenakker's smooth part at |k|^2 = k2."""
    y = k2 / (4.0 * xi * xi)
    return (6.0 * math.pi * a / volume * (1.0 - a * a * k2 / 3.0)
            * (1.0 + y + 2.0 * y * y) * np.exp(-y) / k2)  # fmt: skip


def default_xi(box: NDArray) -> float:
    """Splitting parameter: 2.5 sqrt(pi) / V^(1/3) (a real-space cut of ~1.6 box lengths)."""
    return 2.5 * _SQPI / float(np.prod(box)) ** (1.0 / 3.0)


def _check_xi(xi: float | None, b: NDArray) -> float:
    if xi is None:
        return default_xi(b)
    if not (math.isfinite(xi) and xi > 0):
        raise ValueError(f"xi={xi!r}: the Ewald splitting parameter must be finite and > 0")
    return float(xi)


def periodic_mobility(
    positions: NDArray,
    radius: float,
    eta: float,
    box: Sequence[float],
    xi: float | None = None,
) -> NDArray[np.float64]:
    """Dense periodic RPY mobility (3N, 3N) of beads at positions (n, 3) in box (module
    docstring); xi the Ewald splitting parameter (default :func:`default_xi`)."""
    x = check_inputs(positions, radius, eta, False)
    b = check_box(box, x, radius)
    xi = _check_xi(xi, b)
    a = float(radius)
    n = x.shape[0]
    rcut = _CUT / xi
    out = np.zeros((n, 3, n, 3))
    _real_dense(x, b, xi, a, rcut, out)
    for i in range(n):
        out[i, :, i, :] += _self_constant(xi, a) * np.eye(3)
    k = _kvectors(b, 2.0 * _CUT * xi)
    k2 = np.einsum("ij,ij->i", k, k)
    w = 2.0 * _fourier_weight(k2, xi, a, float(np.prod(b)))  # +-k pairs
    phase = x @ k.T
    c, s = np.cos(phase), np.sin(phase)
    for p in range(3):
        for q in range(p, 3):
            wpq = w * ((1.0 if p == q else 0.0) - k[:, p] * k[:, q] / k2)
            m = (c * wpq) @ c.T + (s * wpq) @ s.T
            out[:, p, :, q] += m
            if q != p:
                out[:, q, :, p] += m
    return out.reshape(3 * n, 3 * n) / (6.0 * math.pi * eta * a)


def mobility(
    positions: NDArray,
    radius: float,
    eta: float,
    wall: bool = False,
    box: Sequence[float] | None = None,
    xi: float | None = None,
) -> NDArray[np.float64]:
    """Dense RPY mobility (3N, 3N) of beads at positions (n, 3): in free space (default), above
    the no-slip plane z = 0 (wall=True, RPY-Blake; :func:`sdpd.stokesian.rpy.mobility`) or in
    the periodic box box = (L_x, L_y, L_z) (Ewald sum, :func:`periodic_mobility`; xi its
    splitting parameter). A box too small for the beads is a ValueError naming the box."""
    if box is None:
        return free_mobility(positions, radius, eta, wall)
    if wall:
        raise ValueError(f"box={tuple(box)!r} with wall=True: a periodic box above a wall is "
                         "not implemented; use one of them")  # fmt: skip
    return periodic_mobility(positions, radius, eta, box, xi)


# --------------------------------------------------------------------------------------------------
# Tabulated image part for the time loop
# --------------------------------------------------------------------------------------------------


@njit(cache=True)
def _table_real(
    nodes: NDArray, box: NDArray, xi: float, a: float, rcut: float, out: NDArray
) -> None:
    """out[m] (6,) = sum_n real(r + n L) - M_free(r) at nodes[m] (mu0 units): the real-space
    part of Delta M (at r = 0: the other images less the n = 0 image's smooth part)."""
    blk = np.zeros((3, 3))
    for m in range(nodes.shape[0]):
        blk[:] = 0.0
        rx, ry, rz = nodes[m, 0], nodes[m, 1], nodes[m, 2]
        d = math.sqrt(rx * rx + ry * ry + rz * rz)
        if d < 1e-9 * a:  # the self term: other images, less the n = 0 image's smooth part
            _real_sum(nodes[m], box, xi, a, rcut, True, blk)
            s0 = 6.0 * xi * a / _SQPI * (1.0 - 20.0 / 9.0 * (xi * a) ** 2)
            for p in range(3):
                blk[p, p] -= s0
        else:  # all images (overlap form included), less the free pair tensor at r itself
            _real_sum(nodes[m], box, xi, a, rcut, False, blk)
            A1, B1 = _overlap_coeffs(d, a) if d < 2.0 * a else _far_coeffs(d, a)
            e = (rx / d, ry / d, rz / d)
            for p in range(3):
                blk[p, p] -= A1
                for q in range(3):
                    blk[p, q] -= B1 * e[p] * e[q]
        out[m, 0] = blk[0, 0]
        out[m, 1] = blk[0, 1]
        out[m, 2] = blk[0, 2]
        out[m, 3] = blk[1, 1]
        out[m, 4] = blk[1, 2]
        out[m, 5] = blk[2, 2]


class PeriodicTable:
    """Delta M(r) = M_periodic(r) - M_free(r) of a pair at separation r, on a grid.

    Nodes ``r = (i h_x, j h_y, k h_z)`` with ``h = L / N`` (N per axis, at least L / spacing),
    ``0 <= r_x <= reach_x`` (``Delta M(-r) = Delta M(r)``), ``|r_y| <= reach_y``, ``|r_z| <=
    reach_z`` plus the interpolation stencil; ``reach = min(L - 2a, reach)``. ``values`` (nx,
    ny, nz, 6) in units of ``1 / (8 pi eta a)`` (the free kernel's), components xx, xy, xz, yy,
    yz, zz. The Fourier part is one inverse FFT on a periodic grid ``m`` times finer than the
    table's (m so that it resolves the Fourier cut-off), the real-space part a direct sum per
    node. order: 1 trilinear (the time loop's), 3 tricubic interpolation."""

    def __init__(
        self,
        box: Sequence[float],
        radius: float,
        spacing: float = 0.25,
        xi: float | None = None,
        order: int = 3,
        reach: float | None = None,
    ) -> None:
        if order not in (1, 3):
            raise ValueError(f"order={order!r}: 1 (trilinear) or 3 (tricubic)")
        self.order = order
        b = np.asarray(box, dtype=np.float64)
        if b.shape != (3,) or not np.all(np.isfinite(b)) or b.min() <= 2.0 * radius:
            raise ValueError(f"box={tuple(box)!r}: three lengths > 2 radius = {2 * radius:g}")
        if not (math.isfinite(spacing) and spacing > 0):
            raise ValueError(f"spacing={spacing!r}: the table's grid spacing must be > 0")
        a = float(radius)
        self.box, self.radius = b, a
        n_tab = np.ceil(b / spacing).astype(int)
        self.h = b / n_tab
        # real-space cut-off at most half the shortest box length (few images per node)
        xi = _check_xi(xi, b) if xi is not None else 2.0 * _CUT / float(b.min())
        self.xi = xi
        kcut = 2.0 * _CUT * xi
        m = np.maximum(1, np.ceil((np.ceil(kcut * b / math.pi) + 2) / n_tab)).astype(int)
        n = n_tab * m
        # Fourier part on the periodic grid: sum_k w(k) (I - kk/k^2) e^{i k.r}
        freq = [np.fft.fftfreq(int(nk), d=1.0 / int(nk)) for nk in n]
        kx, ky, kz = np.meshgrid(*(2 * math.pi * f / L for f, L in zip(freq, b, strict=True)),
                                 indexing="ij", sparse=True)  # fmt: skip
        k2 = kx * kx + ky * ky + kz * kz
        k2[0, 0, 0] = 1.0
        w = _fourier_weight(k2, xi, a, float(np.prod(b)))
        w[0, 0, 0] = 0.0
        w[k2 >= kcut * kcut] = 0.0
        comps = ((kx, kx), (kx, ky), (kx, kz), (ky, ky), (ky, kz), (kz, kz))
        # table nodes (with a 2-node margin for the cubic stencil)
        limit = b - 2.0 * a
        self.reach = limit if reach is None else np.minimum(limit, float(reach))
        hi = np.ceil(self.reach / self.h).astype(int) + 2
        self.lo = np.array([-2, -hi[1], -hi[2]])
        idx = [np.arange(lo, h + 1) for lo, h in zip(self.lo, hi, strict=True)]
        gi = np.stack(np.meshgrid(*idx, indexing="ij"), axis=-1)
        shape = gi.shape[:3]
        nodes = (gi * self.h).reshape(-1, 3)
        tab = np.empty((nodes.shape[0], 6))
        _table_real(nodes, b, xi, a, _CUT / xi, tab)
        per = (gi.reshape(-1, 3) * m) % n
        for c, (u, v) in enumerate(comps):
            diag = 1.0 if u is v else 0.0
            four = np.fft.ifftn(w * (diag - u * v / k2)).real * float(np.prod(n))
            tab[:, c] += four[per[:, 0], per[:, 1], per[:, 2]]
        self.values = np.ascontiguousarray((tab * (4.0 / 3.0)).reshape(shape + (6,)))
        i0 = -self.lo
        self.self_block = self.values[i0[0], i0[1], i0[2]].copy()
        self.flat = self.values.reshape(-1)
        self.geometry = np.concatenate([self.lo, shape]).astype(np.float64)
        """(lo_x, lo_y, lo_z, n_x, n_y, n_z): first node index and node counts."""

    def covers(self, pos: NDArray) -> bool:
        """Whether every pair separation of pos (n, 3) lies in the table."""
        ext = pos.max(axis=0) - pos.min(axis=0)
        return bool(np.all(ext <= self.reach))


@njit(cache=True, inline="always")
def _cubic_weights(t: float) -> tuple[float, float, float, float]:
    """Lagrange weights of the nodes -1, 0, 1, 2 at 0 <= t < 1."""
    return (-t * (t - 1.0) * (t - 2.0) / 6.0, (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0,
            -(t + 1.0) * t * (t - 2.0) / 2.0, (t + 1.0) * t * (t - 1.0) / 6.0)  # fmt: skip


@njit(cache=True, inline="always")
def _interp(
    tab: NDArray, lo: NDArray, h: NDArray, rx: float, ry: float, rz: float
) -> tuple[float, float, float, float, float, float]:
    """Delta M at r (six components) by tricubic Lagrange interpolation of the flat table
    tab (nx * ny * nz * 6,) of shape lo[3:] (nx, ny, nz)."""
    if rx < 0.0:
        rx, ry, rz = -rx, -ry, -rz
    fx = rx / h[0] - lo[0]
    fy = ry / h[1] - lo[1]
    fz = rz / h[2] - lo[2]
    ix = int(fx)
    iy = int(fy)
    iz = int(fz)
    wx = _cubic_weights(fx - ix)
    wy = _cubic_weights(fy - iy)
    wz0, wz1, wz2, wz3 = _cubic_weights(fz - iz)
    sy = int(lo[5]) * 6
    sx = int(lo[4]) * sy
    c0 = 0.0
    c1 = 0.0
    c2 = 0.0
    c3 = 0.0
    c4 = 0.0
    c5 = 0.0
    for p in range(4):
        for q in range(4):
            b = (ix - 1 + p) * sx + (iy - 1 + q) * sy + (iz - 1) * 6
            w = wx[p] * wy[q]
            v0 = wz0 * tab[b] + wz1 * tab[b + 6] + wz2 * tab[b + 12] + wz3 * tab[b + 18]
            v1 = wz0 * tab[b + 1] + wz1 * tab[b + 7] + wz2 * tab[b + 13] + wz3 * tab[b + 19]
            v2 = wz0 * tab[b + 2] + wz1 * tab[b + 8] + wz2 * tab[b + 14] + wz3 * tab[b + 20]
            v3 = wz0 * tab[b + 3] + wz1 * tab[b + 9] + wz2 * tab[b + 15] + wz3 * tab[b + 21]
            v4 = wz0 * tab[b + 4] + wz1 * tab[b + 10] + wz2 * tab[b + 16] + wz3 * tab[b + 22]
            v5 = wz0 * tab[b + 5] + wz1 * tab[b + 11] + wz2 * tab[b + 17] + wz3 * tab[b + 23]
            c0 += w * v0
            c1 += w * v1
            c2 += w * v2
            c3 += w * v3
            c4 += w * v4
            c5 += w * v5
    return c0, c1, c2, c3, c4, c5


@njit(cache=True, inline="always")
def _interp_linear(
    tab: NDArray, lo: NDArray, h: NDArray, rx: float, ry: float, rz: float
) -> tuple[float, float, float, float, float, float]:
    """Delta M at r (six components) by trilinear interpolation of the flat table."""
    if rx < 0.0:
        rx, ry, rz = -rx, -ry, -rz
    fx = rx / h[0] - lo[0]
    fy = ry / h[1] - lo[1]
    fz = rz / h[2] - lo[2]
    ix = int(fx)
    iy = int(fy)
    iz = int(fz)
    tx = fx - ix
    ty = fy - iy
    tz = fz - iz
    sy = int(lo[5]) * 6
    sx = int(lo[4]) * sy
    c0 = 0.0
    c1 = 0.0
    c2 = 0.0
    c3 = 0.0
    c4 = 0.0
    c5 = 0.0
    for p in range(2):
        for q in range(2):
            b = (ix + p) * sx + (iy + q) * sy + iz * 6
            w = (tx if p else 1.0 - tx) * (ty if q else 1.0 - ty)
            w0 = w * (1.0 - tz)
            w1 = w * tz
            c0 += w0 * tab[b] + w1 * tab[b + 6]
            c1 += w0 * tab[b + 1] + w1 * tab[b + 7]
            c2 += w0 * tab[b + 2] + w1 * tab[b + 8]
            c3 += w0 * tab[b + 3] + w1 * tab[b + 9]
            c4 += w0 * tab[b + 4] + w1 * tab[b + 10]
            c5 += w0 * tab[b + 5] + w1 * tab[b + 11]
    return c0, c1, c2, c3, c4, c5


@njit(cache=True)
def _periodic_product(
    pos: NDArray, force: NDArray, a: float, eta: float, tab: NDArray, lo: NDArray, h: NDArray,
    self_blk: NDArray, cubic: bool, out: NDArray,
) -> None:  # fmt: skip
    n = pos.shape[0]
    norm = 1.0 / (8.0 * math.pi * eta * a)
    s0 = 4.0 / 3.0
    for i in range(n):
        fx, fy, fz = force[i, 0], force[i, 1], force[i, 2]
        out[i, 0] = (s0 + self_blk[0]) * fx + self_blk[1] * fy + self_blk[2] * fz
        out[i, 1] = self_blk[1] * fx + (s0 + self_blk[3]) * fy + self_blk[4] * fz
        out[i, 2] = self_blk[2] * fx + self_blk[4] * fy + (s0 + self_blk[5]) * fz
    for i in range(n):
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
        fix, fiy, fiz = force[i, 0], force[i, 1], force[i, 2]
        ux = 0.0
        uy = 0.0
        uz = 0.0
        for j in range(i + 1, n):
            rx, ry, rz = xi - pos[j, 0], yi - pos[j, 1], zi - pos[j, 2]
            m = _pair_block(rx, ry, rz, 0.0, 0.0, a, False)
            if cubic:
                d = _interp(tab, lo, h, rx, ry, rz)
            else:
                d = _interp_linear(tab, lo, h, rx, ry, rz)
            mxx = m[0] + d[0]
            mxy = m[1] + d[1]
            mxz = m[2] + d[2]
            myy = m[4] + d[3]
            myz = m[5] + d[4]
            mzz = m[8] + d[5]
            fx, fy, fz = force[j, 0], force[j, 1], force[j, 2]
            ux += mxx * fx + mxy * fy + mxz * fz
            uy += mxy * fx + myy * fy + myz * fz
            uz += mxz * fx + myz * fy + mzz * fz
            out[j, 0] += mxx * fix + mxy * fiy + mxz * fiz
            out[j, 1] += mxy * fix + myy * fiy + myz * fiz
            out[j, 2] += mxz * fix + myz * fiy + mzz * fiz
        out[i, 0] += ux
        out[i, 1] += uy
        out[i, 2] += uz
    for i in range(n):
        out[i, 0] *= norm
        out[i, 1] *= norm
        out[i, 2] *= norm


def periodic_times_force(
    pos: NDArray, force: NDArray, eta: float, table: PeriodicTable, out: NDArray
) -> None:
    """U = M F for the periodic box of table, without forming M: out (n, 3). The pair
    separations of pos must lie in the table (``table.covers(pos)``; not checked here)."""
    _periodic_product(pos, force, table.radius, eta, table.flat, table.geometry, table.h,
                      table.self_block, table.order == 3, out)  # fmt: skip
