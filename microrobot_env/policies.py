"""Reference strategies with Stable-Baselines3's ``predict`` signature.

Each policy is built from the environment it will act in and computes its action from the
observation alone (Eqs. 13-14), for one observation (2 N_T,) or a batch (m, 2 N_T), so the same
evaluation code runs these and trained SB3 models alike.

- :class:`Shortsighted` (Algorithm 1): if the newest concentration is the memory's maximum (ties
  count as maximum) switch to the gait with the smaller helix radius; else if it is the minimum,
  to the larger radius; else keep the gait.
- :class:`Alternating`: switch gait every ``N_T / 2`` decisions (every ``N_T DeltaT / 2``), read
  from the run length of the current curvature in the memory; cycles through the gaits in order.
- :class:`RandomGait` and :class:`ConstantGait`: controls.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from microrobot_env.swimmer import SwimmerConfig

__all__ = ["Alternating", "ConstantGait", "RandomGait", "Shortsighted"]


def _config(env: gym.Env | SwimmerConfig) -> SwimmerConfig:
    if isinstance(env, SwimmerConfig):
        return env
    cfg = getattr(env.unwrapped, "config", None)
    if not isinstance(cfg, SwimmerConfig):
        raise ValueError(f"env={env!r} is not allowed: build policies from MicroRobotChemotaxis-v0")
    return cfg


class _Policy:
    """Common part: batch handling and the gait of the newest memory entry."""

    def __init__(self, env: gym.Env | SwimmerConfig) -> None:
        self.config = _config(env)
        self.n_memory = self.config.n_memory
        self._kappa_star = self.config.kappa_star

    def _batch(self, observation: Any) -> tuple[NDArray[np.float32], bool]:
        obs = np.asarray(observation, dtype=np.float32)
        width = 2 * self.n_memory
        if obs.shape[-1:] != (width,) or obs.ndim not in (1, 2):
            raise ValueError(
                f"observation of shape {obs.shape} is not allowed: "
                f"expected ({width},) or (m, {width})"
            )
        return obs.reshape(-1, width), obs.ndim == 1

    def gaits_in_memory(self, obs: NDArray[np.float32]) -> NDArray[np.int64]:
        """(m, N_T) gait indices of the memory entries, from kappa* (nearest gait)."""
        kstar = obs[:, 1::2]
        return np.argmin(np.abs(kstar[..., None] - self._kappa_star), axis=-1)

    def _act(self, obs: NDArray[np.float32]) -> NDArray[np.int64]:
        raise NotImplementedError

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.int64], Any]:
        """SB3's signature: returns ``(actions, state)``; actions of shape () or (m,)."""
        obs, single = self._batch(observation)
        actions = self._act(obs)
        return (actions[0] if single else actions), state


class Shortsighted(_Policy):
    """Algorithm 1 of the paper."""

    def __init__(self, env: gym.Env | SwimmerConfig) -> None:
        super().__init__(env)
        radii = np.array([g.radius for g in self.config.gaits])
        self.small_radius = int(np.argmin(radii))
        self.large_radius = int(np.argmax(radii))

    def _act(self, obs: NDArray[np.float32]) -> NDArray[np.int64]:
        c = obs[:, 0::2]
        newest = c[:, 0]
        current = self.gaits_in_memory(obs)[:, 0]
        return np.where(
            newest >= c.max(axis=1),
            self.small_radius,
            np.where(newest <= c.min(axis=1), self.large_radius, current),
        ).astype(np.int64)


class Alternating(_Policy):
    """Switch to the next gait after ``max(1, round(N_T / 2))`` intervals with the same gait."""

    def __init__(self, env: gym.Env | SwimmerConfig) -> None:
        super().__init__(env)
        self.period = max(1, int(round(self.n_memory / 2)))

    def _act(self, obs: NDArray[np.float32]) -> NDArray[np.int64]:
        gaits = self.gaits_in_memory(obs)
        current = gaits[:, 0]
        run = np.all(gaits[:, : self.period] == current[:, None], axis=1)
        return np.where(run, (current + 1) % self.config.n_gaits, current).astype(np.int64)


class RandomGait(_Policy):
    """Uniformly random gaits from its own seeded generator."""

    def __init__(self, env: gym.Env | SwimmerConfig, seed: int | None = None) -> None:
        super().__init__(env)
        self.rng = np.random.default_rng(seed)

    def _act(self, obs: NDArray[np.float32]) -> NDArray[np.int64]:
        return self.rng.integers(self.config.n_gaits, size=obs.shape[0]).astype(np.int64)


class ConstantGait(_Policy):
    """Always the same gait."""

    def __init__(self, env: gym.Env | SwimmerConfig, gait: int = 0) -> None:
        super().__init__(env)
        if (
            isinstance(gait, bool)
            or not isinstance(gait, (int, np.integer))
            or not (0 <= gait < self.config.n_gaits)
        ):
            raise ValueError(
                f"gait={gait!r} is not allowed: use an integer in [0, {self.config.n_gaits})"
            )
        self.gait = int(gait)

    def _act(self, obs: NDArray[np.float32]) -> NDArray[np.int64]:
        return np.full(obs.shape[0], self.gait, dtype=np.int64)
