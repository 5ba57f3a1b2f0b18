"""A training episode's decisions as one compiled call.

:func:`run_decisions` is the inner loop of :func:`~microrobot_env.agents.dqn.rollout.run_episode` on
its compiled path: for each decision it picks the epsilon-greedy gait (:func:`epsilon_greedy`:
a pre-drawn uniform below epsilon takes the pre-drawn random gait, else the greedy gait of the
forward pass :func:`~microrobot_env.mlp.greedy_gait`, equal bit for bit to
:func:`~microrobot_env.agents.greedy.mlp_argmax` and faster), advances the environment's
state by :func:`~microrobot_env.kinematics.decision_step` (the substeps, sensing, memory,
observation and rewards of one ``env.step``) with pre-drawn motility normals and sensing errors,
and writes the transition ``(s, a, r, s', done=0)`` into SB3's ``ReplayBuffer`` arrays at the
ring position. Every random number is drawn before the call, by the same generators and in the
same order as the step-by-step loop draws them, so the two give the same episode bit for bit.
"""

from __future__ import annotations

import math
from typing import Any

from numba import njit

from microrobot_env import kinematics as kin
from microrobot_env.agents.greedy import pack_mlp
from microrobot_env.mlp import greedy_gait, kernel_mlp

__all__ = ["epsilon_greedy", "kernel_net", "run_decisions"]


def kernel_net(q_net: Any) -> tuple | None:
    """The Q-network as the kernels take it (:func:`~microrobot_env.mlp.kernel_mlp` of
    :func:`~microrobot_env.agents.greedy.pack_mlp`); None where ``pack_mlp`` gives None."""
    packed = pack_mlp(q_net)
    return None if packed is None else kernel_mlp(*packed)


@njit(cache=True)
def epsilon_greedy(obs, k, explore, eps, net):  # pragma: no cover - compiled
    """Gait of decision ``k`` of an episode: ``explore[1][k]`` if ``explore[0][k] < eps``, else
    the greedy gait of ``obs`` (n_in,) (:func:`~microrobot_env.mlp.greedy_gait`).

    explore (uniforms (m,), random gaits (m,)); net: :func:`kernel_net`.
    """
    u, random_gaits = explore
    if u[k] < eps:
        return random_gaits[k]
    params_t, layout, acts, h, s, scratch, norms = net
    return greedy_gait(obs, params_t, layout, acts, h, s, scratch, norms)


@njit(cache=True)
def run_decisions(
    state, params, reward_index, noise, sensing_errors, explore, eps, net, buffer, pos, rewards
):  # pragma: no cover - compiled
    """Decisions ``0 .. n-1`` of an episode (n = len(rewards)), from the state
    (frame (4, 3), work (11 + 2 N_T,), obs (2 N_T,) float32), updated in place.

    params, reward_index: the env's model vector (``kinematics.pack_params``) and the index of its
    reward in ``work``; noise (>= n, n_sub, 2) or (>= n, 0, 2) and sensing_errors (>= n,): the
    draws of :func:`~microrobot_env.noise.episode_noise`; explore, eps, net: as
    :func:`epsilon_greedy`; buffer (observations (size, 2 N_T), next_observations, actions
    (size,), rewards (size,), dones (size,), timeouts (size,)): SB3's ``ReplayBuffer`` arrays
    without their env axis, written at ``(pos + i) % size``; rewards (n,) float64 receives the
    rewards. Returns ``(done, ret, gait)``: decisions made, their undiscounted return (summed in
    order) and the last gait. A non-finite reward stops the loop after its decision (``done``
    counts it) without writing it to the buffer.
    """
    frame, work, obs = state
    b_obs, b_next, b_act, b_rew, b_done, b_timeout = buffer
    size = b_obs.shape[0]
    traj = frame[:0]  # (0, 3): record no trajectory
    ret = 0.0
    gait = -1
    for i in range(rewards.shape[0]):
        gait = epsilon_greedy(obs, i, explore, eps, net)
        j = (pos + i) % size
        for d in range(obs.shape[0]):
            b_obs[j, d] = obs[d]
        kin.decision_step(frame, work, obs, params, gait, noise[i], sensing_errors[i], traj, 1)
        r = work[reward_index]
        rewards[i] = r
        if not math.isfinite(r):
            return i + 1, ret, gait
        ret += r
        for d in range(obs.shape[0]):
            b_next[j, d] = obs[d]
        b_act[j] = gait
        b_rew[j] = r
        b_done[j] = 0.0
        b_timeout[j] = 0.0
    return rewards.shape[0], ret, gait
