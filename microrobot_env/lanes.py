"""Noise-free Euler intervals of many swimmers at once, vectorised across swimmers (SIMD lanes).

:func:`~microrobot_env.kinematics.euler_substeps` advances one swimmer: every substep depends on
the previous one (a chain of a square root, three divisions and the Rodrigues rotation), so a
loop over swimmers that calls it cannot keep the floating-point units busy. Here the frames of
``LANES`` swimmers are laid out as a structure of arrays (one row per coordinate, one column per
swimmer) and each substep is one loop over the columns, which LLVM turns into AVX2 vector
instructions. The arithmetic is :func:`~microrobot_env.kinematics.euler_substeps`'s, operation for
operation and in the same order (``r += (v dt) t`` with the tangent from before the rotation, then
the rotation about the unit axis ``(tau t + kappa b) / |tau t + kappa b|`` by ``v |(kappa, tau)|
dt``, Eqs. 3-4), so every swimmer ends bit for bit where the one-swimmer kernel puts it (tested).
Sensing, memory, observation and rewards of the interval are then
:func:`~microrobot_env.kinematics.decision_step` itself, called with zero substeps.

The vectorised loop needs ``error_model="numpy"``: numba's default Python error model checks every
division for a zero divisor, which blocks vectorisation. The divisor is ``|tau t + kappa b| > 0``
whenever a gait has ``kappa^2 + tau^2 > 0``, which :func:`lanes_apply` requires; an IEEE division
by a non-zero number gives the same result under both error models.

Only the noise-free Euler integrator has this form: motility noise needs a cosine and a sine per
substep and swimmer (numba would call the scalar libm functions there anyway), and the closed-form
integrator has no substeps. :func:`lanes_apply` says when the lane kernel may be used.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from microrobot_env import kinematics as kin

__all__ = ["LANES", "batch_decision_step_lanes", "lanes_apply"]

#: Swimmers per block (two AVX2 registers of four doubles per coordinate). A compile-time
#: constant, so that the offsets of the rows of a block are known to LLVM.
LANES = 8

# Rows of a lane block (18 rows of LANES columns, flattened): frame r, t, n, b (x, y, z each),
# then per swimmer v dt, kappa, tau, cos, sin and 1 - cos of the substep angle.
_ROW_VDT, _ROW_KAPPA, _ROW_TAU, _ROW_COS, _ROW_SIN, _ROW_OMC = 12, 13, 14, 15, 16, 17
N_ROWS = 18


@njit(cache=True, error_model="numpy")
def euler_lanes(lane: NDArray[np.float64], n_sub: int) -> None:
    """``n_sub`` noise-free Euler substeps of the ``LANES`` swimmers of a block ``lane``
    (18 LANES,), rows as ``_ROW_*``; the arithmetic of :func:`kinematics.euler_substeps`."""
    L = LANES
    for _ in range(n_sub):
        for j in range(L):
            tx, ty, tz = lane[3 * L + j], lane[4 * L + j], lane[5 * L + j]
            nx, ny, nz = lane[6 * L + j], lane[7 * L + j], lane[8 * L + j]
            bx, by, bz = lane[9 * L + j], lane[10 * L + j], lane[11 * L + j]
            vdt, kappa, tau = lane[12 * L + j], lane[13 * L + j], lane[14 * L + j]
            c, s, omc = lane[15 * L + j], lane[16 * L + j], lane[17 * L + j]
            # drift with the tangent from before the rotation (Eq. 3)
            lane[j] += vdt * tx
            lane[L + j] += vdt * ty
            lane[2 * L + j] += vdt * tz
            # unit axis along the Darboux vector tau t + kappa b (Eq. 4)
            kx, ky, kz = tau * tx + kappa * bx, tau * ty + kappa * by, tau * tz + kappa * bz
            kn = math.sqrt(kx * kx + ky * ky + kz * kz)
            kx, ky, kz = kx / kn, ky / kn, kz / kn
            # Rodrigues rotation of t, n, b (kinematics.rotate_frame_axis)
            kd = (kx * tx + ky * ty + kz * tz) * omc
            lane[3 * L + j] = tx * c + (ky * tz - kz * ty) * s + kx * kd
            lane[4 * L + j] = ty * c + (kz * tx - kx * tz) * s + ky * kd
            lane[5 * L + j] = tz * c + (kx * ty - ky * tx) * s + kz * kd
            kd = (kx * nx + ky * ny + kz * nz) * omc
            lane[6 * L + j] = nx * c + (ky * nz - kz * ny) * s + kx * kd
            lane[7 * L + j] = ny * c + (kz * nx - kx * nz) * s + ky * kd
            lane[8 * L + j] = nz * c + (kx * ny - ky * nx) * s + kz * kd
            kd = (kx * bx + ky * by + kz * bz) * omc
            lane[9 * L + j] = bx * c + (ky * bz - kz * by) * s + kx * kd
            lane[10 * L + j] = by * c + (kz * bx - kx * bz) * s + ky * kd
            lane[11 * L + j] = bz * c + (kx * by - ky * bx) * s + kz * kd


@njit(cache=True)
def batch_decision_step_lanes(
    frames: NDArray[np.float64],
    works: NDArray[np.float64],
    obs: NDArray[np.float32],
    params: NDArray[np.float64],
    actions: NDArray[np.int64],
    sensing_errors: NDArray[np.float64],
) -> None:
    """:func:`kinematics.batch_decision_step` without motility noise, ``LANES`` swimmers at a time.

    frames (m, 4, 3), works (m, 11 + 2 N_T), obs (m, 2 N_T), actions (m,), sensing_errors (m,);
    ``params`` the model vector (Euler, no motility noise, every gait with ``kappa^2 + tau^2 > 0``:
    see :func:`lanes_apply`). A last, partial block is padded with copies of its first swimmer.
    """
    L = LANES
    m = frames.shape[0]
    dt, n_sub = params[kin.P_DT], int(params[kin.P_NSUB])
    sense = params.copy()
    sense[kin.P_NSUB] = 0.0  # decision_step with zero substeps: sensing, memory, rewards only
    no_noise = np.zeros((0, 2))
    no_traj = np.zeros((0, 3))
    lane = np.empty(N_ROWS * L)
    for b0 in range(0, m, L):
        nb = min(L, m - b0)
        for j in range(L):
            i = b0 + j if j < nb else b0
            g = kin.P_GAITS + 3 * actions[i]
            v, kappa, tau = params[g], params[g + 1], params[g + 2]
            # the substep angle as euler_substeps computes it
            wnorm = math.sqrt(kappa * kappa + tau * tau)
            c0, s0 = math.cos(v * wnorm * dt), math.sin(v * wnorm * dt)
            for r in range(4):
                for k in range(3):
                    lane[(3 * r + k) * L + j] = frames[i, r, k]
            lane[_ROW_VDT * L + j] = v * dt
            lane[_ROW_KAPPA * L + j] = kappa
            lane[_ROW_TAU * L + j] = tau
            lane[_ROW_COS * L + j] = c0
            lane[_ROW_SIN * L + j] = s0
            lane[_ROW_OMC * L + j] = 1.0 - c0
        euler_lanes(lane, n_sub)
        for j in range(nb):
            i = b0 + j
            for r in range(4):
                for k in range(3):
                    frames[i, r, k] = lane[(3 * r + k) * L + j]
            kin.decision_step(
                frames[i],
                works[i],
                obs[i],
                sense,
                actions[i],
                no_noise,
                sensing_errors[i],
                no_traj,
                1,
            )


def lanes_apply(params: NDArray[np.float64]) -> bool:
    """Whether :func:`batch_decision_step_lanes` reproduces ``kinematics.batch_decision_step`` for
    the model vector ``params``: Euler integrator, no motility noise, no straight-line gait."""
    if params[kin.P_EXACT] != 0.0:
        return False
    if params[kin.P_SIGMA_KAPPA] != 0.0 or params[kin.P_SIGMA_TAU] != 0.0:
        return False
    gaits = params[kin.P_GAITS :].reshape(-1, 3)
    return bool(np.all(gaits[:, 1] ** 2 + gaits[:, 2] ** 2 > 0.0))
