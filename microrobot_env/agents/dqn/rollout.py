"""The episode loop of :class:`~microrobot_env.agents.DoubleDQN` (one environment, an MLP
Q-network).

An episode starts with ``reset(seed=model.episode_seed(...))`` and draws its exploration from
``model.rng``, so a saved and resumed run gives the same result as an uninterrupted one. It then
takes one of two paths, which train bit for bit the same (weights, replay buffer, episode
records, the Monitor's statistics; tested):

- compiled (``model.rollout_path == "compiled"``): when the env is SB3's ``Monitor`` over
  ``gym.make``'s pass-through wrappers over the base env (no render mode) and no callback needs
  every step, all decisions but the last run in one numba call
  (:func:`~microrobot_env.agents.dqn.episode_kernel.run_decisions`: epsilon-greedy draw, greedy
  forward pass, env physics, replay-buffer writes), and the last decision goes through
  ``env.step`` and every wrapper, so the Monitor, the info dict and the truncation are what they
  are on the step path;
- step (``"step"``): any other wrapper (decision noise, a user's) or a per-step callback: every
  decision goes through ``env.step`` with the numba greedy action, and the callback's
  ``on_step()`` runs after each; the episode's transitions are written in one slice at its end.

The greedy action is the numba forward pass (:func:`~microrobot_env.mlp.greedy_gait`, equal bit
for bit to :func:`~microrobot_env.agents.greedy.mlp_argmax`) on weights refreshed after every
gradient step. The loop reads and writes the agent only through its public methods and counters
(``episode_net``, ``episode_seed``, ``rng``, ``num_timesteps``, ``end_episode``), and the env
through its public state (``state``, ``swimmers``, ``non_finite_error``). Two things of SB3 it
writes, on purpose and only here, as SB3 has no method for them: the replay buffer's ring
(``ReplayBuffer.pos``/``full``, as ``add`` moves them) and, on the compiled path, the Monitor's
``rewards`` and ``total_steps`` for the decisions that did not pass through ``Monitor.step``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, ConvertCallback
from stable_baselines3.common.monitor import Monitor

from microrobot_env.agents.dqn.episode_kernel import epsilon_greedy, run_decisions
from microrobot_env.env import MicroRobotChemotaxisEnv
from microrobot_env.noise import episode_noise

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
    """One episode with the numba greedy policy; see the module docstring for its two paths."""
    net = model.episode_net()
    eps = model.epsilon
    model.exploration_rate = eps
    per_step_callback = not is_noop_callback(callback)

    obs, _ = env.reset(seed=model.episode_seed(model.n_episodes))
    choose = _EpsilonGreedy(model.rng, eps, int(model.action_space.n), net)
    observations = [obs]
    actions: list[int] = []
    rewards: list[float] = []
    ret = 0.0
    terminated = truncated = False
    info: dict[str, Any] = {}
    step = env.step
    ok = True
    n_compiled = 0
    stack = None if per_step_callback else _compiled_stack(env)
    model.rollout_path = "step" if stack is None else "compiled"
    if stack is not None:
        n_compiled, ret = _compiled_decisions(model, *stack, choose, replay_buffer)
        observations = [stack[1].state.obs.copy()]
    while True:
        a = choose(observations[-1])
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
    length += n_compiled
    model.end_episode(length, ret, eps, info)
    return length, True


def _compiled_decisions(
    model: Any,
    monitor: Monitor,
    base: MicroRobotChemotaxisEnv,
    choose: _EpsilonGreedy,
    buf: ReplayBuffer,
) -> tuple[int, float]:
    """All but the last decision of the episode just reset, in one call of
    :func:`~microrobot_env.agents.dqn.episode_kernel.run_decisions`; returns (decisions, return).

    The draws are those of the step path, in its order: exploration from ``model.rng`` in
    blocks of 1024 (``choose``), motility normals and sensing errors from the env's generator
    as ``env.step`` draws them (:func:`~microrobot_env.noise.episode_noise`). The state
    advances as ``advance()`` would advance it, the transitions go into the buffer's ring, and
    the Monitor gets the rewards, so that the last decision through ``env.step`` closes the
    episode record as on the step path."""
    s, cfg = base.state, base.config
    n = max(0, cfg.n_decisions - s.decisions - 1)
    choose.reserve(n + 1)
    noise, errors = episode_noise(base.np_random, cfg, n)
    rewards = np.empty(n)
    arrays = (
        buf.observations[:, 0],
        buf.next_observations[:, 0],
        buf.actions[:, 0, 0],
        buf.rewards[:, 0],
        buf.dones[:, 0],
        buf.timeouts[:, 0],
    )
    done, ret, gait = run_decisions(
        (s.frame, s.work, s.obs),
        base.swimmers.params,
        base.swimmers.reward_index,
        noise,
        errors,
        choose.explore,
        choose.eps,
        choose.net,
        arrays,
        buf.pos,
        rewards,
    )
    base.swimmers.advanced(0, done, int(gait))
    if done:
        if not math.isfinite(rewards[done - 1]):
            raise base.non_finite_error(float(rewards[done - 1]))
    choose.k = n
    advance_ring(buf, n)
    model.num_timesteps += n
    monitor.rewards.extend(rewards.tolist())
    monitor.total_steps += n
    return n, ret


class _EpsilonGreedy:
    """Epsilon-greedy gaits of one episode (:func:`~microrobot_env.agents.dqn.episode_kernel.
    epsilon_greedy`) on pre-drawn exploration: uniforms and random gaits come from ``rng`` in
    blocks of 1024 (uniforms first, then gaits), a block drawn when the episode reaches it (or
    :meth:`reserve` says it will), so an episode's draws do not depend on its length."""

    CHUNK = 1024

    def __init__(self, rng: np.random.Generator, eps: float, n_actions: int, net: tuple) -> None:
        self.rng, self.eps, self.n_actions, self.net = rng, eps, n_actions, net
        self.explore = (np.empty(0), np.empty(0, dtype=np.int64))
        self.k = 0
        self.reserve(1)

    def reserve(self, n: int) -> None:
        """Draw blocks until decisions ``0 .. n-1`` have their draws."""
        u, gaits = self.explore
        while len(u) < n:
            u = np.concatenate([u, self.rng.random(self.CHUNK)])
            gaits = np.concatenate([gaits, self.rng.integers(0, self.n_actions, size=self.CHUNK)])
        self.explore = (u, gaits)

    def __call__(self, obs: np.ndarray) -> int:
        self.reserve(self.k + 1)
        a = epsilon_greedy(obs, self.k, self.explore, self.eps, self.net)
        self.k += 1
        return int(a)


_PASSIVE_WRAPPERS = (OrderEnforcing, PassiveEnvChecker)
"""Wrappers of gym.make whose step() passes the action and the results through unchanged (after
the first step, which PassiveEnvChecker checks wherever it falls)."""


def _compiled_stack(env: Any) -> tuple[Monitor, MicroRobotChemotaxisEnv] | None:
    """(Monitor, base env) if ``env`` is SB3's Monitor over gym.make's passive wrappers over a
    :class:`MicroRobotChemotaxisEnv` that records no path (the training's stack), else None: any
    other wrapper (decision noise, a user's) or a render mode sees every step."""
    if type(env) is not Monitor or env.needs_reset:
        return None
    inner = env.env
    while type(inner) in _PASSIVE_WRAPPERS:
        inner = inner.env
    if type(inner) is not MicroRobotChemotaxisEnv or inner.state is None or inner.render_mode:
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
    advance_ring(buf, n)


def advance_ring(buf: ReplayBuffer, n: int) -> None:
    """Move the buffer's write position past ``n`` transitions written at ``buf.pos``."""
    size = buf.buffer_size
    if buf.pos + n >= size:
        buf.full = True
    buf.pos = (buf.pos + n) % size
