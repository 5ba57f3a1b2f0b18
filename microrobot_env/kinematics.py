"""Jitted Frenet-Serret kinematics of the swimmer, and one decision interval of the environment.

The swimmer's state is a ``frame`` array of shape (4, 3) whose rows are the position ``r`` and the
Frenet frame ``t, n, b``. Eq. 3 is integrated as the paper does: each substep of
length ``dt`` moves ``r += v t dt`` with the tangent from *before* the rotation, then rotates
``t, n, b`` exactly (Rodrigues) about the Darboux vector ``Omega = v (tau t + kappa b)`` (Eq. 4) by
the angle ``|Omega| dt``. Motility noise (Sec. IV.C) is Euler-Maruyama: the rotation vector of a
substep gains ``v (tau_xi t + kappa_xi b) sqrt(dt)`` with pre-drawn standard normals scaled by
``sigma_kappa, sigma_tau``. The closed-form alternative (:func:`exact_interval`) turns the frame
rigidly about the constant Darboux vector and moves ``r`` along the exact helix.

:func:`decision_step` is the whole physics of one ``env.step``: swim one interval, sense, push the
memory, and compute the observation (Eqs. 13-14), R1 (Eq. 16), R2 (Eq. 17-18) and ``theta_h``.
:func:`batch_decision_step` applies it to many independent swimmers at once (a ``prange`` loop
for large batches).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from microrobot_env.field_kernels import field_direction, field_value

# Indices into the per-step output vector of decision_step.
OUT_C_TRUE, OUT_C_SENSED, OUT_R1, OUT_R2, OUT_THETA_H = 0, 1, 2, 3, 4
OUT_H0, OUT_G0 = 5, 8  # first index of the helix vector h (3) and of the gradient direction (3)
OUT_HELIX = slice(OUT_H0, OUT_H0 + 3)
OUT_GRAD = slice(OUT_G0, OUT_G0 + 3)
N_OUT = 11

# Indices into the normalisation vector ``norm``.
NORM_KBAR, NORM_KC, NORM_KRANGE, NORM_R1, NORM_CBOUND = 0, 1, 2, 3, 4
N_NORM = 5

# Layout of the model vector ``params`` of decision_step (built by pack_params): scalars, then
# the normalisation (5), the field parameters (6, zero-padded) and the gaits (v, kappa, tau)*.
P_DT, P_NSUB, P_EXACT, P_SIGMA_KAPPA, P_SIGMA_TAU, P_FIELD_KIND = 0, 1, 2, 3, 4, 5
P_NORM = 6
P_FIELD = P_NORM + N_NORM
N_FIELD = 6
P_GAITS = P_FIELD + N_FIELD


@njit(cache=True)
def rotate_frame_axis(
    frame: NDArray[np.float64], kx: float, ky: float, kz: float, c: float, s: float
) -> None:
    """Rotate rows 1-3 (``t, n, b``) of ``frame`` (4, 3) about the unit axis ``k`` (Rodrigues).

    ``x' = x cos(th) + (k x x) sin(th) + k (k . x)(1 - cos(th))`` with ``c, s = cos, sin(th)``.
    """
    for row in range(1, 4):
        x, y, z = frame[row, 0], frame[row, 1], frame[row, 2]
        kd = (kx * x + ky * y + kz * z) * (1.0 - c)
        frame[row, 0] = x * c + (ky * z - kz * y) * s + kx * kd
        frame[row, 1] = y * c + (kz * x - kx * z) * s + ky * kd
        frame[row, 2] = z * c + (kx * y - ky * x) * s + kz * kd


@njit(cache=True)
def rotate_frame(frame: NDArray[np.float64], wx: float, wy: float, wz: float) -> None:
    """Rotate rows 1-3 of ``frame`` (4, 3) by the rotation vector ``w``: angle ``|w|``."""
    th = math.sqrt(wx * wx + wy * wy + wz * wz)
    if th == 0.0:
        return
    rotate_frame_axis(frame, wx / th, wy / th, wz / th, math.cos(th), math.sin(th))


@njit(cache=True)
def euler_substeps(
    frame: NDArray[np.float64],
    v: float,
    kappa: float,
    tau: float,
    dt: float,
    n_sub: int,
    noise: NDArray[np.float64],
    sigma_kappa: float,
    sigma_tau: float,
    traj: NDArray[np.float64],
    stride: int,
) -> None:
    """Advance ``frame`` (4, 3) by ``n_sub`` Euler substeps of one gait (Eqs. 3-4).

    ``noise`` is (n_sub, 2) standard normals for ``(kappa_xi, tau_xi)`` or (0, 2) for none.
    ``traj`` (n_sub // stride, 3) receives the position after every ``stride``-th substep
    (pass a (0, 3) array to record nothing).
    """
    noisy = noise.shape[0] > 0
    sq = math.sqrt(dt)
    rec = traj.shape[0]
    # Without noise the angle |Omega| dt is the same every substep: one cos/sin per interval.
    wnorm = math.sqrt(kappa * kappa + tau * tau)
    c0, s0 = math.cos(v * wnorm * dt), math.sin(v * wnorm * dt)
    for s in range(n_sub):
        tx, ty, tz = frame[1, 0], frame[1, 1], frame[1, 2]
        bx, by, bz = frame[3, 0], frame[3, 1], frame[3, 2]
        frame[0, 0] += v * dt * tx
        frame[0, 1] += v * dt * ty
        frame[0, 2] += v * dt * tz
        if noisy:  # Euler-Maruyama increment of the curvature and torsion noise
            at = tau * dt + sigma_tau * noise[s, 1] * sq
            ab = kappa * dt + sigma_kappa * noise[s, 0] * sq
            # rotation vector v (tau t + kappa b) dt + noise  (Eq. 4)
            rotate_frame(
                frame, v * (at * tx + ab * bx), v * (at * ty + ab * by), v * (at * tz + ab * bz)
            )
        elif wnorm > 0.0:
            # axis Omega / |Omega| along tau t + kappa b (Eq. 4), normalised explicitly so that
            # round-off in the frame cannot feed back into a non-unit axis
            kx, ky, kz = tau * tx + kappa * bx, tau * ty + kappa * by, tau * tz + kappa * bz
            kn = math.sqrt(kx * kx + ky * ky + kz * kz)
            rotate_frame_axis(frame, kx / kn, ky / kn, kz / kn, c0, s0)
        if rec > 0 and (s + 1) % stride == 0:
            k = (s + 1) // stride - 1
            if k < rec:
                traj[k, 0], traj[k, 1], traj[k, 2] = frame[0, 0], frame[0, 1], frame[0, 2]


@njit(cache=True)
def exact_interval(
    frame: NDArray[np.float64], v: float, kappa: float, tau: float, T: float
) -> None:
    """Closed-form motion over a time ``T`` at a constant, noise-free gait.

    The frame turns rigidly by ``phi = w T`` about ``k = Omega / w``, ``w = |Omega|``, and
    ``r(T) = r0 + v [t0 sin(phi)/w + (k x t0)(1 - cos(phi))/w + k (k . t0)(T - sin(phi)/w)]``,
    the time integral of the Rodrigues-rotated tangent.
    """
    tx, ty, tz = frame[1, 0], frame[1, 1], frame[1, 2]
    ox = v * (tau * tx + kappa * frame[3, 0])
    oy = v * (tau * ty + kappa * frame[3, 1])
    oz = v * (tau * tz + kappa * frame[3, 2])
    w = math.sqrt(ox * ox + oy * oy + oz * oz)
    if w == 0.0:
        frame[0, 0] += v * T * tx
        frame[0, 1] += v * T * ty
        frame[0, 2] += v * T * tz
        return
    kx, ky, kz = ox / w, oy / w, oz / w
    phi = w * T
    a = math.sin(phi) / w
    bcoef = (1.0 - math.cos(phi)) / w
    kd = (kx * tx + ky * ty + kz * tz) * (T - a)
    frame[0, 0] += v * (tx * a + (ky * tz - kz * ty) * bcoef + kx * kd)
    frame[0, 1] += v * (ty * a + (kz * tx - kx * tz) * bcoef + ky * kd)
    frame[0, 2] += v * (tz * a + (kx * ty - ky * tx) * bcoef + kz * kd)
    rotate_frame(frame, kx * phi, ky * phi, kz * phi)


@njit(cache=True)
def observe(mem: NDArray[np.float64], norm: NDArray[np.float64], obs: NDArray[np.float32]) -> None:
    """Observation (2 N_T,) from the memory (2, N_T), pairs ``(c*, kappa*)`` newest first.

    ``c* = (c - mean(c)) kbar / |k_c|`` (Eq. 13), clipped to the observation box;
    ``kappa* = 2 (kappa - kbar) / |kappa_1 - kappa_2|`` (Eq. 14).
    """
    n = mem.shape[1]
    mean = 0.0
    for i in range(n):
        mean += mem[0, i]
    mean /= n
    scale = norm[NORM_KBAR] / norm[NORM_KC]
    bound = norm[NORM_CBOUND]
    for i in range(n):
        c = (mem[0, i] - mean) * scale
        obs[2 * i] = min(bound, max(-bound, c))
        obs[2 * i + 1] = 2.0 * (mem[1, i] - norm[NORM_KBAR]) / norm[NORM_KRANGE]


@njit(cache=True)
def push_memory(mem: NDArray[np.float64], c: float, kappa: float) -> float:
    """Push ``(c, kappa)`` as the newest entry of ``mem`` (2, N_T); return the dropped ``c``."""
    n = mem.shape[1]
    dropped = mem[0, n - 1]
    for i in range(n - 1, 0, -1):
        mem[0, i] = mem[0, i - 1]
        mem[1, i] = mem[1, i - 1]
    mem[0, 0] = c
    mem[1, 0] = kappa
    return dropped


@njit(cache=True)
def helix_of(
    frame: NDArray[np.float64], kappa: float, tau: float, out: NDArray[np.float64]
) -> None:
    """Helix vector of Eq. 18 on the current frame, written into ``out`` (3,)."""
    th = math.atan2(tau, kappa)
    sgn = 1.0 if th >= 0.0 else -1.0
    st, cb = sgn * math.sin(th), sgn * math.cos(th)
    for j in range(3):
        out[j] = st * frame[1, j] + cb * frame[3, j]


@njit(cache=True)
def sense(
    frame: NDArray[np.float64],
    out: NDArray[np.float64],
    kind: int,
    fp: NDArray[np.float64],
    kappa: float,
    tau: float,
    sensing_error: float,
) -> float:
    """What the swimmer senses and what is known of it at ``frame`` (4, 3) with gait
    ``(kappa, tau)``: writes ``c_true``, ``c_sensed = c + sensing_error``, the helix vector h
    (Eq. 18), the gradient direction, R2 = h . e_grad (Eq. 17) and theta_h into ``out`` (11,);
    returns ``c_sensed``. Shared by the start of an episode and every decision interval."""
    x, y, z = frame[0, 0], frame[0, 1], frame[0, 2]
    c = field_value(kind, fp, x, y, z)
    helix_of(frame, kappa, tau, out[OUT_H0 : OUT_H0 + 3])
    field_direction(kind, fp, x, y, z, out[OUT_G0 : OUT_G0 + 3])
    r2 = 0.0
    for j in range(3):
        r2 += out[OUT_H0 + j] * out[OUT_G0 + j]
    out[OUT_C_TRUE] = c
    out[OUT_C_SENSED] = c + sensing_error
    out[OUT_R2] = r2
    out[OUT_THETA_H] = math.degrees(math.acos(min(1.0, max(-1.0, r2))))
    return c + sensing_error


def pack_params(
    dt: float,
    n_sub: int,
    exact: bool,
    sigma_kappa: float,
    sigma_tau: float,
    field_kind: int,
    field_params: NDArray[np.float64],
    norm: NDArray[np.float64],
    gaits: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The model vector of :func:`decision_step` (layout ``P_*``): one array instead of nine
    arguments, because numba's dispatch cost grows with every argument of a per-step call."""
    field = np.zeros(N_FIELD)
    field[: len(field_params)] = field_params
    head = [dt, n_sub, float(exact), sigma_kappa, sigma_tau, field_kind]
    return np.concatenate([np.array(head, dtype=np.float64), norm, field, gaits.ravel()])


def work_buffer(n_memory: int) -> NDArray[np.float64]:
    """Per-swimmer scratch ``[out (11) | memory (2 N_T)]`` of :func:`decision_step`."""
    return np.zeros(N_OUT + 2 * n_memory)


def split_work(work: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Views ``out`` (..., 11) and ``mem`` (..., 2, N_T) of a work buffer (..., 11 + 2 N_T)."""
    n = (work.shape[-1] - N_OUT) // 2
    return work[..., :N_OUT], work[..., N_OUT:].reshape(*work.shape[:-1], 2, n)


@njit(cache=True)
def decision_step(
    frame: NDArray[np.float64],
    work: NDArray[np.float64],
    obs: NDArray[np.float32],
    params: NDArray[np.float64],
    action: int,
    noise: NDArray[np.float64],
    sensing_error: float,
    traj: NDArray[np.float64],
    stride: int,
) -> None:
    """One decision interval of gait ``action`` for the swimmer ``frame`` (4, 3).

    ``params`` is the model vector of :func:`pack_params`; ``work`` is ``[out | memory]``
    (11 + 2 N_T). Swims ``n_sub`` substeps (or the exact interval), senses
    ``c + sensing_error``, pushes ``(c_sensed, kappa)`` into the memory, writes the observation
    into ``obs`` (2 N_T,) and ``[c_true, c_sensed, R1, R2, theta_h, h(3), e_grad(3)]`` into
    ``out``. R1 = (c_new - c_dropped) / (N_T |k_c| |r_1 - r_2|) (Eq. 16), on sensed values;
    R2 = h . e_grad on the end frame (Eq. 17). ``noise`` (n_sub, 2) or (0, 2); ``traj`` as for
    :func:`euler_substeps`.
    """
    n_mem = (work.shape[0] - N_OUT) // 2
    out = work[:N_OUT]
    mem = work[N_OUT:].reshape(2, n_mem)
    norm = params[P_NORM : P_NORM + N_NORM]
    fp = params[P_FIELD : P_FIELD + N_FIELD]
    kind = int(params[P_FIELD_KIND])
    dt, n_sub = params[P_DT], int(params[P_NSUB])
    g = P_GAITS + 3 * action
    v, kappa, tau = params[g], params[g + 1], params[g + 2]
    if params[P_EXACT] != 0.0:
        exact_interval(frame, v, kappa, tau, dt * n_sub)
    else:
        euler_substeps(
            frame,
            v,
            kappa,
            tau,
            dt,
            n_sub,
            noise,
            params[P_SIGMA_KAPPA],
            params[P_SIGMA_TAU],
            traj,
            stride,
        )
    sensed = sense(frame, out, kind, fp, kappa, tau, sensing_error)
    dropped = push_memory(mem, sensed, kappa)
    observe(mem, norm, obs)
    out[OUT_R1] = (sensed - dropped) / norm[NORM_R1]


@njit(cache=True, parallel=True)
def _batch_parallel(frames, works, obs, params, actions, noise, sensing_errors, traj, stride):
    for i in prange(frames.shape[0]):
        decision_step(
            frames[i],
            works[i],
            obs[i],
            params,
            actions[i],
            noise[i],
            sensing_errors[i],
            traj[i],
            stride,
        )


#: Below this many swimmers the thread start-up of the parallel loop costs more than the per-call
#: dispatch of a Python loop over :func:`decision_step`.
PARALLEL_MIN_SWIMMERS = 256


def batch_decision_step(
    frames: NDArray[np.float64],
    works: NDArray[np.float64],
    obs: NDArray[np.float32],
    params: NDArray[np.float64],
    actions: NDArray[np.int64],
    noise: NDArray[np.float64],
    sensing_errors: NDArray[np.float64],
    traj: NDArray[np.float64],
    stride: int,
) -> None:
    """:func:`decision_step` for m independent swimmers: frames (m, 4, 3), works (m, 11 + 2 N_T),
    obs (m, 2 N_T), actions (m,), noise (m, n_sub, 2) or (m, 0, 2), sensing_errors (m,),
    traj (m, k, 3). Swimmers are independent, so the parallel loop (large batches) and the loop of
    single calls (small ones) give identical results."""
    if frames.shape[0] >= PARALLEL_MIN_SWIMMERS:
        _batch_parallel(frames, works, obs, params, actions, noise, sensing_errors, traj, stride)
        return
    for i in range(frames.shape[0]):
        decision_step(
            frames[i],
            works[i],
            obs[i],
            params,
            int(actions[i]),
            noise[i],
            float(sensing_errors[i]),
            traj[i],
            stride,
        )
