"""Double DQN on Stable-Baselines3, with the training protocol of Mo et al. (2023), Table III.

`DoubleDQN` subclasses `stable_baselines3.DQN` and changes three things:

1. `train()` computes the double-Q target of Eq. 10: the online network picks the next action, the
   target network evaluates it (SB3's DQN uses the target network for both). The loss is the paper's
   mean squared error (Eq. 11) or SB3's Huber loss; gradient clipping is optional.
2. The schedules are counted in episodes and gradient steps and owned by the agent, so nothing of
   SB3's per-step machinery overwrites them (SB3's `_on_step` resets `exploration_rate` from its own
   schedule after every step, so a callback that sets epsilon has no effect): epsilon
   `max(eps_min, eps0 * decay^episode)` fixed at the start of each episode, learning rate
   `lr0 / (1 + decay k)` at gradient step `k` (Keras' `InverseTimeDecay`), a hard target copy every
   `target_update_episodes` episodes. The schedules are small picklable objects and the counters are
   plain attributes, so `save()`/`load()` keep them.
3. A fast episode loop replaces SB3's `collect_rollouts` for the common case (one environment, an
   MLP Q-network): the greedy action comes from a numba forward pass over a flat copy of the torch
   weights (refreshed at the start of every episode, i.e. after every gradient step), and the
   episode's transitions are written into SB3's `ReplayBuffer` arrays in one slice. Each episode
   starts with `reset(seed=...)` from a seed derived from the agent's seed and the episode index,
   and exploration and minibatch draws come from a generator stored with the model, so a run that is
   saved at an episode boundary and resumed gives the same result as an uninterrupted one.

`paper_protocol(reward=...)` returns the keyword arguments of SPEC section 7 (Table III).
The end of an episode (the end of the lifespan, `truncated=True`) is stored as terminal
(`timeout_as_terminal=True`): the target does not bootstrap past the lifespan. This is what
SB3's `ReplayBuffer(handle_timeout_termination=False)` does; the fallback path sets that.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import torch as th
from gymnasium import spaces
from numba import njit
from numpy.typing import NDArray
from stable_baselines3 import DQN
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, ConvertCallback
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.common.type_aliases import RolloutReturn, TrainFreq
from stable_baselines3.common.utils import polyak_update
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv
from torch import nn
from torch.nn import functional as F

__all__ = [
    "DoubleDQN",
    "EpisodeRecord",
    "ExponentialEpsilon",
    "GreedyPolicy",
    "InverseTimeDecay",
    "double_q_target",
    "paper_protocol",
]

LOSSES = ("mse", "huber")
_ACTIVATIONS: dict[type[nn.Module], int] = {nn.Tanh: 0, nn.ReLU: 1, nn.Identity: 2}


# --------------------------------------------------------------------------------------------------
# Schedules (picklable, so they travel inside model.zip)
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ExponentialEpsilon:
    """Exploration rate of episode `e` (0-based): `max(minimum, initial * decay**e)` (Table III)."""

    initial: float = 1.0
    """epsilon of the first episode"""
    decay: float = 0.998
    """factor per episode"""
    minimum: float = 0.1
    """floor (epsilon_min)"""

    def __post_init__(self) -> None:
        for name, lo, hi in (("initial", 0.0, 1.0), ("decay", 0.0, 1.0), ("minimum", 0.0, 1.0)):
            value = getattr(self, name)
            if not lo <= value <= hi:
                raise ValueError(f"ExponentialEpsilon.{name}={value!r}: must lie in [{lo}, {hi}]")

    def __call__(self, episode: int) -> float:
        return max(self.minimum, self.initial * self.decay**episode)


@dataclass(frozen=True)
class InverseTimeDecay:
    """Learning rate at gradient step `k` (0-based): `initial / (1 + rate * k)`.

    Keras' `InverseTimeDecay(initial, decay_steps=1, decay_rate=rate)`, the "learning-rate decay
    0.1" of Table III read per gradient step (SPEC section 7).
    """

    initial: float = 0.01
    """learning rate of the first gradient step"""
    rate: float = 0.1
    """decay rate per gradient step"""

    def __post_init__(self) -> None:
        if not self.initial > 0.0:
            raise ValueError(f"InverseTimeDecay.initial={self.initial!r}: must be > 0")
        if not self.rate >= 0.0:
            raise ValueError(f"InverseTimeDecay.rate={self.rate!r}: must be >= 0")

    def __call__(self, step: int) -> float:
        return self.initial / (1.0 + self.rate * step)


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


# --------------------------------------------------------------------------------------------------
# Numba forward pass of an MLP Q-network
# --------------------------------------------------------------------------------------------------
@njit(cache=True)
def _mlp_forward(x, params, layout, acts):  # pragma: no cover - compiled
    """Q-values of one observation.

    x (n_in,) observation; params flat float64 holding, per layer, W (n_out, n_in) row-major then
    b (n_out,); layout (L, 3) int64 rows (n_in, n_out, offset); acts (L,) 0 tanh, 1 relu, 2 linear.
    Returns (n_actions,) float64.
    """
    h = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        h[i] = x[i]
    for layer in range(layout.shape[0]):
        n_in = layout[layer, 0]
        n_out = layout[layer, 1]
        off = layout[layer, 2]
        boff = off + n_in * n_out
        out = np.empty(n_out)
        for j in range(n_out):
            s = params[boff + j]
            row = off + j * n_in
            for i in range(n_in):
                s += params[row + i] * h[i]
            a = acts[layer]
            if a == 0:
                s = math.tanh(s)
            elif a == 1:
                s = max(s, 0.0)
            out[j] = s
        h = out
    return h


@njit(cache=True)
def _mlp_argmax(x, params, layout, acts):  # pragma: no cover - compiled
    """Greedy action (first maximum, as torch.argmax) of one observation x (n_in,)."""
    q = _mlp_forward(x, params, layout, acts)
    best = 0
    for j in range(1, q.shape[0]):
        if q[j] > q[best]:
            best = j
    return best


@njit(cache=True)
def _mlp_argmax_batch(x, params, layout, acts):  # pragma: no cover - compiled
    """Greedy actions (m,) of a batch of observations x (m, n_in)."""
    out = np.empty(x.shape[0], dtype=np.int64)
    for i in range(x.shape[0]):
        out[i] = _mlp_argmax(x[i], params, layout, acts)
    return out


def _pack_mlp(q_net: nn.Module) -> tuple[NDArray, NDArray, NDArray] | None:
    """Flat float64 copy of an SB3 QNetwork's MLP for the numba forward pass, or None if the
    network is not a plain Sequential of Linear layers and tanh/relu/identity activations on a
    flattened observation."""
    if not isinstance(getattr(q_net, "features_extractor", None), FlattenExtractor):
        return None
    seq = getattr(q_net, "q_net", None)
    if not isinstance(seq, nn.Sequential):
        return None
    chunks, layout, acts = [], [], []
    offset = 0
    for module in seq:
        if isinstance(module, nn.Linear):
            w = module.weight.detach().cpu().double().numpy()
            b = (
                module.bias.detach().cpu().double().numpy()
                if module.bias is not None
                else np.zeros(w.shape[0])
            )
            chunks += [w.ravel(), b]
            layout.append((w.shape[1], w.shape[0], offset))
            acts.append(2)
            offset += w.size + b.size
        elif type(module) in _ACTIVATIONS and acts:
            if acts[-1] != 2:
                return None
            acts[-1] = _ACTIVATIONS[type(module)]
        else:
            return None
    if not layout:
        return None
    return (
        np.concatenate(chunks),
        np.asarray(layout, dtype=np.int64),
        np.asarray(acts, dtype=np.int64),
    )


class GreedyPolicy:
    """A frozen greedy copy of a `DoubleDQN`'s Q-network, with SB3's `predict` signature.

    For fast testing of a trained model (numba forward pass instead of torch); `model.predict`
    gives the same actions up to float rounding at exact ties.
    """

    def __init__(self, model: DoubleDQN) -> None:
        packed = _pack_mlp(model.q_net)
        if packed is None:
            raise ValueError("GreedyPolicy: the Q-network is not a plain MLP on a flat observation")
        self._params, self._layout, self._acts = packed
        self.observation_space = model.observation_space
        self.action_space = model.action_space

    def q_values(self, observation: NDArray) -> NDArray[np.float64]:
        """Q-values (n_actions,) of one observation."""
        obs = np.asarray(observation, dtype=np.float64).reshape(-1)
        return _mlp_forward(obs, self._params, self._layout, self._acts)

    def predict(
        self,
        observation: NDArray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray, None]:
        obs = np.asarray(observation, dtype=np.float64)
        if obs.ndim == 1:
            return np.asarray(_mlp_argmax(obs, self._params, self._layout, self._acts)), None
        obs = np.ascontiguousarray(obs.reshape(-1, obs.shape[-1]))
        return _mlp_argmax_batch(obs, self._params, self._layout, self._acts), None


# --------------------------------------------------------------------------------------------------
# The double-Q target (Eq. 10)
# --------------------------------------------------------------------------------------------------
def double_q_target(
    q_online_next: th.Tensor,
    q_target_next: th.Tensor,
    rewards: th.Tensor,
    dones: th.Tensor,
    gamma: float,
) -> th.Tensor:
    """`r + gamma (1 - done) Q^-(s', argmax_a Q(s', a))`, Eq. 10.

    q_online_next, q_target_next (B, n_actions); rewards, dones (B, 1). Returns (B, 1).
    """
    next_actions = q_online_next.argmax(dim=1, keepdim=True)
    next_q = th.gather(q_target_next, dim=1, index=next_actions)
    return rewards + (1.0 - dones) * gamma * next_q


# --------------------------------------------------------------------------------------------------
# The agent
# --------------------------------------------------------------------------------------------------
class DoubleDQN(DQN):
    """Double DQN (van Hasselt et al. 2016) with episode-based schedules; see the module docstring.

    :param loss: "mse" (the paper, Eq. 11) or "huber" (SB3's default).
    :param epsilon_schedule: exploration rate per episode; replaces SB3's exploration_* arguments.
    :param lr_decay: inverse-time decay rate per gradient step,
        `lr_k = learning_rate / (1 + lr_decay k)`; `learning_rate` must be a float here.
    :param target_update_episodes: hard-copy the target network every this many episodes
        (replaces SB3's step-based `target_update_interval`).
    :param sample_without_replacement: draw the minibatch of `min(buffer size, batch_size)` distinct
        transitions (as Python's `random.sample` in the paper's Keras code); SB3 draws with
        replacement.
    :param timeout_as_terminal: store the end of the lifespan (`truncated`) as terminal (no
        bootstrap).
    :param fast_rollout: use the numba episode loop when the setup allows it (one env, MLP).
    :param max_grad_norm: gradient-norm clip; None for none (the paper).
    Other arguments are SB3 DQN's. `train_freq` defaults to one episode and `gradient_steps` to 1.
    """

    policy_aliases: ClassVar = DQN.policy_aliases

    def __init__(
        self,
        policy: str | type = "MlpPolicy",
        env: Any = None,
        learning_rate: float = 1e-2,
        *,
        lr_decay: float = 0.0,
        loss: str = "mse",
        epsilon_schedule: ExponentialEpsilon | Callable[[int], float] | None = None,
        target_update_episodes: int = 25,
        sample_without_replacement: bool = True,
        timeout_as_terminal: bool = True,
        fast_rollout: bool = True,
        buffer_size: int = 10_000,
        batch_size: int = 128,
        gamma: float = 0.9,
        tau: float = 1.0,
        train_freq: int | tuple[int, str] = (1, "episode"),
        gradient_steps: int = 1,
        learning_starts: int = 0,
        max_grad_norm: float | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        seed: int | None = None,
        **kwargs: Any,
    ) -> None:
        if loss not in LOSSES:
            raise ValueError(f"loss={loss!r}: must be one of {LOSSES}")
        if not isinstance(learning_rate, int | float) or learning_rate <= 0:
            raise ValueError(f"learning_rate={learning_rate!r}: must be a positive float")
        if int(target_update_episodes) < 1:
            raise ValueError(f"target_update_episodes={target_update_episodes!r}: must be >= 1")
        if int(batch_size) < 1:
            raise ValueError(f"batch_size={batch_size!r}: must be >= 1")
        for name in ("exploration_fraction", "exploration_initial_eps", "exploration_final_eps"):
            if name in kwargs:
                raise ValueError(f"{name}: DoubleDQN takes epsilon_schedule instead")
        self.loss = loss
        self.lr_schedule_steps = InverseTimeDecay(float(learning_rate), float(lr_decay))
        self.epsilon_schedule = epsilon_schedule or ExponentialEpsilon()
        self.target_update_episodes = int(target_update_episodes)
        self.sample_without_replacement = bool(sample_without_replacement)
        self.timeout_as_terminal = bool(timeout_as_terminal)
        self.fast_rollout = bool(fast_rollout)
        # Lifetime counters; SB3 resets _episode_num on learn(reset_num_timesteps=True), these stay.
        self.n_episodes = 0
        self.n_target_copies = 0
        self._episodes_at_last_copy = 0
        self._max_episodes: int | None = None
        # Seeds of episode resets and the generator of exploration and minibatch draws.
        self.seed_entropy = int(seed) if seed is not None else int(np.random.SeedSequence().entropy)
        self.rng = np.random.default_rng([self.seed_entropy, 1])
        self.last_loss = math.nan
        self.last_learning_rate = math.nan
        self._pending: dict[str, Any] | None = None
        self.episode_callback: Callable[[EpisodeRecord], None] | None = None
        self._greedy_cache: tuple[NDArray, NDArray, NDArray] | None = None
        rb_kwargs = dict(replay_buffer_kwargs or {})
        rb_kwargs.setdefault("handle_timeout_termination", not timeout_as_terminal)
        super().__init__(
            policy,
            env,
            learning_rate=float(learning_rate),
            buffer_size=buffer_size,
            batch_size=batch_size,
            gamma=gamma,
            tau=tau,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            learning_starts=learning_starts,
            max_grad_norm=math.inf if max_grad_norm is None else max_grad_norm,
            replay_buffer_kwargs=rb_kwargs,
            seed=seed,
            **kwargs,
        )

    # ---- persistence --------------------------------------------------------------------------
    def _excluded_save_params(self) -> list[str]:
        # _max_episodes is the stop of a learn_episodes() call in progress, not model state.
        return [
            *super()._excluded_save_params(),
            "episode_callback",
            "_greedy_cache",
            "_max_episodes",
        ]

    # ---- schedules ------------------------------------------------------------------------------
    @property
    def epsilon(self) -> float:
        """Exploration rate of the next (or current) episode."""
        return float(self.epsilon_schedule(self.n_episodes))

    def _update_learning_rate(self, optimizers: Any) -> None:
        lr = self.lr_schedule_steps(self._n_updates)
        self.last_learning_rate = lr
        self.logger.record("train/learning_rate", lr)
        for optimizer in optimizers if isinstance(optimizers, list) else [optimizers]:
            for group in optimizer.param_groups:
                group["lr"] = lr

    def _on_step(self) -> None:
        # SB3's DQN would update the target network every N steps and overwrite exploration_rate
        # from its linear schedule here; both are episode-based in this class.
        self._n_calls += 1

    def _maybe_copy_target(self) -> None:
        if self.n_episodes - self._episodes_at_last_copy >= self.target_update_episodes:
            polyak_update(self.q_net.parameters(), self.q_net_target.parameters(), self.tau)
            polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)
            self._episodes_at_last_copy = self.n_episodes
            self.n_target_copies += 1

    # ---- training -----------------------------------------------------------------------------
    def learn_episodes(
        self,
        total_episodes: int,
        callback: Any = None,
        log_interval: int | None = None,
        tb_log_name: str = "DoubleDQN",
    ) -> DoubleDQN:
        """Train until the agent's lifetime episode count reaches `total_episodes`.

        A model loaded from a checkpoint after `k` episodes trains the remaining `total - k`.
        """
        if int(total_episodes) < 0:
            raise ValueError(f"total_episodes={total_episodes!r}: must be >= 0")
        self._max_episodes = int(total_episodes)
        try:
            if self.n_episodes < self._max_episodes:
                self.learn(
                    total_timesteps=2**62,
                    callback=callback,
                    log_interval=log_interval,
                    tb_log_name=tb_log_name,
                    reset_num_timesteps=self.num_timesteps == 0,
                )
        finally:
            self._max_episodes = None
        return self

    def train(self, gradient_steps: int, batch_size: int = 128) -> None:
        """Gradient steps on the double-Q target, then the episode-based target copy and record."""
        self.policy.set_training_mode(True)
        losses = []
        for _ in range(gradient_steps):
            self._update_learning_rate(self.policy.optimizer)
            n = self.replay_buffer.size()
            if n == 0:
                break
            size = min(n, batch_size)
            if self.sample_without_replacement:
                inds = self.rng.choice(n, size=size, replace=False)
            else:
                inds = self.rng.integers(0, n, size=size)
            data = self.replay_buffer._get_samples(inds, env=self._vec_normalize_env)
            with th.no_grad():
                target = double_q_target(
                    self.q_net(data.next_observations),
                    self.q_net_target(data.next_observations),
                    data.rewards,
                    data.dones,
                    self.gamma,
                )
            current = th.gather(self.q_net(data.observations), dim=1, index=data.actions.long())
            if self.loss == "mse":
                loss = F.mse_loss(current, target)
            else:
                loss = F.smooth_l1_loss(current, target)
            self.policy.optimizer.zero_grad()
            loss.backward()
            if math.isfinite(self.max_grad_norm):
                th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()
            self._n_updates += 1
            losses.append(loss.item())
        self.last_loss = float(np.mean(losses)) if losses else math.nan
        self._greedy_cache = None
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", self.last_loss)
        self._maybe_copy_target()
        self._emit_record()

    def _emit_record(self) -> None:
        if self._pending is None:
            return
        rec = EpisodeRecord(
            **self._pending,
            loss=self.last_loss,
            learning_rate=self.last_learning_rate,
            n_updates=self._n_updates,
            n_target_copies=self.n_target_copies,
        )
        self._pending = None
        if self.episode_callback is not None:
            self.episode_callback(rec)

    def _finish_episode(self, length: int, ret: float, eps: float, info: dict[str, Any]) -> None:
        self.n_episodes += 1
        self._pending = dict(
            episode=self.n_episodes,
            timesteps=self.num_timesteps,
            length=length,
            episode_return=ret,
            epsilon=eps,
            gain=float(info.get("gain", math.nan)),
            theta_h=float(info.get("theta_h", math.nan)),
        )
        if self.gradient_steps == 0:
            # No train() call will follow: do the episode-end bookkeeping here.
            self._maybe_copy_target()
            self.last_loss = self.last_learning_rate = math.nan
            self._emit_record()

    def episode_seed(self, episode: int) -> int:
        """Seed of the reset that starts lifetime episode `episode` (0-based)."""
        return int(np.random.SeedSequence([self.seed_entropy, 0, episode]).generate_state(1)[0])

    def _fast_path_ok(self, env: VecEnv, train_freq: TrainFreq) -> bool:
        return (
            self.fast_rollout
            and isinstance(env, DummyVecEnv)
            and env.num_envs == 1
            and self._vec_normalize_env is None
            and type(self.replay_buffer) is ReplayBuffer
            and not self.replay_buffer.optimize_memory_usage
            and isinstance(self.observation_space, spaces.Box)
            and len(self.observation_space.shape) == 1
            and train_freq.unit.value == "episode"
            and _pack_mlp(self.q_net) is not None
        )

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        train_freq: TrainFreq,
        replay_buffer: ReplayBuffer,
        action_noise: Any = None,
        learning_starts: int = 0,
        log_interval: int | None = None,
    ) -> RolloutReturn:
        if self._max_episodes is not None and self.n_episodes >= self._max_episodes:
            return RolloutReturn(0, 0, continue_training=False)
        if not self._fast_path_ok(env, train_freq):
            return self._collect_sb3(
                env,
                callback,
                train_freq,
                replay_buffer,
                action_noise,
                learning_starts,
                log_interval,
            )
        callback.on_rollout_start()
        steps = 0
        for _ in range(train_freq.frequency):
            n, ok = self._run_episode(env.envs[0], callback, replay_buffer)
            steps += n
            if not ok:
                return RolloutReturn(steps, 0, continue_training=False)
            if self._max_episodes is not None and self.n_episodes >= self._max_episodes:
                break
        callback.on_rollout_end()
        return RolloutReturn(steps, train_freq.frequency, continue_training=True)

    def _collect_sb3(self, env, callback, train_freq, replay_buffer, *args: Any) -> RolloutReturn:
        """SB3's own loop (several envs, non-MLP policies): epsilon per episode still applies."""
        self.exploration_rate = self.epsilon
        before = self._episode_num
        out = super().collect_rollouts(env, callback, train_freq, replay_buffer, *args)
        for _ in range(self._episode_num - before):
            info = self.ep_info_buffer[-1] if self.ep_info_buffer else {}
            self._finish_episode(
                int(info.get("l", 0)), float(info.get("r", math.nan)), self.exploration_rate, {}
            )
        return out

    def _run_episode(
        self, env: Any, callback: BaseCallback, replay_buffer: ReplayBuffer
    ) -> tuple[int, bool]:
        """One episode with the numba greedy policy; transitions go to the buffer in one slice."""
        if self._greedy_cache is None:
            self._greedy_cache = _pack_mlp(self.q_net)
        params, layout, acts = self._greedy_cache
        eps = self.epsilon
        self.exploration_rate = eps
        n_actions = int(self.action_space.n)
        rng = self.rng
        per_step_callback = not _is_noop_callback(callback)

        obs, _ = env.reset(seed=self.episode_seed(self.n_episodes))
        observations = [obs]
        actions: list[int] = []
        rewards: list[float] = []
        chunk = 1024
        u = rng.random(chunk)
        random_actions = rng.integers(0, n_actions, size=chunk)
        k = 0
        ret = 0.0
        terminated = truncated = False
        info: dict[str, Any] = {}
        step = env.step
        greedy = _mlp_argmax
        ok = True
        while True:
            if k == chunk:
                u = rng.random(chunk)
                random_actions = rng.integers(0, n_actions, size=chunk)
                k = 0
            a = int(random_actions[k]) if u[k] < eps else greedy(obs, params, layout, acts)
            k += 1
            obs, r, terminated, truncated, info = step(a)
            observations.append(obs)
            actions.append(a)
            rewards.append(r)
            ret += r
            self.num_timesteps += 1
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
        if terminated or (truncated and self.timeout_as_terminal):
            dones[-1] = 1.0
        elif not ok:
            length = 0  # an interrupted episode is not stored
        if length:
            obs_arr = np.asarray(observations, dtype=self.observation_space.dtype)
            self._store_episode(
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
            self.ep_info_buffer.extend([info["episode"]])
        self._episode_num += 1
        self._update_current_progress_remaining(self.num_timesteps, self._total_timesteps)
        self._finish_episode(length, ret, eps, info)
        return length, True

    @staticmethod
    def _store_episode(buf, obs, next_obs, actions, rewards, dones, timed_out) -> None:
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

    def greedy_policy(self) -> GreedyPolicy:
        """A frozen numba copy of the current greedy policy (for fast tests of a trained model)."""
        return GreedyPolicy(self)


def _is_noop_callback(callback: BaseCallback) -> bool:
    """True for what SB3 makes of `callback=None` (or an empty list): no per-step work needed."""
    if isinstance(callback, ConvertCallback):
        return callback.callback is None
    if isinstance(callback, CallbackList):
        return all(_is_noop_callback(c) for c in callback.callbacks)
    return False


def paper_protocol(reward: str = "R1", **overrides: Any) -> dict[str, Any]:
    """Keyword arguments of `DoubleDQN` for the protocol of SPEC section 7 / Table III.

    4 x 32 tanh Q-network, linear output; Adam, lr 0.01 / (1 + 0.1 k) per gradient step k; one
    gradient step on min(buffer, 128) transitions at each episode's end; 10,000-transition buffer;
    epsilon max(0.1, 0.998^episode); target copy every 25 episodes; MSE loss, no clipping; end of
    lifespan terminal; gamma 0.9 (R1) or 0.1 (R2). The number of episodes (1600) is
    `PAPER_EPISODES`; pass it to `learn_episodes`. `overrides` replace any entry.
    """
    gammas = {"R1": 0.9, "R2": 0.1}
    if reward not in gammas:
        raise ValueError(f"reward={reward!r}: must be one of {tuple(gammas)}")
    kwargs: dict[str, Any] = dict(
        policy="MlpPolicy",
        learning_rate=0.01,
        lr_decay=0.1,
        loss="mse",
        max_grad_norm=None,
        epsilon_schedule=ExponentialEpsilon(1.0, 0.998, 0.1),
        target_update_episodes=25,
        buffer_size=10_000,
        batch_size=128,
        gamma=gammas[reward],
        tau=1.0,
        train_freq=(1, "episode"),
        gradient_steps=1,
        learning_starts=0,
        timeout_as_terminal=True,
        sample_without_replacement=True,
        policy_kwargs=dict(net_arch=[32, 32, 32, 32], activation_fn=nn.Tanh),
    )
    kwargs.update(overrides)
    return kwargs


PAPER_EPISODES = 1600
"""Training episodes of Table III."""
