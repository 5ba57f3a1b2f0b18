"""From a swimming run to a gait: the beat-averaged speed, curvature and torsion of the trajectory.

A swimmer whose shape is periodic with period ``T`` moves, over each beat, by one and the same rigid
screw ``G`` in the lab frame (``B(t + T) = G B(t)`` for its pose ``B``). So the centre of mass
sampled once per beat (stroboscopically) lies exactly on a helix, whatever the wobble inside a beat.
Two estimators of that helix are implemented:

- **body frame** (few beats): the body's rotation ``dR`` and the centre-of-mass displacement ``dr``
  over one beat, written in the body frame at the start of the beat, give the beat-averaged
  translational and angular velocity ``(U, W)`` through the SE(3) exponential (``dR = exp(T [W]x)``,
  ``dr = T V(T W) U``). A point moving with a constant body-frame twist draws a helix with ``v =
  |U|``, ``kappa = |W x U| / |U|^2``, ``tau = (W . U) / |U|^2``: ``W`` is the Darboux vector ``v
  (tau t + kappa b)`` of the trajectory (the environment's convention: ``tau > 0`` is a
  right-handed helix). One value per beat: a time series with a mean and a standard error.
- **trajectory fit** (longer runs, positions only): the screw that maps each stroboscopic point onto
  the next, fitted by least squares (Kabsch), gives the rotation per beat ``phi`` about the axis
  ``a``, the advance ``d`` along it and the radius ``rho`` of the points; then ``v = sqrt((rho
  phi)^2 + d^2) / T``, ``kappa = rho phi^2 / ((rho phi)^2 + d^2)``, ``tau = phi d / ((rho phi)^2 +
  d^2)``. Averaging over several stroboscopic phases removes the first-order effect of the in-beat
  wobble on the radius.

All functions take arrays: times (n,), positions (n, 3), rotations (n, 3, 3) whose columns are the
body axes in the lab frame.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "GaitEstimate",
    "helix_from_twist",
    "helix_geometry",
    "synthetic_helix",
    "rotvec",
    "rotation_from_rotvec",
    "kabsch",
    "body_rotations",
    "heading",
    "held_thrust",
    "twist_per_beat",
    "beat_series",
    "sliding_series",
    "trajectory_helix",
    "mean_sem",
    "estimate_gait",
    "beat_mean_shape",
    "BeatWaveform",
    "beat_waveform",
    "beat_windows",
]


@dataclass(frozen=True)
class GaitEstimate:
    """Beat-averaged helix of a run: values and standard errors (same units as the input)."""

    v: float
    """Speed along the beat-averaged trajectory [length / time]."""
    kappa: float
    """Curvature [1 / length]."""
    tau: float
    """Torsion, > 0 right-handed [1 / length]."""
    v_err: float
    kappa_err: float
    tau_err: float
    n_beats: int
    """Number of beats the mean and standard error are taken over."""

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def helix_from_twist(U: NDArray, W: NDArray) -> tuple[float, float, float]:
    """(v, kappa, tau) of the helix drawn by a point of body-frame velocity U, angular velocity W.

    v = |U|, kappa = |W x U| / |U|^2, tau = (W . U) / |U|^2 (W is the Darboux vector).
    """
    U = np.asarray(U, dtype=np.float64)
    W = np.asarray(W, dtype=np.float64)
    u2 = float(U @ U)
    if u2 == 0.0:
        raise ValueError("helix_from_twist: U = 0, the point does not move; no helix")
    return math.sqrt(u2), float(np.linalg.norm(np.cross(W, U))) / u2, float(W @ U) / u2


def helix_geometry(v: float, kappa: float, tau: float) -> dict[str, float]:
    """Radius kappa/(kappa^2+tau^2), pitch 2 pi tau/(kappa^2+tau^2), angular frequency
    v sqrt(kappa^2+tau^2) and axial speed v tau / sqrt(kappa^2+tau^2) of a constant-gait helix."""
    s2 = kappa * kappa + tau * tau
    return {
        "radius": kappa / s2,
        "pitch": 2.0 * math.pi * tau / s2,
        "angular_frequency": v * math.sqrt(s2),
        "axial_speed": v * tau / math.sqrt(s2),
    }


def synthetic_helix(
    t: NDArray,
    v: float,
    kappa: float,
    tau: float,
    r0: NDArray | None = None,
    R0: NDArray | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact positions (n, 3) and Frenet frames (n, 3, 3) (columns t, n, b) of the curve with
    constant (v, kappa, tau) starting at r0 with frame R0 (default identity): the body rotates
    with the Darboux vector v (tau t + kappa b) and its origin moves with velocity v t."""
    t = np.asarray(t, dtype=np.float64)
    r0 = np.zeros(3) if r0 is None else np.asarray(r0, dtype=np.float64)
    R0 = np.eye(3) if R0 is None else np.asarray(R0, dtype=np.float64)
    U = np.array([v, 0.0, 0.0])
    W = v * np.array([tau, 0.0, kappa])
    pos = np.empty((len(t), 3))
    rot = np.empty((len(t), 3, 3))
    for k, s in enumerate(t):
        phi = W * s
        rot[k] = R0 @ rotation_from_rotvec(phi)
        pos[k] = r0 + R0 @ (_v_matrix(phi) @ U) * s
    return pos, rot


def _skew(w: NDArray) -> NDArray[np.float64]:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rotation_from_rotvec(phi: NDArray) -> NDArray[np.float64]:
    """exp([phi]x), Rodrigues' formula."""
    phi = np.asarray(phi, dtype=np.float64)
    th = float(np.linalg.norm(phi))
    K = _skew(phi)
    if th < 1e-12:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + math.sin(th) / th * K + (1.0 - math.cos(th)) / th**2 * K @ K


def rotvec(R: NDArray) -> NDArray[np.float64]:
    """log of a rotation matrix as a rotation vector (angle in [0, pi))."""
    R = np.asarray(R, dtype=np.float64)
    c = min(1.0, max(-1.0, 0.5 * (np.trace(R) - 1.0)))
    th = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-8:
        return 0.5 * w
    if math.pi - th < 1e-6:
        raise ValueError("rotvec: rotation by ~pi per beat; sample more often than once per beat")
    return th / (2.0 * math.sin(th)) * w


def _v_matrix(phi: NDArray) -> NDArray[np.float64]:
    """V(phi) = I + (1 - cos th)/th^2 K + (th - sin th)/th^3 K^2: (1/T) int_0^T exp(s K/T) ds."""
    th = float(np.linalg.norm(phi))
    K = _skew(phi)
    if th < 1e-6:
        return np.eye(3) + 0.5 * K + K @ K / 6.0
    return np.eye(3) + (1.0 - math.cos(th)) / th**2 * K + (th - math.sin(th)) / th**3 * K @ K


def kabsch(A: NDArray, B: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Least-squares rotation R and translation c with B ~ A R^T + c (rows are points), (m, 3)."""
    A = np.asarray(A, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    ca, cb = A.mean(axis=0), B.mean(axis=0)
    H = (A - ca).T @ (B - cb)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    D = np.diag([1.0, 1.0, d if d != 0 else 1.0])
    R = Vt.T @ D @ U.T
    return R, cb - R @ ca


def body_rotations(reference: NDArray, frames: NDArray) -> NDArray[np.float64]:
    """Rotation (n, 3, 3) of a quasi-rigid particle group in each snapshot frames (n, m, 3)
    relative to its reference positions (m, 3), by Kabsch."""
    frames = np.asarray(frames, dtype=np.float64)
    return np.stack([kabsch(reference, f)[0] for f in frames])


def _strobe_indices(times: NDArray, t_start: float, period: float) -> NDArray[np.int64]:
    """Indices of the samples nearest to t_start + n T that lie within 1e-6 T of it."""
    times = np.asarray(times, dtype=np.float64)
    n_max = int(math.floor((times[-1] - t_start) / period + 1e-9))
    idx = []
    for n in range(n_max + 1):
        target = t_start + n * period
        k = int(np.argmin(np.abs(times - target)))
        if abs(times[k] - target) <= 1e-6 * period + 1e-12:
            idx.append(k)
        else:
            raise ValueError(
                f"no sample at t={target:.6g} (period {period:.6g}): record the trajectory at a "
                "whole number of samples per beat"
            )
    return np.asarray(idx, dtype=np.int64)


def twist_per_beat(
    R0: NDArray, R1: NDArray, dr: NDArray, period: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Beat-averaged body-frame (U, W) from the rotations at the start and end of a beat and the
    lab-frame displacement dr of the reference point over it (SE(3) logarithm)."""
    dR = R0.T @ R1
    phi = rotvec(dR)
    dr_b = R0.T @ np.asarray(dr, dtype=np.float64)
    U = np.linalg.solve(_v_matrix(phi), dr_b) / period
    return U, phi / period


def beat_series(
    times: NDArray, com: NDArray, rot: NDArray, period: float, t_start: float = 0.0
) -> dict[str, NDArray[np.float64]]:
    """Per-beat (t_mid, v, kappa, tau) from the body-frame twist of each beat after t_start."""
    idx = _strobe_indices(times, t_start, period)
    U, W = beat_twists(times, com, rot, period, t_start)
    helix = np.array([helix_from_twist(u, w) for u, w in zip(U, W, strict=True)]).reshape(-1, 3)
    t = np.asarray(times, dtype=np.float64)
    return {
        "t": 0.5 * (t[idx[:-1]] + t[idx[1:]]),
        "v": helix[:, 0].copy(),
        "kappa": helix[:, 1].copy(),
        "tau": helix[:, 2].copy(),
    }


def sliding_series(
    times: NDArray, com: NDArray, rot: NDArray, period: float
) -> dict[str, NDArray[np.float64]]:
    """v, kappa, tau of the body-frame twist over the beat ending at each sample (t >= T).

    Needs a uniform sampling with a whole number of samples per beat. Returns t (end of each
    one-beat window), v, kappa, tau: a smooth time series for plots (Figs. 2-3 b-d).
    """
    times = np.asarray(times, dtype=np.float64)
    if len(times) < 2:
        raise ValueError("sliding_series: need at least two samples")
    dt = times[1] - times[0]
    n = int(round(period / dt))
    if n < 1 or abs(n * dt - period) > 1e-6 * period:
        raise ValueError(
            f"sliding_series: sample spacing {dt:.6g} does not divide the period {period:.6g}"
        )
    out = {k: [] for k in ("t", "v", "kappa", "tau")}
    for k in range(n, len(times)):
        U, W = twist_per_beat(rot[k - n], rot[k], com[k] - com[k - n], period)
        v, kap, tau = helix_from_twist(U, W)
        out["t"].append(times[k])
        out["v"].append(v)
        out["kappa"].append(kap)
        out["tau"].append(tau)
    return {k: np.asarray(v, dtype=np.float64) for k, v in out.items()}


def _screw_helix(points: NDArray, period: float) -> tuple[float, float, float, float]:
    """(v, kappa, tau, rms residual) of the helix through stroboscopic points (m >= 4, 3)."""
    R, c = kabsch(points[:-1], points[1:])
    resid = float(np.sqrt(np.mean(np.sum((points[:-1] @ R.T + c - points[1:]) ** 2, axis=1))))
    w = rotvec(R)
    phi = float(np.linalg.norm(w))
    if phi < 1e-12:
        d = float(np.linalg.norm(c))
        return d / period, 0.0, 0.0, resid
    a = w / phi
    d = float(a @ c)
    # A point a0 of the axis: (I - R) a0 = c - d a, solved in the plane normal to a.
    a0 = np.linalg.lstsq(np.eye(3) - R, c - d * a, rcond=None)[0]
    rel = points - a0
    radial = rel - np.outer(rel @ a, a)
    rho = float(np.mean(np.linalg.norm(radial, axis=1)))
    s2 = (rho * phi) ** 2 + d * d
    return math.sqrt(s2) / period, rho * phi * phi / s2, phi * d / s2, resid


def trajectory_helix(
    times: NDArray,
    com: NDArray,
    period: float,
    t_start: float = 0.0,
    n_phases: int = 8,
) -> dict[str, float]:
    """Helix of the stroboscopic centre of mass after t_start, averaged over n_phases phases.

    Needs at least 4 stroboscopic points per phase (3 beats after t_start). Returns v, kappa, tau,
    their spread over phases (std) and the rms residual of the screw fit.
    """
    times = np.asarray(times, dtype=np.float64)
    com = np.asarray(com, dtype=np.float64)
    if n_phases < 1:
        raise ValueError(f"n_phases={n_phases!r}: must be >= 1")
    vals = []
    for j in range(n_phases):
        t0 = t_start + j * period / n_phases
        if times[-1] - t0 < 3 * period - 1e-9:
            continue
        idx = _strobe_indices(times, t0, period)
        vals.append(_screw_helix(com[idx], period))
    if not vals:
        raise ValueError(
            f"trajectory_helix: need 3 beats after t_start={t_start:.6g}, have "
            f"{(times[-1] - t_start) / period:.3g}"
        )
    arr = np.asarray(vals)
    m, s = arr.mean(axis=0), arr.std(axis=0)
    return {
        "v": m[0],
        "kappa": m[1],
        "tau": m[2],
        "v_spread": s[0],
        "kappa_spread": s[1],
        "tau_spread": s[2],
        "residual": m[3],
        "n_phases": len(vals),
    }


def mean_sem(x: NDArray) -> tuple[float, float]:
    """Mean and standard error (ddof = 1) of a sample; the error is nan for fewer than 2 values."""
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0:
        return math.nan, math.nan
    if x.size < 2:
        return float(x.mean()), math.nan
    return float(x.mean()), float(x.std(ddof=1) / math.sqrt(x.size))


def beat_twists(
    times: NDArray, com: NDArray, rot: NDArray, period: float, t_start: float = 0.0
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Body-frame twists (U, W), (n_beats, 3) each, of the whole beats after t_start."""
    idx = _strobe_indices(times, t_start, period)
    out = [twist_per_beat(rot[a], rot[b], com[b] - com[a], period)
           for a, b in zip(idx[:-1], idx[1:], strict=True)]  # fmt: skip
    U = np.array([u for u, _ in out], dtype=np.float64).reshape(-1, 3)
    W = np.array([w for _, w in out], dtype=np.float64).reshape(-1, 3)
    return U, W


def estimate_gait(
    times: NDArray, com: NDArray, rot: NDArray, period: float, t_start: float
) -> GaitEstimate:
    """Helix of the beat-averaged body-frame twist after t_start, with jackknife errors.

    v, kappa, tau = helix_from_twist(mean U, mean W) over the whole beats after t_start (the
    mean of per-beat helices would be biased: |W x U| is positive for any beat-to-beat scatter
    of W). Standard errors: leave-one-beat-out jackknife, nan for a single beat.
    """
    U, W = beat_twists(times, com, rot, period, t_start)
    n = U.shape[0]
    if n == 0:
        raise ValueError(
            f"estimate_gait: no whole beat after t_start={t_start:.6g} (run ends at "
            f"{float(np.asarray(times)[-1]):.6g}, period {period:.6g})"
        )
    est = np.array(helix_from_twist(U.mean(axis=0), W.mean(axis=0)))
    if n < 2:
        err = np.full(3, math.nan)
    else:
        keep = ~np.eye(n, dtype=bool)
        loo = np.array([helix_from_twist(U[m].mean(axis=0), W[m].mean(axis=0)) for m in keep])
        err = np.sqrt((n - 1) / n * np.sum((loo - loo.mean(axis=0)) ** 2, axis=0))
    return GaitEstimate(*map(float, est), *map(float, err), n)


def _body_samples(
    times: NDArray, points: NDArray, rot: NDArray
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """times (n,), points (n, m, 3) and rot (n, 3, 3) as float arrays, their shapes checked."""
    times = np.asarray(times, dtype=np.float64)
    points = np.asarray(points, dtype=np.float64)
    rot = np.asarray(rot, dtype=np.float64)
    if points.ndim != 3 or points.shape[0] != times.shape[0] or points.shape[2] != 3:
        raise ValueError(f"points: shape (n, m, 3) with n = {times.shape[0]}, got {points.shape}")
    if rot.shape != (times.shape[0], 3, 3):
        raise ValueError(f"rot: shape ({times.shape[0]}, 3, 3), got {rot.shape}")
    return times, points, rot


def beat_mean_shape(
    times: NDArray, points: NDArray, rot: NDArray, period: float
) -> NDArray[np.float64]:
    """Beat-averaged shape of a body in its own frame: (n_beats, m, 3) from t = 0.

    points (n, m, 3): lab positions of m material points (e.g. the flagellum centreline); rot
    (n, 3, 3): body rotations. Each sample is written in the body frame relative to its first
    point, R^T (x_k - x_0), and averaged over the samples of each whole beat (start included,
    end excluded). A shape that beats periodically about a steady mean gives the same row every
    beat: the change from beat to beat shows how far the start-up transient still runs.
    """
    times, points, rot = _body_samples(times, points, rot)
    idx = _strobe_indices(times, 0.0, period)
    body = np.einsum("kji,kmj->kmi", rot, points - points[:, :1])
    rows = [body[a:b].mean(axis=0) for a, b in zip(idx[:-1], idx[1:], strict=True)]
    return np.asarray(rows, dtype=np.float64).reshape(-1, points.shape[1], 3)


def heading(
    times: NDArray, com: NDArray, rot: NDArray, points: NDArray, period: float, t_start: float
) -> float:
    """Which way the body swims along its flagellum: the cosine between the beat-averaged
    body-frame velocity (mean U of `beat_twists` after t_start) and the beat-averaged chord of
    `points` (n, m, 3), from its first point to its last (the flagellum's junction to its tip,
    `beat_mean_shape`), over the same beats. +1: towards the flagellum (tail first); -1: head
    first, as a sperm cell or Taylor's sheet swims against its wave. nan without a whole beat
    or a motion."""
    U, _ = beat_twists(times, com, rot, period, t_start)
    if U.shape[0] == 0:
        return math.nan
    shapes = beat_mean_shape(times, points, rot, period)[-U.shape[0] :]
    u = U.mean(axis=0)
    chord = shapes[:, -1].mean(axis=0)
    norm = float(np.linalg.norm(u) * np.linalg.norm(chord))
    return float(u @ chord) / norm if norm > 0 else math.nan


def held_thrust(
    times: NDArray, impulse: NDArray, rot: NDArray, points: NDArray, period: float,
    t_start: float,
) -> dict[str, Any]:  # fmt: skip
    """The fluid's force on a body held in place while it beats, per whole beat after t_start.

    impulse (n, 3): the running sum of the momentum the hold took from the body (lab frame,
    `sdpd.hold.Hold`), sampled with rot (n, 3, 3) and points (n, m, 3) as in `heading`. Each
    step between two samples is turned into the body frame by the rotation at its start,
    R_k^T (I_{k+1} - I_k), and summed over the beat and divided by the period: the beat's
    body-frame force F_b. Returned: "force" (n_beats, 3), "chord" the unit beat-averaged chord
    of points over the same beats (junction to tip), "along" the per-beat force along minus
    the chord (n_beats,: > 0 pushes the body head first, the way `heading` = -1 swims), and its
    "mean" and "sem" (`mean_sem`).
    """
    idx = _strobe_indices(times, t_start, period)
    step = np.einsum("kji,kj->ki", rot[:-1], np.diff(impulse, axis=0))
    force = np.array([step[a:b].sum(axis=0) / period for a, b in zip(idx[:-1], idx[1:],
                                                                        strict=True)])  # fmt: skip
    force = force.reshape(-1, 3)
    if force.shape[0] == 0:
        raise ValueError(f"held_thrust: no whole beat after t_start={t_start:g} "
                         f"(period {period:g})")  # fmt: skip
    chord = beat_mean_shape(times, points, rot, period)[-force.shape[0] :, -1].mean(axis=0)
    chord = chord / np.linalg.norm(chord)
    along = -force @ chord
    mean, sem = mean_sem(along)
    return {"force": force, "chord": chord, "along": along, "mean": mean, "sem": sem}


@dataclass(frozen=True)
class BeatWaveform:
    """The beat of a flagellum in its body frame, over the whole beats after a start time.

    Each point's body-frame position relative to the first point (the junction), minus its
    mean over those beats, written as ``Re(c e^{i omega t})`` plus higher harmonics: ``c`` is
    the first harmonic. Directions: ``axis`` is the unit chord of the mean shape (junction to
    tip), ``normal`` the transverse unit direction along which the tip's first harmonic is
    largest.
    """

    s: NDArray[np.float64]
    """(m,) arc length of the mean shape from the junction."""
    mean: NDArray[np.float64]
    """(m, 3) mean body-frame shape, first point at the origin."""
    harmonic: NDArray[np.complex128]
    """(m, 3) first-harmonic amplitude c of each point, body frame."""
    axis: NDArray[np.float64]
    normal: NDArray[np.float64]

    @property
    def transverse_amplitude(self) -> NDArray[np.float64]:
        """(m,) amplitude of the first harmonic normal to the axis: sqrt(|c|^2 - |c . axis|^2)."""
        c = self.harmonic
        return np.sqrt(np.maximum((np.abs(c) ** 2).sum(axis=1) - np.abs(c @ self.axis) ** 2, 0.0))

    @property
    def axial_amplitude(self) -> NDArray[np.float64]:
        """(m,) amplitude |c . axis| of the first harmonic along the axis."""
        return np.abs(self.harmonic @ self.axis)

    @property
    def phase(self) -> NDArray[np.float64]:
        """(m,) phase arg(c . normal), unwrapped along the flagellum: a crest of
        ``|c| cos(omega t + phase)`` passes a point at omega t = -phase, so a phase that falls
        from junction to tip is a wave running towards the tip."""
        return np.unwrap(np.angle(self.harmonic @ self.normal))

    def wave_speed(self, s_min: float = 0.0) -> float:
        """Phase speed omega / k of the transverse wave from the least-squares slope k =
        -d(phase)/ds over the points with s >= s_min, per unit omega: > 0 runs towards the
        tip (the wave of a sperm cell, which swims head first), < 0 towards the head."""
        sel = self.s >= s_min
        if sel.sum() < 2:
            raise ValueError(f"wave_speed: s_min={s_min!r} leaves fewer than 2 points")
        k = -np.polyfit(self.s[sel], self.phase[sel], 1)[0]
        return float(1.0 / k) if k != 0 else math.inf


def beat_waveform(
    times: NDArray, points: NDArray, rot: NDArray, period: float, t_start: float
) -> BeatWaveform:
    """The first harmonic of the beat of `points` (n, m, 3) in the body frame of `rot`
    (`BeatWaveform`), over the whole beats after t_start (samples from t_start on, the end of
    the last whole beat excluded)."""
    times, points, rot = _body_samples(times, points, rot)
    idx = _strobe_indices(times, t_start, period)
    if idx.size < 2:
        raise ValueError(
            f"beat_waveform: no whole beat after t_start={t_start:.6g} (run ends at "
            f"{float(times[-1]):.6g}, period {period:.6g})"
        )
    sel = np.arange(idx[0], idx[-1])
    body = np.einsum("kji,kmj->kmi", rot[sel], points[sel] - points[sel, :1])
    mean = body.mean(axis=0)
    phase = np.exp(-2j * math.pi * times[sel] / period)
    c = 2.0 * np.einsum("k,kmi->mi", phase, body - mean) / sel.size
    axis = mean[-1] / np.linalg.norm(mean[-1])
    tip = c[-1] - (c[-1] @ axis) * axis
    # the transverse direction of the tip's largest excursion: the principal axis of the
    # ellipse Re(tip e^{i phi}) traces (the real 2 x 2 form Re(tip tip^H))
    form = np.real(np.outer(tip, tip.conj()))
    _, vecs = np.linalg.eigh(form)
    normal = vecs[:, -1] - (vecs[:, -1] @ axis) * axis
    normal /= np.linalg.norm(normal)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(mean, axis=0), axis=1))])
    return BeatWaveform(s, mean, c, axis, normal)


def beat_windows(
    times: NDArray, com: NDArray, rot: NDArray, points: NDArray, period: float, window: int
) -> dict[str, NDArray[np.float64]]:
    """Whether a run is steady: its gait and its beat over consecutive windows of ``window``
    whole beats from t = 0.

    Per window: ``t0``, ``t1`` (its start and end), ``v``, ``kappa``, ``tau`` (the helix of the
    window's mean body-frame twist, as :func:`estimate_gait` over those beats) and
    ``amplitude`` (n_windows, m): the first-harmonic amplitude of each of the m points normal
    to the mean axis (:meth:`BeatWaveform.transverse_amplitude` over the window). A run past
    its start-up transient gives the same rows window after window, up to the beat-to-beat
    scatter; a gait or an amplitude that still drifts says the measurement started too early
    or ran too short.
    """
    if isinstance(window, bool) or not isinstance(window, int) or window < 1:
        raise ValueError(f"window={window!r} is not allowed: give a whole number of beats >= 1")
    times, points, rot = _body_samples(times, points, rot)
    com = np.asarray(com, dtype=np.float64)
    idx = _strobe_indices(times, 0.0, period)
    U, W = beat_twists(times, com, rot, period, 0.0)
    n = U.shape[0] // window
    if n == 0:
        raise ValueError(
            f"beat_windows: the run has {U.shape[0]} whole beats, fewer than window={window}"
        )
    out: dict[str, list] = {k: [] for k in ("t0", "t1", "v", "kappa", "tau", "amplitude")}
    for w in range(n):
        a, b = idx[w * window], idx[(w + 1) * window]
        beats = slice(w * window, (w + 1) * window)
        helix = helix_from_twist(U[beats].mean(axis=0), W[beats].mean(axis=0))
        shape = beat_waveform(times[a : b + 1], points[a : b + 1], rot[a : b + 1], period,
                              float(times[a]))  # fmt: skip
        for key, value in zip(
            out, (times[a], times[b], *helix, shape.transverse_amplitude), strict=True
        ):
            out[key].append(value)
    return {k: np.asarray(v, dtype=np.float64) for k, v in out.items()}
