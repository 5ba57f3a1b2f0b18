"""The three stochasticities of Sec. IV.C, each as its draws and its Gymnasium wrapper.

- **Decision noise** (epsilon, Eq. 12): with probability ``epsilon`` the chosen gait is replaced by
  a uniformly random one (so the other of two gaits with probability ``epsilon / 2``).
  :func:`noisy_decision` draws it; :class:`DecisionNoise` is the action wrapper; the vector
  environment's ``decision_noise`` and :func:`~microrobot_env.evaluation.evaluate`'s ``epsilon``
  draw it through :class:`~microrobot_env.engine.Swimmers`.
- **Sensing noise** (xi): each sensed value is ``c + N(0, (xi |k_c|)^2)``; :func:`sensing_error`
  draws one error, which enters the memory, the observation and R1
  (:func:`~microrobot_env.kinematics.sense`).
- **Motility noise** (sigma*): curvature and torsion white noise, ``sigma_kappa = sigma* kbar``,
  ``sigma_tau = sigma* |taubar|``; :func:`step_noise` draws the standard normals of one decision
  interval (two per substep), which the substep kernel integrates Euler-Maruyama
  (:func:`~microrobot_env.kinematics.euler_substeps`).

Sensing and motility noise live inside the physics, so :class:`SensingNoise` and
:class:`MotilityNoise` reconfigure the wrapped environment's core; each is exactly equivalent to the
``sensing_noise`` / ``motility_noise`` keyword argument of ``gym.make``. All draws come from the
environment's ``np_random``, seeded through ``reset(seed=...)``, in one fixed order per decision:
the decision noise (a uniform, and a random gait where it falls below epsilon), then the motility
normals, then the sensing error (:func:`decision_draws`). Every path that steps swimmers (the
environment, the vector environment, evaluation, the compiled training episode) draws through
these functions, so they all see the same noise for the same seed.

A new noise of the physics goes in three files: its level in
:class:`~microrobot_env.settings.EnvSettings` (the keyword and its check), its amplitude in
:class:`~microrobot_env.swimmer.SwimmerConfig`, and its draws and wrapper here, in the order of
:func:`step_noise` and :func:`episode_noise` (a fourth, :mod:`~microrobot_env.kinematics`, where
it needs a new term in the substep kernel rather than the sensing error or the per-substep
normals, :func:`motility_substeps`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # pragma: no cover
    from microrobot_env.settings import EnvSettings
    from microrobot_env.swimmer import SwimmerConfig

__all__ = [
    "DecisionNoise",
    "MotilityNoise",
    "SensingNoise",
    "decision_draws",
    "draws_per_step",
    "episode_noise",
    "motility_substeps",
    "noise_level",
    "noisy_decision",
    "sensing_error",
    "step_noise",
]


def noise_level(name: str, value: Any, upper: float | None = None) -> float:
    """``value`` as a float in ``[0, upper]`` (or ``>= 0``), else a ValueError naming ``name``."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not ok or not math.isfinite(value) or value < 0 or (upper is not None and value > upper):
        allowed = f"in [0, {upper}]" if upper is not None else "a finite number >= 0"
        raise ValueError(f"{name}={value!r} is not allowed: it must be {allowed}")
    return float(value)


# -- draws -------------------------------------------------------------------------------------


def noisy_decision(rng: np.random.Generator, action: int, epsilon: float, n_gaits: int) -> int:
    """With probability ``epsilon`` a uniformly random gait, else ``action`` (Eq. 12)."""
    if epsilon > 0.0 and rng.random() < epsilon:
        return int(rng.integers(n_gaits))
    return int(action)


_NO_NOISE = np.zeros((0, 2))


def motility_substeps(cfg: SwimmerConfig) -> int:
    """Substeps per decision that take motility normals: all of them, or 0 without motility
    noise (the kernels' noise input is then (0, 2) per decision)."""
    return cfg.n_substeps if cfg.motility_noise > 0 else 0


def draws_per_step(cfg: SwimmerConfig) -> bool:
    """Whether a decision draws anything beyond its decision noise (:func:`step_noise`)."""
    return cfg.motility_noise > 0 or cfg.sensing_noise > 0


def sensing_error(rng: np.random.Generator, cfg: SwimmerConfig) -> float:
    """One draw of the sensing error ``N(0, (xi |k_c|)^2)``; no draw when ``xi = 0``."""
    if cfg.sensing_noise > 0:
        return cfg.sensing_noise * cfg.field.k_c * rng.standard_normal()
    return 0.0


def step_noise(rng: np.random.Generator, cfg: SwimmerConfig) -> tuple[NDArray[np.float64], float]:
    """Motility normals (n_sub, 2) (or (0, 2)) and the sensing error of one decision, in order."""
    n_sub = motility_substeps(cfg)
    noise = rng.standard_normal((n_sub, 2)) if n_sub else _NO_NOISE
    return noise, sensing_error(rng, cfg)


def episode_noise(
    rng: np.random.Generator, cfg: SwimmerConfig, n: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The draws of ``n`` calls of :func:`step_noise` in one: motility normals (n, n_sub, 2)
    (or (n, 0, 2)) and sensing errors (n,). A generator's block of normals is its successive
    single draws, so one (n, 2 n_sub + 1) block leaves ``rng`` and the values as the n calls
    would (tested)."""
    n_mot = 2 * motility_substeps(cfg)
    n_sens = 1 if cfg.sensing_noise > 0 else 0
    block = rng.standard_normal((n, n_mot + n_sens)) if n_mot + n_sens else np.zeros((n, 0))
    noise = np.ascontiguousarray(block[:, :n_mot]).reshape(n, n_mot // 2, 2)
    errors = cfg.sensing_noise * cfg.field.k_c * block[:, n_mot] if n_sens else np.zeros(n)
    return noise, np.ascontiguousarray(errors)


def decision_draws(
    rng: np.random.Generator, cfg: SwimmerConfig, n: int, epsilon: float
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """The draws of ``n`` decisions in the order a step loop makes them: per decision the
    decision noise (:func:`noisy_decision`: a uniform, and a random gait where it falls below
    ``epsilon``), then :func:`step_noise`. Returns uniforms (n,) (1 where none is drawn), random
    gaits (n,), motility normals (n, n_sub or 0, 2) and sensing errors (n,)."""
    if epsilon == 0:
        noise, errors = episode_noise(rng, cfg, n)
        return np.ones(n), np.zeros(n, dtype=np.int64), noise, errors
    u, gaits = np.ones(n), np.zeros(n, dtype=np.int64)
    noise = np.zeros((n, motility_substeps(cfg), 2))
    errors = np.zeros(n)
    for k in range(n):
        u[k] = rng.random()
        if u[k] < epsilon:
            gaits[k] = rng.integers(cfg.n_gaits)
        noise_k, errors[k] = step_noise(rng, cfg)
        if noise.shape[1]:
            noise[k] = noise_k
    return u, gaits, noise, errors


# -- wrappers ----------------------------------------------------------------------------------


@runtime_checkable
class Configurable(Protocol):
    """What a noise wrapper needs of the environment it wraps (``MicroRobotChemotaxis-v0``'s
    core; declared here so that the noises need no import of the environment that draws them)."""

    settings: EnvSettings
    config: SwimmerConfig

    def configure(self, config: SwimmerConfig) -> None: ...


def _core(env: gym.Env, wrapper: str) -> Configurable:
    core = env.unwrapped
    if not isinstance(core, Configurable):
        raise ValueError(f"{wrapper} wraps MicroRobotChemotaxis-v0, not {type(core).__name__}")
    return core


def _reconfigure(core: Configurable, **changes: float) -> None:
    """New settings for the core env, validated as at construction (EnvSettings.resolve)."""
    settings = core.settings.replace(**changes)
    core.configure(settings.resolve())
    core.settings = settings


class DecisionNoise(gym.ActionWrapper, gym.utils.RecordConstructorArgs):
    """Replace the action by a uniformly random gait with probability ``epsilon``."""

    def __init__(self, env: gym.Env, epsilon: float) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, epsilon=epsilon)  # kept in env.spec
        super().__init__(env)
        self.epsilon = noise_level("epsilon", epsilon, 1.0)
        self._n = _core(env, "DecisionNoise").config.n_gaits

    def action(self, action: Any) -> int:
        if not self.action_space.contains(action):
            raise ValueError(
                f"action={action!r} is not allowed: use an integer gait index in [0, {self._n})"
            )
        return noisy_decision(self.env.unwrapped.np_random, action, self.epsilon, self._n)


class SensingNoise(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Gaussian sensing noise: each sensed value is ``c + N(0, (xi |k_c|)^2)`` (Sec. IV.C)."""

    def __init__(self, env: gym.Env, xi: float) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, xi=xi)
        super().__init__(env)
        core = _core(env, "SensingNoise")
        _reconfigure(core, sensing_noise=noise_level("xi", xi))


class MotilityNoise(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Curvature/torsion white noise of strength ``sigma*``: sigma_kappa = sigma* kbar,
    sigma_tau = sigma* |taubar|, integrated Euler-Maruyama (docs/model.md, Noise)."""

    def __init__(self, env: gym.Env, sigma: float) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, sigma=sigma)
        super().__init__(env)
        core = _core(env, "MotilityNoise")
        _reconfigure(core, motility_noise=noise_level("sigma", sigma))
