"""The swimmer model behind the environment: validated configuration, start states and noise.

:func:`make_config` turns the environment's keyword arguments into a frozen :class:`SwimmerConfig`
whose properties are the derived quantities of the model (docs/model.md: decision interval,
substeps,
normalisations, noise amplitudes). :func:`reset_swimmer` and :func:`step_noise` draw from a numpy
generator in one fixed order, so the Gymnasium environment and the batched evaluator, given the
same seed, produce bit-identical episodes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from dataclasses import field as dc_field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from microrobot_env import kinematics as kin
from microrobot_env.fields import Field, make_field
from microrobot_env.gaits import CASES, Gait, as_gaits, decision_omega

__all__ = ["SwimmerConfig", "make_config", "reset_swimmer", "step_noise"]

REWARDS = ("R1", "R2")
WARMUPS = ("random", "none")
INTEGRATORS = ("euler", "exact")


@dataclass(frozen=True)
class SwimmerConfig:
    """Resolved, validated parameters of one environment; derived values are properties."""

    gaits: tuple[Gait, ...]
    """The gaits the robot switches between (Table II or a gait table)."""
    n_memory: int = 4
    """N_T: number of (c, kappa) samples in memory; the observation has 2 N_T entries."""
    reward: str = "R1"
    """'R1' (autonomous, Eq. 16) or 'R2' (omniscient helix alignment, Eq. 17; 3D only)."""
    omega_convention: str = "midpoint"
    """How the decision interval is set: 'midpoint' (published figures) or 'eq5'."""
    t_life: float = 80.0
    """Lifespan of one episode (s), warm-up included; rounded to whole decision intervals."""
    dt_pref: float = 0.002
    """Preferred substep (s); the actual dt divides the decision interval exactly."""
    field: Field = dc_field(default_factory=make_field)
    """Chemoattractant field (linear Eq. 15 by default)."""
    sensing_noise: float = 0.0
    """xi: sensed c = c + N(0, (xi |k_c|)^2)."""
    motility_noise: float = 0.0
    """sigma*: sigma_kappa = sigma* kbar, sigma_tau = sigma* |taubar|."""
    warmup: str = "random"
    """'random': N_T - 1 random-gait intervals in reset; 'none': memory of start copies."""
    start_low: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Lower corner of the box of random start positions."""
    start_high: tuple[float, float, float] = (10.0, 10.0, 10.0)
    """Upper corner of the box of random start positions."""
    integrator: str = "euler"
    """'euler' (the paper's scheme, default) or 'exact' (closed-form helices, noise-free)."""
    dim: int = 3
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


def _number(name: str, value: Any, low: float | None = None, strict: bool = True) -> float:
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not ok or not math.isfinite(value):
        raise ValueError(f"{name}={value!r} is not allowed: it must be a finite number")
    if low is not None and (value <= low if strict else value < low):
        op = ">" if strict else ">="
        raise ValueError(f"{name}={value!r} is not allowed: it must be {op} {low}")
    return float(value)


def _choice(name: str, value: Any, allowed: Sequence[str]) -> str:
    if value not in allowed:
        raise ValueError(
            f"{name}={value!r} is not allowed: use one of {', '.join(map(repr, allowed))}"
        )
    return value


def _start_box(value: Any, dim: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    if value is None:
        value = 10.0
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        size = _number("start_box", value, 0.0)
        low, high = np.zeros(3), np.full(3, size)
    else:
        try:
            low, high = (np.asarray(x, dtype=float) for x in value)
        except (TypeError, ValueError):
            low = high = None
        if low is None or low.shape != (3,) or high.shape != (3,):
            raise ValueError(
                f"start_box={value!r} is not allowed: give an edge length L (the box [0, L]^d) "
                "or a pair (low, high) of 3-vectors"
            )
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(high >= low)):
            raise ValueError(f"start_box={value!r} is not allowed: need finite low <= high")
    if dim == 2:
        low[2] = high[2] = 0.0
    return tuple(map(float, low)), tuple(map(float, high))


def make_config(
    case: str | None = None,
    gaits: Sequence[Gait | Sequence[float]] | None = None,
    n_memory: int = 4,
    reward: str = "R1",
    omega_convention: str = "midpoint",
    t_life: float = 80.0,
    dt: float = 0.002,
    field: Field | Mapping[str, Any] | str | None = None,
    sensing_noise: float = 0.0,
    motility_noise: float = 0.0,
    warmup: str = "random",
    start_box: Any = None,
    integrator: str = "euler",
    dim: int | None = None,
) -> SwimmerConfig:
    """Validate the environment's keyword arguments; raise ValueError before any work."""
    if case is not None and gaits is not None:
        raise ValueError(f"case={case!r} and gaits={gaits!r}: give one of them, not both")
    if gaits is None:
        case = "IV" if case is None else case
        if case not in CASES:
            raise ValueError(f"case={case!r} is not allowed: use one of {', '.join(CASES)}")
        resolved = CASES[case]
    else:
        resolved = as_gaits(gaits)
    if dim is None:
        dim = 2 if case == "I" or all(g.tau == 0 for g in resolved) else 3
    if dim not in (2, 3) or isinstance(dim, bool):
        raise ValueError(f"dim={dim!r} is not allowed: use 2 (planar) or 3")
    if dim == 2 and any(g.tau != 0 for g in resolved):
        raise ValueError("dim=2 is not allowed with non-zero torsion: planar gaits have tau = 0")
    if isinstance(n_memory, bool) or not isinstance(n_memory, (int, np.integer)) or n_memory < 1:
        raise ValueError(f"n_memory={n_memory!r} is not allowed: N_T must be an integer >= 1")
    _choice("reward", reward, REWARDS)
    if reward == "R2" and dim == 2:
        raise ValueError(
            "reward='R2' is not allowed for a planar (2D) case: the helix vector is fixed at e_z"
        )
    _choice("omega_convention", omega_convention, ("midpoint", "eq5"))
    _choice("warmup", warmup, WARMUPS)
    _choice("integrator", integrator, INTEGRATORS)
    t_life = _number("t_life", t_life, 0.0)
    dt = _number("dt", dt, 0.0)
    sensing_noise = _number("sensing_noise", sensing_noise, 0.0, strict=False)
    motility_noise = _number("motility_noise", motility_noise, 0.0, strict=False)
    if integrator == "exact" and motility_noise > 0:
        raise ValueError(
            f"integrator='exact' with motility_noise={motility_noise!r} is not allowed: the "
            "closed form is noise-free; use integrator='euler'"
        )
    ks = [g.kappa for g in resolved]
    if max(ks) == min(ks):
        raise ValueError(f"gaits={resolved!r}: the curvatures must differ (Eq. 14 divides by it)")
    rs = [g.radius for g in resolved]
    if max(rs) == min(rs):
        raise ValueError(f"gaits={resolved!r}: the helix radii must differ (Eq. 16 divides by it)")
    low, high = _start_box(start_box, dim)
    cfg = SwimmerConfig(
        gaits=resolved,
        n_memory=int(n_memory),
        reward=reward,
        omega_convention=omega_convention,
        t_life=t_life,
        dt_pref=dt,
        field=make_field(field),
        sensing_noise=sensing_noise,
        motility_noise=motility_noise,
        warmup=warmup,
        start_low=low,
        start_high=high,  # type: ignore[arg-type]
        integrator=integrator,
        dim=dim,
    )
    if dt > cfg.decision_interval:
        raise ValueError(
            f"dt={dt!r} is not allowed: it must not exceed the decision interval "
            f"DeltaT={cfg.decision_interval:.6g}"
        )
    if cfg.n_decisions < cfg.n_memory:
        raise ValueError(
            f"t_life={t_life!r} is not allowed: it must hold at least N_T={n_memory} decision "
            f"intervals of {cfg.decision_interval:.6g}"
        )
    return cfg


def _unit(name: str, value: Any) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"options[{name!r}]={value!r} is not allowed: it must be 3 finite numbers")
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
    opts = dict(options or {})
    unknown = set(opts) - {"position", "tangent", "normal", "gait"}
    if unknown:
        raise ValueError(
            f"reset options {sorted(unknown)} are not allowed: use position, tangent, normal, gait"
        )
    frame = np.empty((4, 3))
    if "position" in opts:
        pos = np.asarray(opts["position"], dtype=float)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ValueError(
                f"options['position']={opts['position']!r} is not allowed: "
                "it must be 3 finite numbers"
            )
        frame[0] = pos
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
