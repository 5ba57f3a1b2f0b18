"""The fast episode loop of :class:`~microrobot_env.agents.DoubleDQN`.

For the common case (one environment, an MLP Q-network) one episode runs in a plain Python loop
over ``env.step`` with the greedy action from the numba forward pass
(:func:`~microrobot_env.agents.greedy.mlp_argmax`) on weights refreshed after every gradient step,
and its transitions are written into SB3's ``ReplayBuffer`` arrays in one slice. The episode starts
with ``reset(seed=model.episode_seed(...))`` and draws its exploration from ``model.rng``, so a
saved and resumed run gives the same result as an uninterrupted one. This module writes SB3
internals (``ReplayBuffer.pos``/``full`` and the model's counters) on purpose: it is the one place
that does.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, ConvertCallback
from stable_baselines3.common.monitor import Monitor

from microrobot_env.agents.greedy import mlp_argmax, pack_mlp
from microrobot_env.env import MicroRobotChemotaxisEnv

__all__ = ["EpisodeRecord", "is_noop_callback", "run_episode", "store_episode"]


@dataclass
class EpisodeRecord:
    """What one training episode did; handed to `DoubleDQN.episode_callback` after its update."""

    episode: int
    """1-based index of the finished episode"""
    timesteps: int
    """agent decisions so far (all episodes)"""
    length: int
    """decisions in this episode"""
    episode_return: float
    """undiscounted sum of rewards (the paper's accumulative reward)"""
    epsilon: float
    """exploration rate used in this episode"""
    gain: float
    """info['gain'] at the end of the episode (c(r_end) - c(r_start)); nan if the env has none"""
    theta_h: float
    """info['theta_h'] at the end of the episode, degrees; nan if the env has none"""
    loss: float
    """loss of the gradient step at the episode's end; nan if none was taken"""
    learning_rate: float
    """learning rate of that gradient step; nan if none was taken"""
    n_updates: int
    """gradient steps so far"""
    n_target_copies: int
    """target-network copies so far"""

    def as_dict(self) -> dict[str, float | int]:
        return dataclasses.asdict(self)


def is_noop_callback(callback: BaseCallback) -> bool:
    """True for what SB3 makes of `callback=None` (or an empty list): no per-step work needed."""
    if isinstance(callback, ConvertCallback):
        return callback.callback is None
    if isinstance(callback, CallbackList):
        return all(is_noop_callback(c) for c in callback.callbacks)
    return False


def run_episode(
    model: Any, env: Any, callback: BaseCallback, replay_buffer: ReplayBuffer
) -> tuple[int, bool]:
    """One episode with the numba greedy policy; transitions go to the buffer in one slice."""
    if model._greedy_cache is None:
        model._greedy_cache = pack_mlp(model.q_net)
    eps = model.epsilon
    model.exploration_rate = eps
    per_step_callback = not is_noop_callback(callback)

    obs, _ = env.reset(seed=model.episode_seed(model.n_episodes))
    choose = _EpsilonGreedy(model.rng, eps, int(model.action_space.n), model._greedy_cache)
    observations = [obs]
    actions: list[int] = []
    rewards: list[float] = []
    ret = 0.0
    terminated = truncated = False
    info: dict[str, Any] = {}
    step = env.step
    ok = True
    # Without per-step callbacks, all decisions but the last skip the wrappers and the info dict
    # (about a third of a decision's cost): the state advances as in step(), the Monitor gets
    # the skipped rewards before the last step goes through it, so its episode record is the same.
    direct = None if per_step_callback else _direct_stepper(env)
    if direct is not None:
        monitor, base = direct
        advance = base.advance
        for _ in range(base.config.n_decisions - base._state.decisions - 1):
            a = choose(obs)
            obs, r, _ = advance(a)
            observations.append(obs)
            actions.append(a)
            rewards.append(r)
            ret += r
        model.num_timesteps += len(actions)
        monitor.rewards.extend(rewards)
        monitor.total_steps += len(actions)
    while True:
        a = choose(obs)
        obs, r, terminated, truncated, info = step(a)
        observations.append(obs)
        actions.append(a)
        rewards.append(r)
        ret += r
        model.num_timesteps += 1
        done = terminated or truncated
        if per_step_callback:
            callback.update_locals(
                {
                    "new_obs": obs[None],
                    "rewards": np.array([r]),
                    "dones": np.array([done]),
                    "infos": [info],
                    "actions": np.array([a]),
                }
            )
            if not callback.on_step():
                ok = False
        if done or not ok:
            break
    length = len(actions)
    dones = np.zeros(length, dtype=np.float32)
    if terminated or (truncated and model.timeout_as_terminal):
        dones[-1] = 1.0
    elif not ok:
        length = 0  # an interrupted episode is not stored
    if length:
        obs_arr = np.asarray(observations, dtype=model.observation_space.dtype)
        store_episode(
            replay_buffer,
            obs_arr[:-1],
            obs_arr[1:],
            np.asarray(actions),
            np.asarray(rewards, dtype=np.float32),
            dones,
            truncated and not terminated,
        )
    if not ok:
        return len(actions), False
    if "episode" in info:
        model.ep_info_buffer.extend([info["episode"]])
    model._episode_num += 1
    model._update_current_progress_remaining(model.num_timesteps, model._total_timesteps)
    model._finish_episode(length, ret, eps, info)
    return length, True


class _EpsilonGreedy:
    """Epsilon-greedy gaits of one episode: a uniform draw below epsilon picks a random gait, else
    the numba greedy policy on the packed Q-network. Both draws come from ``rng`` in blocks of
    1024 (uniforms first, then gaits), so an episode's draws do not depend on its length."""

    CHUNK = 1024

    def __init__(self, rng: np.random.Generator, eps: float, n_actions: int, net: tuple) -> None:
        self.rng, self.eps, self.n_actions = rng, eps, n_actions
        self.params, self.layout, self.acts = net
        self._draw()

    def _draw(self) -> None:
        self.u = self.rng.random(self.CHUNK)
        self.random_actions = self.rng.integers(0, self.n_actions, size=self.CHUNK)
        self.k = 0

    def __call__(self, obs: np.ndarray) -> int:
        if self.k == self.CHUNK:
            self._draw()
        k = self.k
        self.k += 1
        if self.u[k] < self.eps:
            return int(self.random_actions[k])
        return mlp_argmax(obs, self.params, self.layout, self.acts)


_PASSIVE_WRAPPERS = (OrderEnforcing, PassiveEnvChecker)
"""Wrappers of gym.make whose step() passes the action and the results through unchanged (after
the first step, which PassiveEnvChecker checks wherever it falls)."""


def _direct_stepper(env: Any) -> tuple[Monitor, MicroRobotChemotaxisEnv] | None:
    """(Monitor, base env) if ``env`` is SB3's Monitor over gym.make's passive wrappers over a
    :class:`MicroRobotChemotaxisEnv` (the training's stack), else None: any other wrapper (decision
    noise, a user's) sees every step."""
    if type(env) is not Monitor or env.needs_reset:
        return None
    inner = env.env
    while type(inner) in _PASSIVE_WRAPPERS:
        inner = inner.env
    if type(inner) is not MicroRobotChemotaxisEnv or inner._state is None:
        return None
    return env, inner


def store_episode(buf, obs, next_obs, actions, rewards, dones, timed_out) -> None:
    """Write n transitions at buf.pos with wrap-around, as n calls of ReplayBuffer.add would."""
    n = len(actions)
    size = buf.buffer_size
    if n > size:  # only the last `size` survive a sequence of add() calls
        obs, next_obs, actions, rewards, dones = (
            x[n - size :] for x in (obs, next_obs, actions, rewards, dones)
        )
        buf.pos = (buf.pos + n - size) % size
        buf.full = True
        n = size
    idx = (buf.pos + np.arange(n)) % size
    buf.observations[idx, 0] = obs
    buf.next_observations[idx, 0] = next_obs
    buf.actions[idx, 0, 0] = actions
    buf.rewards[idx, 0] = rewards
    buf.dones[idx, 0] = dones
    buf.timeouts[idx, 0] = 0.0
    if buf.handle_timeout_termination and timed_out:
        buf.timeouts[idx[-1], 0] = 1.0
    if buf.pos + n >= size:
        buf.full = True
    buf.pos = (buf.pos + n) % size
