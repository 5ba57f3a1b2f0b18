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

Outside ``step`` and ``reset`` the adapter keeps SB3's ``VecEnv`` contract sub-environment by
sub-environment, as ``DummyVecEnv`` over ``Monitor(gym.make(...))`` environments does (tested call
by call): ``indices`` select sub-environments in ``get_attr``, ``set_attr`` and ``env_method``
(``env_method("reset", indices=[i])`` resets sub-environment ``i`` alone and returns its
``(obs, info)``); ``env_is_wrapped`` answers for the wrappers whose behaviour a sub-environment
has (``Monitor``, ``OrderEnforcing``, and ``TimeLimit`` / ``DecisionNoise`` when
``max_episode_steps`` / ``decision_noise`` are set); and the info of every finished episode
carries Monitor's ``episode`` record (``r``, ``l``, ``t``), so PPO and A2C log
``rollout/ep_rew_mean`` without a ``VecMonitor``. A ``VecMonitor`` on top replaces that record
with its own (identical but for ``t``): each episode is counted once (SB3 warns that the Monitor
statistics are overwritten).

This is the only module of the environment core that imports Stable-Baselines3.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from microrobot_env.noise import DecisionNoise
from microrobot_env.vector import MicroRobotChemotaxisVectorEnv

__all__ = ["MicroRobotChemotaxisSB3VecEnv"]


class MicroRobotChemotaxisSB3VecEnv(VecEnv):
    """``n_envs`` swimmers as an SB3 ``VecEnv``; keyword arguments as for ``gym.make`` plus
    ``decision_noise`` and ``max_episode_steps`` (see :class:`MicroRobotChemotaxisVectorEnv`).

    ``infos[i]`` holds ``"TimeLimit.truncated"`` (every step) and, on the step an episode ends,
    ``"terminal_observation"``, ``"gain"`` (``c(r_end) - c(r_start)`` of that episode) and
    ``"episode"`` (Monitor's record: return ``r``, length ``l``, seconds since construction ``t``).
    """

    #: the methods ``env_method`` can call on single sub-environments
    SUB_ENV_METHODS = ("reset", "render", "get_wrapper_attr")

    def __init__(self, n_envs: int = 1, **kwargs: Any) -> None:
        if "autoreset_mode" in kwargs:
            raise ValueError(
                f"autoreset_mode={kwargs['autoreset_mode']!r} is not allowed: an SB3 VecEnv "
                "resets finished sub-environments within the step"
            )
        self.venv = MicroRobotChemotaxisVectorEnv(n_envs, autoreset_mode="SameStep", **kwargs)
        # set_attr of single sub-environments (before VecEnv.__init__, which reads render_mode)
        self._attrs: list[dict[str, Any]] = [{} for _ in range(self.venv.num_envs)]
        super().__init__(
            self.venv.num_envs,
            self.venv.single_observation_space,
            self.venv.single_action_space,
        )
        self._actions: NDArray[np.int64] | None = None
        m = self.num_envs
        # Monitor's bookkeeping, per sub-environment
        self.t_start = time.time()
        self._returns = np.zeros(m)
        self._lengths = np.zeros(m, dtype=np.int64)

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
        self._returns[:] = 0.0
        self._lengths[:] = 0
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self) -> VecEnvStepReturn:
        # the final observations and infos only: SB3 reads no other info (most of a step's cost)
        obs, rewards, terminated, truncated, info = self.venv._step(self._actions, with_infos=False)
        dones = terminated | truncated
        self._returns += rewards  # float64 in the order Monitor sums them: the same record
        self._lengths += 1
        time_limit = (truncated & ~terminated).tolist()
        infos: list[dict[str, Any]] = [{"TimeLimit.truncated": t} for t in time_limit]
        if dones.any():
            gains = info["final_info"]["gain"]
            t = round(time.time() - self.t_start, 6)
            for i in np.flatnonzero(dones):
                infos[i]["terminal_observation"] = info["final_obs"][i]
                infos[i]["gain"] = float(gains[i])
                infos[i]["episode"] = {
                    "r": round(float(self._returns[i]), 6),
                    "l": int(self._lengths[i]),
                    "t": t,
                }
            self._returns[dones] = 0.0
            self._lengths[dones] = 0
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    # -- the sub-environments one by one ------------------------------------------------------

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        """``indices`` as a list, each checked to lie in [0, num_envs)."""
        idx = [int(i) for i in self._get_indices(indices)]
        bad = [i for i in idx if not 0 <= i < self.num_envs]
        if bad:
            raise IndexError(
                f"indices={indices!r} is not allowed: sub-environments are 0 to {self.num_envs - 1}"
            )
        return idx

    def _attr(self, i: int, name: str) -> Any:
        """Attribute ``name`` of sub-environment ``i``, as a ``gym.make`` environment has it."""
        if name in self._attrs[i]:
            return self._attrs[i][name]
        if name in ("np_random", "np_random_seed"):
            return getattr(self.venv, name)[i]
        if name in ("action_space", "observation_space"):
            return getattr(self.venv, "single_" + name)
        return getattr(self.venv, name)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The attribute of each indexed sub-environment: its own generator and seed
        (``np_random``, ``np_random_seed``), the single spaces, a value ``set_attr`` gave it,
        else the attribute all of them share (``config``, ``decision_noise``, ...)."""
        return [self._attr(i, attr_name) for i in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set the attribute on the indexed sub-environments. An attribute of the batched
        kernel (``decision_noise``, ``max_episode_steps``, ...) is shared by all of them and can
        only be set for all (``indices=None``)."""
        idx = self._indices(indices)
        if hasattr(self.venv, attr_name) and attr_name not in self._attrs[idx[0]]:
            if sorted(idx) != list(range(self.num_envs)):
                raise ValueError(
                    f"set_attr({attr_name!r}, indices={indices!r}) is not allowed: {attr_name!r} "
                    f"is shared by the {self.num_envs} sub-environments of the batched kernel; "
                    "set it for all of them (indices=None)"
                )
            setattr(self.venv, attr_name, value)
            return
        for i in idx:
            self._attrs[i][attr_name] = value

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        """Call a method of each indexed sub-environment: ``reset`` (``seed=``, ``options=``;
        returns ``(obs, info)`` as ``gym.make``'s reset, resets that sub-environment alone),
        ``render`` (``None``: no render mode) or ``get_wrapper_attr``."""
        idx = self._indices(indices)
        if method_name == "reset":
            return self._reset_some(idx, *method_args, **method_kwargs)
        if method_name == "render":
            return [None for _ in idx]
        if method_name == "get_wrapper_attr":
            return [self._attr(i, *method_args, **method_kwargs) for i in idx]
        if any(method_name in self._attrs[i] for i in idx):
            return [self._attrs[i][method_name](*method_args, **method_kwargs) for i in idx]
        raise ValueError(
            f"env_method({method_name!r}) is not allowed: the sub-environments share one batched "
            f"kernel, so only {', '.join(map(repr, self.SUB_ENV_METHODS))} act on one of them; "
            "call the methods of .venv (the MicroRobotChemotaxisVectorEnv) for all"
        )

    def _reset_some(
        self, idx: list[int], seed: int | None = None, options: dict[str, Any] | None = None
    ) -> list[tuple[NDArray[np.float32], dict[str, Any]]]:
        mask = np.zeros(self.num_envs, dtype=bool)
        mask[idx] = True
        seeds = [seed if mask[j] else None for j in range(self.num_envs)]
        obs, infos = self.venv.reset(seed=seeds, options={**(options or {}), "reset_mask": mask})
        self._returns[mask] = 0.0
        self._lengths[mask] = 0
        keys = [k for k in infos if not k.startswith("_")]
        return [(obs[i], {k: infos[k][i] for k in keys}) for i in idx]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        """Whether each indexed sub-environment behaves as one wrapped in ``wrapper_class``:
        it keeps Monitor's episode records and refuses a step before reset (``Monitor``,
        ``OrderEnforcing``), ends episodes after ``max_episode_steps`` (``TimeLimit``) and takes
        random gaits with probability ``decision_noise`` (``DecisionNoise``) when these are set."""
        stack: list[type] = [Monitor, gym.wrappers.OrderEnforcing]
        if self.venv.max_episode_steps is not None:
            stack.append(gym.wrappers.TimeLimit)
        if self.venv.decision_noise > 0:
            stack.append(DecisionNoise)
        wrapped = any(issubclass(w, wrapper_class) for w in stack)
        return [wrapped for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]
