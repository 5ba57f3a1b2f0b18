"""The swimmer model behind the environment: validated configuration, start states and noise.

:func:`microrobot_env.settings.make_config` turns the environment's keyword arguments into a
frozen :class:`SwimmerConfig` whose properties are the derived quantities of the model
(docs/model.md: decision interval, substeps, normalisations, noise amplitudes).
:func:`reset_swimmer` and :func:`step_noise` draw from a numpy generator in one fixed order, so
the Gymnasium environment and the batched evaluator, given the same seed, produce bit-identical
episodes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from microrobot_env import checks
from microrobot_env import kinematics as kin
from microrobot_env.fields import Field
from microrobot_env.gaits import Gait, decision_omega

__all__ = ["SwimmerConfig", "episode_noise", "reset_swimmer", "step_noise"]


@dataclass(frozen=True)
class SwimmerConfig:
    """Resolved, validated parameters of one environment; derived values are properties.

    Built by :meth:`microrobot_env.settings.EnvSettings.resolve` (validation lives there), never by
    hand; every field is therefore required.
    """

    gaits: tuple[Gait, ...]
    """The gaits the robot switches between (Table II or a gait table)."""
    n_memory: int
    """N_T: number of (c, kappa) samples in memory; the observation has 2 N_T entries."""
    reward: str
    """'R1' (autonomous, Eq. 16) or 'R2' (omniscient helix alignment, Eq. 17; 3D only)."""
    omega_convention: str
    """How the decision interval is set: 'midpoint' (published figures) or 'eq5'."""
    t_life: float
    """Lifespan of one episode (s), warm-up included; rounded to whole decision intervals."""
    dt_pref: float
    """Preferred substep (s); the actual dt divides the decision interval exactly."""
    field: Field
    """Chemoattractant field (linear Eq. 15 by default)."""
    sensing_noise: float
    """xi: sensed c = c + N(0, (xi |k_c|)^2)."""
    motility_noise: float
    """sigma*: sigma_kappa = sigma* kbar, sigma_tau = sigma* |taubar|."""
    warmup: str
    """'random': N_T - 1 random-gait intervals in reset; 'none': memory of start copies."""
    start_low: tuple[float, float, float]
    """Lower corner of the box of random start positions."""
    start_high: tuple[float, float, float]
    """Upper corner of the box of random start positions."""
    integrator: str
    """'euler' (the paper's scheme, default) or 'exact' (closed-form helices, noise-free)."""
    dim: int
    """2: planar motion in z = 0 with b = e_z (case I); 3: bulk."""

    @cached_property
    def n_gaits(self) -> int:
        return len(self.gaits)

    @cached_property
    def gait_array(self) -> NDArray[np.float64]:
        """(n_gaits, 3) rows ``(v, kappa, tau)`` for the kernels."""
        return np.array([g.as_tuple() for g in self.gaits], dtype=np.float64)

    @cached_property
    def kbar(self) -> float:
        return float(np.mean([g.kappa for g in self.gaits]))

    @cached_property
    def taubar(self) -> float:
        return float(np.mean([g.tau for g in self.gaits]))

    @cached_property
    def kappa_range(self) -> float:
        """``|kappa_1 - kappa_2|`` (max - min for more gaits), Eq. 14."""
        ks = [g.kappa for g in self.gaits]
        return max(ks) - min(ks)

    @cached_property
    def radius_range(self) -> float:
        """``|r_1 - r_2|`` (max - min for more gaits), Eq. 16."""
        rs = [g.radius for g in self.gaits]
        return max(rs) - min(rs)

    @cached_property
    def omega(self) -> float:
        return decision_omega(self.gaits, self.omega_convention)

    @cached_property
    def decision_interval(self) -> float:
        """DeltaT with ``N_T DeltaT = 2 pi / omega``."""
        return 2.0 * math.pi / (self.omega * self.n_memory)

    @cached_property
    def n_substeps(self) -> int:
        return int(round(self.decision_interval / self.dt_pref))

    @cached_property
    def dt(self) -> float:
        """The substep actually used: ``DeltaT / round(DeltaT / dt_pref)``."""
        return self.decision_interval / self.n_substeps

    @cached_property
    def n_decisions(self) -> int:
        """Decision intervals in a lifespan, warm-up included."""
        return int(round(self.t_life / self.decision_interval))

    @cached_property
    def n_warmup(self) -> int:
        return self.n_memory - 1 if self.warmup == "random" else 0

    @cached_property
    def initial_gait(self) -> int:
        """The gait with the largest curvature."""
        return int(np.argmax([g.kappa for g in self.gaits]))

    @cached_property
    def sigma_kappa(self) -> float:
        return self.motility_noise * self.kbar

    @cached_property
    def sigma_tau(self) -> float:
        return self.motility_noise * abs(self.taubar)

    @cached_property
    def c_bound(self) -> float:
        """Bound of the c* observations: the largest spread a memory can hold, 8 sigma of noise."""
        vmax = max(g.v for g in self.gaits)
        spread = vmax * (self.n_memory - 1) * self.decision_interval + 16.0 * self.sensing_noise
        return max(1.0, 1.5 * self.kbar * spread)

    @cached_property
    def kappa_star(self) -> NDArray[np.float64]:
        """kappa* of each gait (Eq. 14)."""
        return np.array([2.0 * (g.kappa - self.kbar) / self.kappa_range for g in self.gaits])

    @cached_property
    def norm(self) -> NDArray[np.float64]:
        """Normalisation vector of the kernels (see kinematics.NORM_*)."""
        kc = self.field.k_c
        r1 = self.n_memory * kc * self.radius_range
        return np.array([self.kbar, kc, self.kappa_range, r1, self.c_bound])

    @cached_property
    def kernel_params(self) -> NDArray[np.float64]:
        """The model vector of :func:`kinematics.decision_step` (layout ``kinematics.P_*``)."""
        return kin.pack_params(
            self.dt,
            self.n_substeps,
            self.integrator == "exact",
            self.sigma_kappa,
            self.sigma_tau,
            self.field.kind_id,
            self.field.params(),
            self.norm,
            self.gait_array,
        )


def _unit(name: str, value: Any) -> NDArray[np.float64]:
    arr = checks.vector3(f"options[{name!r}]", value)
    if abs(np.linalg.norm(arr) - 1.0) > 1e-6:
        raise ValueError(
            f"options[{name!r}]={value!r} is not allowed: it must be a unit vector "
            f"(|{name}| = {np.linalg.norm(arr):.6g})"
        )
    return arr


def _haar_frame(rng: np.random.Generator) -> NDArray[np.float64]:
    """Rows t, n, b of a rotation drawn uniformly (Haar) from a random unit quaternion."""
    q = rng.standard_normal(4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)],
            [2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)],
            [2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def start_frame(
    rng: np.random.Generator, cfg: SwimmerConfig, options: Mapping[str, Any] | None
) -> tuple[NDArray[np.float64], int]:
    """Start ``frame`` (4, 3) and gait from ``options`` where given, else drawn from ``rng``."""
    opts = checks.mapping("reset options", options)
    unknown = set(opts) - {"position", "tangent", "normal", "gait"}
    if unknown:
        raise ValueError(
            f"reset options {sorted(unknown)} are not allowed: use position, tangent, normal, gait"
        )
    frame = np.empty((4, 3))
    if "position" in opts:
        frame[0] = checks.vector3("options['position']", opts["position"])
    else:
        frame[0] = rng.uniform(cfg.start_low, cfg.start_high)
    if ("tangent" in opts) != ("normal" in opts):
        raise ValueError("options: give both 'tangent' and 'normal', or neither")
    if "tangent" in opts:
        t, n = _unit("tangent", opts["tangent"]), _unit("normal", opts["normal"])
        if abs(float(t @ n)) > 1e-6:
            raise ValueError(
                f"options tangent={opts['tangent']!r} and normal={opts['normal']!r} are not "
                f"allowed: they must be orthogonal (t . n = {float(t @ n):.3g})"
            )
        frame[1], frame[2], frame[3] = t, n, np.cross(t, n)
    elif cfg.dim == 2:
        phi = rng.uniform(0.0, 2.0 * math.pi)
        frame[1] = (math.cos(phi), math.sin(phi), 0.0)
        frame[2] = (-math.sin(phi), math.cos(phi), 0.0)
        frame[3] = (0.0, 0.0, 1.0)
    else:
        frame[1:] = _haar_frame(rng)
    if cfg.dim == 2 and not (
        frame[0, 2] == 0.0 and frame[1, 2] == 0.0 and frame[2, 2] == 0.0 and frame[3, 2] > 0
    ):
        raise ValueError(
            "options are not allowed for a planar case: position, tangent and normal must lie in "
            "z = 0 with binormal t x n = +e_z"
        )
    gait = opts.get("gait", cfg.initial_gait)
    if (
        isinstance(gait, bool)
        or not isinstance(gait, (int, np.integer))
        or not (0 <= gait < cfg.n_gaits)
    ):
        raise ValueError(
            f"options['gait']={gait!r} is not allowed: use an integer in [0, {cfg.n_gaits})"
        )
    return frame, int(gait)


_NO_NOISE = np.zeros((0, 2))


def sensing_error(rng: np.random.Generator, cfg: SwimmerConfig) -> float:
    """One draw of the sensing error ``N(0, (xi |k_c|)^2)``; no draw when ``xi = 0``."""
    if cfg.sensing_noise > 0:
        return cfg.sensing_noise * cfg.field.k_c * rng.standard_normal()
    return 0.0


def step_noise(rng: np.random.Generator, cfg: SwimmerConfig) -> tuple[NDArray[np.float64], float]:
    """Motility normals (n_sub, 2) (or (0, 2)) and the sensing error of one decision, in order."""
    noise = rng.standard_normal((cfg.n_substeps, 2)) if cfg.motility_noise > 0 else _NO_NOISE
    return noise, sensing_error(rng, cfg)


def episode_noise(
    rng: np.random.Generator, cfg: SwimmerConfig, n: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The draws of ``n`` calls of :func:`step_noise` in one: motility normals (n, n_sub, 2)
    (or (n, 0, 2)) and sensing errors (n,). A generator's block of normals is its successive
    single draws, so one (n, 2 n_sub + 1) block leaves ``rng`` and the values as the n calls
    would (tested)."""
    n_mot = 2 * cfg.n_substeps if cfg.motility_noise > 0 else 0
    n_sens = 1 if cfg.sensing_noise > 0 else 0
    block = rng.standard_normal((n, n_mot + n_sens)) if n_mot + n_sens else np.zeros((n, 0))
    noise = np.ascontiguousarray(block[:, :n_mot]).reshape(n, n_mot // 2, 2)
    errors = cfg.sensing_noise * cfg.field.k_c * block[:, n_mot] if n_sens else np.zeros(n)
    return noise, np.ascontiguousarray(errors)


@dataclass
class SwimmerState:
    """Mutable state of one swimmer: frame (4, 3) rows r, t, n, b; the kernel's work buffer
    ``[out | memory]`` (see :func:`kinematics.work_buffer`); the observation; gait and counters."""

    frame: NDArray[np.float64]
    work: NDArray[np.float64]
    obs: NDArray[np.float32]
    gait: int
    c_start: float
    decisions: int = 0

    @property
    def out(self) -> NDArray[np.float64]:
        """``[c_true, c_sensed, R1, R2, theta_h, h(3), e_grad(3)]`` of the last interval."""
        return self.work[: kin.N_OUT]

    @property
    def mem(self) -> NDArray[np.float64]:
        """Memory (2, N_T): sensed concentrations and curvatures, newest first."""
        return kin.split_work(self.work)[1]


NO_TRAJ = np.zeros((0, 3))


def reset_swimmer(
    rng: np.random.Generator,
    cfg: SwimmerConfig,
    options: Mapping[str, Any] | None = None,
    history: list | None = None,
) -> SwimmerState:
    """Start state after the warm-up (docs/model.md, Start and warm-up); appends the warm-up
    steps to ``history``."""
    frame, gait = start_frame(rng, cfg, options)
    err = sensing_error(rng, cfg)
    work = kin.work_buffer(cfg.n_memory)
    out, mem = kin.split_work(work)
    g = cfg.gaits[gait]
    sensed = kin.sense(frame, out, cfg.field.kind_id, cfg.field.params(), g.kappa, g.tau, err)
    mem[0], mem[1] = sensed, g.kappa  # warmup="none": the memory holds copies of this sample
    obs = np.empty(2 * cfg.n_memory, dtype=np.float32)
    kin.observe(mem, cfg.norm, obs)
    state = SwimmerState(frame, work, obs, gait, float(out[kin.OUT_C_TRUE]))
    if history is not None:
        history.append((frame.copy(), gait, out.copy()))
    params = cfg.kernel_params
    for _ in range(cfg.n_warmup):
        gait = int(rng.integers(cfg.n_gaits))
        noise, err = step_noise(rng, cfg)
        kin.decision_step(frame, work, obs, params, gait, noise, err, NO_TRAJ, 1)
        state.gait = gait
        state.decisions += 1
        if history is not None:
            history.append((frame.copy(), gait, out.copy()))
    return state
