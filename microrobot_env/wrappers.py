"""Stochasticity of Sec. IV.C as wrappers: decision randomness, sensing noise, motility noise.

:class:`DecisionNoise` is a true action wrapper: with probability ``epsilon`` the chosen gait is
replaced by a uniformly random one (so the other of two gaits with probability ``epsilon / 2``,
Eq. 12). Sensing and motility noise live inside the physics (the noisy value enters the memory, the
observation and R1; the curvature noise enters every substep), so :class:`SensingNoise` and
:class:`MotilityNoise` reconfigure the wrapped environment's core; each is exactly equivalent to the
``sensing_noise`` / ``motility_noise`` keyword argument of ``gym.make``. All draws come from the
environment's ``np_random``, seeded through ``reset(seed=...)``.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from microrobot_env.env import MicroRobotChemotaxisEnv

__all__ = ["DecisionNoise", "MotilityNoise", "SensingNoise", "noisy_decision"]


def noisy_decision(rng: np.random.Generator, action: int, epsilon: float, n_gaits: int) -> int:
    """With probability ``epsilon`` a uniformly random gait, else ``action`` (Eq. 12)."""
    if epsilon > 0.0 and rng.random() < epsilon:
        return int(rng.integers(n_gaits))
    return int(action)


def _core(env: gym.Env, wrapper: str) -> MicroRobotChemotaxisEnv:
    core = env.unwrapped
    if not isinstance(core, MicroRobotChemotaxisEnv):
        raise ValueError(f"{wrapper} wraps MicroRobotChemotaxis-v0, not {type(core).__name__}")
    return core


def _level(name: str, value: Any, upper: float | None = None) -> float:
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not ok or not math.isfinite(value) or value < 0 or (upper is not None and value > upper):
        allowed = f"in [0, {upper}]" if upper is not None else "a finite number >= 0"
        raise ValueError(f"{name}={value!r} is not allowed: it must be {allowed}")
    return float(value)


def _reconfigure(core: MicroRobotChemotaxisEnv, **changes: float) -> None:
    """New settings for the core env, validated as at construction (EnvSettings.resolve)."""
    settings = core.settings.replace(**changes)
    core.configure(settings.resolve())
    core.settings = settings


class DecisionNoise(gym.ActionWrapper, gym.utils.RecordConstructorArgs):
    """Replace the action by a uniformly random gait with probability ``epsilon``."""

    def __init__(self, env: gym.Env, epsilon: float) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, epsilon=epsilon)  # kept in env.spec
        super().__init__(env)
        self.epsilon = _level("epsilon", epsilon, 1.0)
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
        _reconfigure(core, sensing_noise=_level("xi", xi))


class MotilityNoise(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Curvature/torsion white noise of strength ``sigma*``: sigma_kappa = sigma* kbar,
    sigma_tau = sigma* |taubar|, integrated Euler-Maruyama (docs/model.md, Noise)."""

    def __init__(self, env: gym.Env, sigma: float) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, sigma=sigma)
        super().__init__(env)
        core = _core(env, "MotilityNoise")
        _reconfigure(core, motility_noise=_level("sigma", sigma))
