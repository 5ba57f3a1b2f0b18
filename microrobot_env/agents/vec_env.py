"""Stable-Baselines3 ``VecEnv`` on the native vector environment, for PPO, A2C and friends.

SB3 does not take a Gymnasium ``VectorEnv``; it has its own ``VecEnv`` interface (``reset()``
returns observations only, ``step_wait()`` returns ``obs, rewards, dones, infos`` with a list of
dicts, and a finished sub-environment is reset within the same step, its last observation in
``infos[i]["terminal_observation"]``). :class:`MicroRobotChemotaxisSB3VecEnv` is that interface
around :class:`~microrobot_env.vector.MicroRobotChemotaxisVectorEnv` in ``SAME_STEP`` autoreset
mode, so all sub-environments advance in one kernel call instead of SB3's ``DummyVecEnv`` loop
over ``gym.make`` environments. Seeds set with ``seed(s)`` give sub-environment ``i`` the seed
``s + i`` at the next ``reset()``, as ``DummyVecEnv`` does, so the two produce the same episodes
(tested).

This is the only module of the environment core that imports Stable-Baselines3.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from microrobot_env.vector import MicroRobotChemotaxisVectorEnv

__all__ = ["MicroRobotChemotaxisSB3VecEnv"]


class MicroRobotChemotaxisSB3VecEnv(VecEnv):
    """``n_envs`` swimmers as an SB3 ``VecEnv``; keyword arguments as for ``gym.make`` plus
    ``decision_noise`` and ``max_episode_steps`` (see :class:`MicroRobotChemotaxisVectorEnv`).

    ``infos[i]`` holds ``"TimeLimit.truncated"`` (every step) and, on the step an episode ends,
    ``"terminal_observation"`` and ``"gain"`` (``c(r_end) - c(r_start)`` of that episode).
    """

    def __init__(self, n_envs: int = 1, **kwargs: Any) -> None:
        if "autoreset_mode" in kwargs:
            raise ValueError(
                f"autoreset_mode={kwargs['autoreset_mode']!r} is not allowed: an SB3 VecEnv "
                "resets finished sub-environments within the step"
            )
        self.venv = MicroRobotChemotaxisVectorEnv(n_envs, autoreset_mode="SameStep", **kwargs)
        super().__init__(
            self.venv.num_envs,
            self.venv.single_observation_space,
            self.venv.single_action_space,
        )
        self._actions: NDArray[np.int64] | None = None

    def reset(self) -> VecEnvObs:
        m = self.num_envs
        seeds = list(self._seeds)
        if all(not o for o in self._options):
            obs, _ = self.venv.reset(seed=seeds)
        else:  # per-environment options: one masked reset each
            for i in range(m):
                mask = np.zeros(m, dtype=bool)
                mask[i] = True
                obs, _ = self.venv.reset(
                    seed=[seeds[i] if j == i else None for j in range(m)],
                    options={**self._options[i], "reset_mask": mask},
                )
        self.reset_infos = [{} for _ in range(m)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self) -> VecEnvStepReturn:
        # the final observations and infos only: SB3 reads no other info (most of a step's cost)
        obs, rewards, terminated, truncated, info = self.venv._step(self._actions, with_infos=False)
        dones = terminated | truncated
        time_limit = (truncated & ~terminated).tolist()
        infos: list[dict[str, Any]] = [{"TimeLimit.truncated": t} for t in time_limit]
        if dones.any():
            gains = info["final_info"]["gain"]
            for i in np.flatnonzero(dones):
                infos[i]["terminal_observation"] = info["final_obs"][i]
                infos[i]["gain"] = float(gains[i])
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The attribute of the (shared) vector environment, once per index."""
        value = getattr(self.venv, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set the attribute on the vector environment (all sub-environments share it)."""
        setattr(self.venv, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        """Call the vector environment's method once per index."""
        method = getattr(self.venv, method_name)
        return [method(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        """The sub-environments are bare swimmers: wrapped by nothing."""
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]
