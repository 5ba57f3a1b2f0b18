"""The environment's parameters, declared once, and their validation.

:class:`EnvSettings` lists every keyword argument of ``gym.make("MicroRobotChemotaxis-v0", ...)``
with its default and meaning. :meth:`EnvSettings.resolve` (and :func:`make_config`, its keyword
front end) validates them, together with the quantities they imply (decision interval, substeps
per decision, noise amplitudes, the field over the reachable region), and returns the frozen
:class:`~microrobot_env.swimmer.SwimmerConfig` that the kernels use. Everything that takes
environment parameters goes through here: the environment, the noise wrappers, the vector
environment and the command lines (which derive their options from these fields).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from microrobot_env import checks
from microrobot_env.fields import Field, make_field
from microrobot_env.gaits import CASES, Gait, as_gaits, decision_omega

if TYPE_CHECKING:  # the swimmer's kernels compile: imported once every value is checked
    from microrobot_env.swimmer import SwimmerConfig

REWARDS = ("R1", "R2")
WARMUPS = ("random", "none")
INTEGRATORS = ("euler", "exact")

__all__ = [
    "MAX_DECISIONS",
    "MAX_EPISODE_SUBSTEPS",
    "MAX_MEMORY",
    "MAX_SUBSTEPS",
    "EnvSettings",
    "make_config",
]

MAX_SUBSTEPS = 1_000_000
"""Most integration substeps in one decision interval (``DeltaT / dt``)."""
MAX_DECISIONS = 10_000_000
"""Most decision intervals in one episode (``t_life / DeltaT``)."""
MAX_EPISODE_SUBSTEPS = 1_000_000_000
"""Most integration substeps in one episode (``t_life / dt``): 25,000 times the paper's episode
(t_life = 80, dt = 0.002), at least half a minute of one core. The two bounds above alone would
allow 10^13 substeps (days)."""
SUBSTEP_SECONDS = 30e-9
"""The least one substep costs on one core (s): measured in decision intervals of thousands of
substeps (docs/reliability.md); short intervals cost more per substep. The error of
:data:`MAX_EPISODE_SUBSTEPS` quotes episode costs with it, as a lower bound."""
MAX_MEMORY = 10_000
"""Largest memory N_T."""
MAX_ROTATION_NOISE = 1_000.0
"""Largest standard deviation (rad) of the motility-noise rotation of one substep."""
_C_LIMIT = 1e30
"""Largest concentration magnitude the field may reach where the swimmer can be."""
FLOAT32_MAX = float(np.finfo(np.float32).max)
"""The largest observation value (the observation space is float32)."""


@dataclass(frozen=True)
class EnvSettings:
    """Keyword arguments of ``gym.make("MicroRobotChemotaxis-v0", ...)`` (paper defaults)."""

    case: str | None = None
    """Table II case: I (planar, near a wall), II, III, IV (case-insensitive); default IV"""
    gaits: str | Sequence[Any] | None = None
    """instead of case: two or more Gait(v, kappa, tau) or [v, kappa, tau] (JSON text accepted)"""
    n_memory: int = 4
    """N_T: samples of (c, kappa) in memory; the observation has 2 N_T floats"""
    reward: str = "R1"
    """R1 (autonomous, Eq. 16) or R2 (omniscient helix alignment, Eq. 17; 3D only)"""
    omega_convention: str = "midpoint"
    """decision interval convention: midpoint (the published figures) or eq5 (Eq. 5 as printed)"""
    t_life: float = 80.0
    """lifespan of an episode (s), warm-up included"""
    dt: float = 0.002
    """preferred integration substep (s); the actual one divides the decision interval"""
    field: str | Mapping[str, Any] | Field | None = None
    """chemoattractant field: None for the linear field of Eq. 15, a kind name, a dict such as
    {"kind": "radial", "source": [5, 30, 0]} (or its JSON text), or a field object"""
    sensing_noise: float = 0.0
    """xi: sensed c = c + N(0, (xi |k_c|)^2)"""
    motility_noise: float = 0.0
    """sigma*: curvature/torsion white noise, sigma_kappa = sigma* kbar,
    sigma_tau = sigma* |taubar|"""
    warmup: str = "random"
    """random: N_T - 1 random-gait intervals inside reset; none: memory of start copies"""
    start_box: float | Sequence[Any] | None = None
    """random start positions: edge L of [0, L]^d or a pair (low, high) of 3-vectors; default 10"""
    integrator: str = "euler"
    """euler (the paper's scheme) or exact (closed-form helices, noise-free)"""
    dim: int | None = None
    """2 (planar, z = 0) or 3; default 2 for case I or zero torsion, else 3"""

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_kwargs(cls, kwargs: Mapping[str, Any]) -> EnvSettings:
        """The settings of ``kwargs``; an unknown keyword is answered with the valid ones."""
        unknown = sorted(set(kwargs) - set(cls.names()))
        if unknown:
            raise ValueError(
                f"unknown environment argument(s) {', '.join(unknown)}: "
                f"the valid ones are {', '.join(cls.names())}"
            )
        return cls(**kwargs)

    def replace(self, **changes: Any) -> EnvSettings:
        """These settings with ``changes`` (validated again by :meth:`resolve`)."""
        return dataclasses.replace(self, **changes)

    def to_kwargs(self) -> dict[str, Any]:
        """The arguments that differ from the defaults, JSON text decoded: plain JSON for
        ``gym.make`` (and ``env.spec``) when the values are plain."""
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is f.default or (not isinstance(value, np.ndarray) and value == f.default):
                continue
            out[f.name] = _json(value, f.name) if f.name in ("gaits", "field") else value
        return out

    def resolve(self) -> SwimmerConfig:
        """Validate everything and build the configuration; raise ValueError before any work."""
        gaits, case = _gaits(self.case, self.gaits)
        dim = _dim(self.dim, case, gaits)
        n_memory = checks.integer("n_memory", self.n_memory, 1, MAX_MEMORY, label="N_T")
        reward = checks.choice("reward", self.reward, REWARDS)
        if reward == "R2" and dim == 2:
            raise ValueError(
                "reward='R2' is not allowed for a planar (2D) case: the helix vector is fixed "
                "at e_z"
            )
        convention = checks.choice("omega_convention", self.omega_convention, ("midpoint", "eq5"))
        warmup = checks.choice("warmup", self.warmup, WARMUPS)
        integrator = checks.choice("integrator", self.integrator, INTEGRATORS)
        t_life = checks.number("t_life", self.t_life, 0.0)
        dt = checks.number("dt", self.dt, 0.0)
        xi = checks.number("sensing_noise", self.sensing_noise, 0.0, strict=False)
        sigma = checks.number("motility_noise", self.motility_noise, 0.0, strict=False)
        if integrator == "exact" and sigma > 0:
            raise ValueError(
                f"integrator='exact' with motility_noise={sigma!r} is not allowed: the "
                "closed form is noise-free; use integrator='euler'"
            )
        _distinct(gaits)
        low, high = _start_box(self.start_box, dim)
        delta_t = 2.0 * math.pi / (decision_omega(gaits, convention) * n_memory)
        self._check_intervals(delta_t, dt, t_life, n_memory)
        field = make_field(_json(self.field, "field"))
        from microrobot_env.swimmer import SwimmerConfig  # numba: after the checks above

        cfg = SwimmerConfig(
            gaits=gaits,
            n_memory=n_memory,
            reward=reward,
            omega_convention=convention,
            t_life=t_life,
            dt_pref=dt,
            field=field,
            sensing_noise=xi,
            motility_noise=sigma,
            warmup=warmup,
            start_low=low,
            start_high=high,
            integrator=integrator,
            dim=dim,
        )
        _check_magnitudes(cfg)
        return cfg

    def _check_intervals(self, delta_t: float, dt: float, t_life: float, n_memory: int) -> None:
        if dt > delta_t:
            if self.dt == EnvSettings.dt:  # the user chose N_T (or the gaits), not dt
                raise ValueError(
                    f"n_memory={n_memory!r} is not allowed with dt={dt!r}: it makes the decision "
                    f"interval DeltaT={delta_t:.6g} shorter than the substep; use a smaller "
                    "n_memory or a smaller dt"
                )
            raise ValueError(
                f"dt={dt!r} is not allowed: it must not exceed the decision interval "
                f"DeltaT={delta_t:.6g}"
            )
        substeps = delta_t / dt
        if substeps > MAX_SUBSTEPS:
            raise ValueError(
                f"dt={dt!r} is not allowed: with the decision interval DeltaT={delta_t:.6g} it "
                f"gives {substeps:.3g} substeps per decision; at most {MAX_SUBSTEPS:,} "
                f"(dt >= {delta_t / MAX_SUBSTEPS:.3g})"
            )
        decisions = t_life / delta_t
        if decisions > MAX_DECISIONS:
            raise ValueError(
                f"t_life={t_life!r} is not allowed: it holds {decisions:.3g} decision intervals "
                f"of {delta_t:.6g}; at most {MAX_DECISIONS:,}"
            )
        per_episode = round(decisions) * round(substeps)
        if per_episode > MAX_EPISODE_SUBSTEPS:
            cost = _duration(per_episode * SUBSTEP_SECONDS)
            raise ValueError(
                f"t_life={t_life!r} with dt={dt!r} is not allowed: one episode would take "
                f"{per_episode:.3g} substeps (at least {cost} of one core); at most "
                f"{MAX_EPISODE_SUBSTEPS:,} (t_life <= "
                f"{t_life * MAX_EPISODE_SUBSTEPS / per_episode:.3g} at this dt, or dt >= "
                f"{dt * per_episode / MAX_EPISODE_SUBSTEPS:.3g})"
            )
        if round(decisions) < n_memory:
            raise ValueError(
                f"t_life={t_life!r} is not allowed: it must hold at least N_T={n_memory} decision "
                f"intervals of {delta_t:.6g}"
            )


def _duration(seconds: float) -> str:
    for unit, size in (("days", 86400.0), ("hours", 3600.0), ("minutes", 60.0)):
        if seconds >= 2 * size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


def make_config(**kwargs: Any) -> SwimmerConfig:
    """Validate the environment's keyword arguments (:class:`EnvSettings`); raise ValueError
    before any work."""
    return EnvSettings.from_kwargs(kwargs).resolve()


def _json(value: Any, name: str) -> Any:
    """JSON text (as a command line gives it) decoded; anything else unchanged."""
    if isinstance(value, str) and value.lstrip()[:1] in ("[", "{"):
        try:
            return json.loads(value)
        except json.JSONDecodeError as err:
            raise ValueError(
                f"{name}={value!r} is not allowed: it is not valid JSON ({err})"
            ) from None
    return value


def _gaits(case: Any, gaits: Any) -> tuple[tuple[Gait, ...], str | None]:
    if case is not None and gaits is not None:
        raise ValueError(f"case={case!r} and gaits={gaits!r}: give one of them, not both")
    if gaits is None:
        name = checks.choice(
            "case", "IV" if case is None else case, tuple(CASES), casefold=True, quote=False
        )
        return CASES[name], name
    return as_gaits(_json(gaits, "gaits")), None


def _dim(dim: Any, case: str | None, gaits: tuple[Gait, ...]) -> int:
    if dim is None:
        return 2 if case == "I" or all(g.tau == 0 for g in gaits) else 3
    if isinstance(dim, bool) or not isinstance(dim, (int, np.integer)) or dim not in (2, 3):
        raise ValueError(f"dim={dim!r} is not allowed: use 2 (planar) or 3")
    if dim == 2 and any(g.tau != 0 for g in gaits):
        raise ValueError("dim=2 is not allowed with non-zero torsion: planar gaits have tau = 0")
    return int(dim)


def _distinct(gaits: tuple[Gait, ...]) -> None:
    ks = [g.kappa for g in gaits]
    if max(ks) == min(ks):
        raise ValueError(f"gaits={gaits!r}: the curvatures must differ (Eq. 14 divides by it)")
    rs = [g.radius for g in gaits]
    if max(rs) == min(rs):
        raise ValueError(f"gaits={gaits!r}: the helix radii must differ (Eq. 16 divides by it)")


def _start_box(value: Any, dim: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    if value is None:
        value = 10.0
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        size = checks.number("start_box", value, 0.0)
        low, high = np.zeros(3), np.full(3, size)
    else:
        pair = None
        if isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, str):
            if len(value) == 2:
                try:
                    pair = [np.asarray(x, dtype=float) for x in value]
                except (TypeError, ValueError):
                    pair = None
        if pair is None or pair[0].shape != (3,) or pair[1].shape != (3,):
            raise ValueError(
                f"start_box={value!r} is not allowed: give an edge length L (the box [0, L]^d) "
                "or a pair (low, high) of 3-vectors"
            )
        low, high = pair
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(high >= low)):
            raise ValueError(f"start_box={value!r} is not allowed: need finite low <= high")
    if dim == 2:
        low[2] = high[2] = 0.0
    return tuple(map(float, low)), tuple(map(float, high))


def _check_magnitudes(cfg: SwimmerConfig) -> None:
    """Finite products of the parameters: what would otherwise overflow to inf or NaN later."""
    vmax = max(g.v for g in cfg.gaits)
    noise = cfg.motility_noise * max(cfg.kbar, abs(cfg.taubar)) * vmax * math.sqrt(cfg.dt)
    if not noise <= MAX_ROTATION_NOISE:
        raise ValueError(
            f"motility_noise={cfg.motility_noise!r} is not allowed: it gives a rotation noise of "
            f"{noise:.3g} rad per substep; at most {MAX_ROTATION_NOISE:g} "
            f"(motility_noise <= {cfg.motility_noise * MAX_ROTATION_NOISE / noise:.3g})"
        )
    bound = cfg.c_bound
    if not (math.isfinite(bound) and bound < FLOAT32_MAX):
        raise ValueError(
            f"sensing_noise={cfg.sensing_noise!r} is not allowed: the observation bound it "
            f"implies ({bound:.3g}) does not fit the float32 observation"
        )
    # The farthest the swimmer gets from the start box in one lifespan.
    reach = float(np.max(np.abs(cfg.start_low + cfg.start_high))) + vmax * cfg.t_life
    c_max = cfg.field.magnitude_bound(reach)
    if not c_max < _C_LIMIT:
        raise ValueError(
            f"field={cfg.field.to_dict()!r} with start_box=({cfg.start_low}, {cfg.start_high}) "
            f"and t_life={cfg.t_life!r} is not allowed: the concentration reaches {c_max:.3g} "
            f"within {reach:.3g} of the origin, where the swimmer can be; at most {_C_LIMIT:g}"
        )
