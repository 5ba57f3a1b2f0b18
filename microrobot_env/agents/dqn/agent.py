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
   MLP Q-network; :mod:`~microrobot_env.agents.dqn.rollout`): with no per-step callback and no
   wrapper beyond gym.make's, all but the last decision of an episode run in one numba call (the
   epsilon-greedy draw, the greedy forward pass on a flat copy of the torch weights refreshed
   after every gradient step, the env physics and the replay-buffer writes); otherwise every
   decision goes through ``env.step``. ``rollout_path`` says which ran. Each episode starts with
   `reset(seed=...)` from a seed derived from the agent's seed and the episode index, and
   exploration and minibatch draws come from a generator stored with the model, so a run that is
   saved at an episode boundary and resumed gives the same result as an uninterrupted one.

`microrobot_env.agents.protocol.paper_protocol(reward=...)` returns the keyword arguments of
Table III.
The end of an episode (the end of the lifespan, `truncated=True`) is stored as terminal
(`timeout_as_terminal=True`): the target does not bootstrap past the lifespan. This is what
SB3's `ReplayBuffer(handle_timeout_termination=False)` does; the fallback path sets that.
"""

from __future__ import annotations

import math
import pickle
import warnings
import zipfile
import zlib
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import DQN
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.type_aliases import RolloutReturn, TrainFreq
from stable_baselines3.common.utils import polyak_update
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv
from torch import nn
from torch.nn import functional as F

from microrobot_env.agents import model_file
from microrobot_env.agents.dqn.episode_kernel import kernel_net
from microrobot_env.agents.dqn.rollout import EpisodeRecord, run_episode
from microrobot_env.agents.greedy import GreedyPolicy, mlp_sequential
from microrobot_env.agents.initialisation import INITS, initialise_
from microrobot_env.agents.schedules import ExponentialEpsilon, InverseTimeDecay

__all__ = ["DoubleDQN", "UncheckedSettingWarning", "double_q_target"]

LOSSES = ("mse", "huber")
_DAMAGE = (
    AssertionError,
    EOFError,
    RuntimeError,
    zipfile.BadZipFile,
    zlib.error,
    pickle.PickleError,
)
"""What SB3's loader raises on a model zip that passed the first check but is damaged inside."""


class UncheckedSettingWarning(UserWarning):
    """A model loaded into an environment was saved without its environment record (an older
    model.zip), so whether it was trained in that setting cannot be checked."""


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


def q_values(q_net: Any, obs: th.Tensor) -> th.Tensor:
    """``q_net(obs)``: for SB3's plain MLP on a flat float32 observation
    (:func:`~microrobot_env.agents.greedy.mlp_sequential`) the same torch calls (``F.linear``
    and the activations in order) without the module machinery, a third cheaper per forward
    pass of the 4 x 32 network and the same bits, forward and backward (tested); any other
    network through its own forward."""
    layers = mlp_sequential(q_net)
    if layers is None or obs.dtype != th.float32 or obs.dim() != 2:
        return q_net(obs)
    h = obs
    for module in layers:
        h = F.linear(h, module.weight, module.bias) if isinstance(module, nn.Linear) else module(h)
    return h


class DoubleDQN(DQN):
    """Double DQN (van Hasselt et al. 2016) with episode-based schedules; see the module docstring.

    Other arguments are SB3 DQN's. `train_freq` defaults to one episode and `gradient_steps` to 1.

    Args:
        loss: "mse" (the paper, Eq. 11) or "huber" (SB3's default).
        epsilon_schedule: exploration rate per episode; replaces SB3's exploration_* arguments.
        lr_decay: inverse-time decay rate per gradient step,
            `lr_k = learning_rate / (1 + lr_decay k)`; `learning_rate` must be a float here.
        target_update_episodes: hard-copy the target network every this many episodes
            (replaces SB3's step-based `target_update_interval`).
        sample_without_replacement: draw the minibatch of `min(buffer size, batch_size)`
            distinct transitions (as Python's `random.sample` in the paper's Keras code); SB3
            draws with replacement.
        timeout_as_terminal: store the end of the lifespan (`truncated`) as terminal (no
            bootstrap).
        fast_rollout: use the numba episode loop when the setup allows it (one env, MLP).
        max_grad_norm: gradient-norm clip; None for none (the paper).
        init: initial weights of the online and target Q-networks: ``"torch"`` (PyTorch's
            default, the target a copy of the online network, as in SB3) or ``"keras"`` (the
            paper's Keras default: Glorot-uniform weights and zero biases, the target drawn
            independently and equal to the online network only from the first target copy on).
            The draws come from a generator seeded by ``seed``.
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
        init: str = "torch",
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
        if init not in INITS:
            raise ValueError(f"init={init!r} is not allowed: use one of {', '.join(INITS)}")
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
        self.init = init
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
        self._greedy_cache: tuple | None = None
        self._log_interval: int | None = None
        self._sb3_loop = False
        self._episode_bar: Any = None
        self.rollout_path = ""
        """How the last episode was collected: "compiled", "step" (both agents.dqn.rollout) or
        "sb3" (SB3's collect_rollouts)."""
        # The environment trained in (model_file.env_record), refreshed by save().
        self.env_record: dict[str, Any] | None = None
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

    def _setup_model(self) -> None:
        n_envs = getattr(self.env, "num_envs", 1) if self.env is not None else 1
        if n_envs > 1 and self.train_freq_unit_is_episode():
            raise ValueError(
                f"DoubleDQN with train_freq={self.train_freq!r} (episodes) needs one environment, "
                f"got n_envs={n_envs}: pass a single env, or train_freq=(k, 'step') to train on "
                "several (the paper's protocol is one env and one gradient step per episode)"
            )
        super()._setup_model()
        # SB3 builds the target as a copy of the online network; the Keras start redraws both,
        # independently (a loaded model overwrites these weights with its saved ones).
        if self.init != "torch":
            gen = th.Generator().manual_seed(int(self.seed_entropy) % 2**63)
            initialise_(self.q_net, self.init, gen)
            initialise_(self.q_net_target, self.init, gen)
        self._greedy_cache = None
        self._foreach_optimizer()

    def _foreach_optimizer(self) -> None:
        """The optimizer's multi-tensor (foreach) update: Adam's arithmetic on each tensor as
        the per-tensor loop does it, the same bits (tested), in fewer calls (Adam's step a
        quarter cheaper for the 4 x 32 network). A loaded optimizer state brings the
        saved models' setting back, so load() calls this again."""
        for group in self.policy.optimizer.param_groups:
            group["foreach"] = True

    def train_freq_unit_is_episode(self) -> bool:
        freq = self.train_freq
        unit = freq[1] if isinstance(freq, tuple) else getattr(freq, "unit", "step")
        return str(getattr(unit, "value", unit)) == "episode"

    # ---- persistence --------------------------------------------------------------------------
    def save(self, path: Any, exclude: Any = None, include: Any = None) -> None:
        """SB3's ``save``, with the record of the environment (its keyword arguments and
        observation shape, :mod:`~microrobot_env.agents.model_file`) inside the zip."""
        if self.env is not None:
            self.env_record = model_file.env_record(self.env)
        super().save(path, exclude=exclude, include=include)

    @classmethod
    def load(  # type: ignore[override]
        cls,
        path: Any,
        env: Any = None,
        device: Any = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs: Any,
    ) -> DoubleDQN:
        """SB3's ``load``, after two checks that do no work: the file is an intact model zip
        (else a ``ValueError`` naming it and what to do), and, with ``env``, the environment
        recorded in it (keyword arguments and observation shape) is that of ``env`` (else a
        ``ValueError`` naming both settings). A model saved without the record loads with an
        :class:`UncheckedSettingWarning`."""
        record = model_file.read_record(path)
        if env is not None:
            note = model_file.check_record(path, record, model_file.env_record(env))
            if note is not None:
                warnings.warn(note, UncheckedSettingWarning, stacklevel=2)
        try:
            model = super().load(
                path,
                env=env,
                device=device,
                custom_objects=custom_objects,
                print_system_info=print_system_info,
                force_reset=force_reset,
                **kwargs,
            )
        except _DAMAGE as err:
            why = " ".join(f"{type(err).__name__}: {err}".split())
            raise model_file.damaged(path, why) from err
        model._foreach_optimizer()
        return model

    def _excluded_save_params(self) -> list[str]:
        # _max_episodes is the stop of a learn_episodes() call in progress, not model state.
        return [
            *super()._excluded_save_params(),
            "episode_callback",
            "_greedy_cache",
            "_max_episodes",
            "_log_interval",
            "_episode_bar",
            "_sb3_loop",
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
        log_interval: int | None = 1,
        tb_log_name: str = "DoubleDQN",
        progress_bar: bool = False,
    ) -> DoubleDQN:
        """Train until the agent's lifetime episode count reaches `total_episodes`.

        A model loaded from a checkpoint after `k` episodes trains the remaining `total - k`.
        The per-episode scalars go to SB3's logger (``tensorboard_log=``, ``verbose=1``) and are
        dumped every ``log_interval`` episodes; ``progress_bar`` shows a bar over episodes.
        """
        if int(total_episodes) < 0:
            raise ValueError(f"total_episodes={total_episodes!r}: must be >= 0")
        self._max_episodes = int(total_episodes)
        if progress_bar:
            from tqdm.auto import tqdm

            self._episode_bar = tqdm(
                total=self._max_episodes, initial=self.n_episodes, unit="ep", dynamic_ncols=True
            )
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
            if self._episode_bar is not None:
                self._episode_bar.close()
                self._episode_bar = None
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
                    q_values(self.q_net, data.next_observations),
                    q_values(self.q_net_target, data.next_observations),
                    data.rewards,
                    data.dones,
                    self.gamma,
                )
            current = q_values(self.q_net, data.observations)
            current = th.gather(current, dim=1, index=data.actions.long())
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
        self._log_episode(rec)
        if self.episode_callback is not None:
            self.episode_callback(rec)

    def _log_episode(self, rec: EpisodeRecord) -> None:
        """The episode's scalars through SB3's logger, dumped every ``log_interval`` episodes."""
        for key, value in (
            ("episode/return", rec.episode_return),
            ("episode/gain", rec.gain),
            ("episode/theta_h_final", rec.theta_h),
            ("episode/length", rec.length),
            ("train/epsilon", rec.epsilon),
            ("train/learning_rate", rec.learning_rate),
            ("train/loss", rec.loss),
            ("train/n_target_copies", rec.n_target_copies),
        ):
            self.logger.record(key, value)
        if self._episode_bar is not None:
            self._episode_bar.update(1)
            self._episode_bar.set_postfix(ret=f"{rec.episode_return:.2f}", eps=f"{rec.epsilon:.2f}")
        k = self._log_interval
        if k and rec.episode % k == 0 and not self._sb3_loop:
            self.dump_logs()

    def end_episode(self, length: int, ret: float, eps: float, info: dict[str, Any]) -> None:
        """The agent's bookkeeping after an episode of its rollout
        (:func:`~microrobot_env.agents.dqn.rollout.run_episode`): SB3's episode statistics
        (``info["episode"]`` of its Monitor), episode count and progress, then the episode record
        (:class:`EpisodeRecord`) that the gradient step at the episode's end completes."""
        if "episode" in info:
            self.ep_info_buffer.extend([info["episode"]])
        self._episode_num += 1
        self._update_current_progress_remaining(self.num_timesteps, self._total_timesteps)
        self._finish_episode(length, ret, eps, info)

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
            and self.episode_net() is not None
        )

    def episode_net(self) -> tuple | None:
        """The Q-network as the episode kernels take it, refreshed after every gradient step
        (None for a network they cannot run: then SB3's loop collects the episodes)."""
        if self._greedy_cache is None:
            self._greedy_cache = kernel_net(self.q_net)
        return self._greedy_cache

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
        self._log_interval = log_interval
        self._sb3_loop = not self._fast_path_ok(env, train_freq)  # SB3's loop dumps by itself
        if self._sb3_loop:
            self.rollout_path = "sb3"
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
            n, ok = run_episode(self, env.envs[0], callback, replay_buffer)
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

    def greedy_policy(self) -> GreedyPolicy:
        """A frozen numba copy of the current greedy policy (for fast tests of a trained model)."""
        return GreedyPolicy(self)
