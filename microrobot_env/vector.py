"""Native Gymnasium vector environment of ``MicroRobotChemotaxis-v0`` on the batched kernel.

``gym.make_vec("MicroRobotChemotaxis-v0", num_envs=m)`` (the registered ``vector_entry_point``)
returns :class:`MicroRobotChemotaxisVectorEnv`: m swimmers in stacked arrays, advanced together
by one step of the engine (:class:`microrobot_env.engine.Swimmers`, the engine of the single
environment too). Each sub-environment owns a numpy generator and draws from it exactly what a
``gym.make`` environment draws (start state and warm-up in
:meth:`~microrobot_env.engine.Swimmers.reset`, then per step the decision noise of
:class:`~microrobot_env.noise.DecisionNoise`, the motility normals and the sensing error of
:func:`~microrobot_env.noise.step_noise`), so sub-environment
``i`` reproduces, bit for bit, ``gym.make`` reset with the same seed and stepped with the same
actions, across its automatic resets too (tested against Gymnasium's ``SyncVectorEnv``).

Semantics follow Gymnasium 1.x: ``reset(seed=s)`` seeds sub-environment ``i`` with ``s + i`` (or
takes a list of seeds); ``options`` are passed to every reset sub-environment, and
``options={"reset_mask": mask}`` resets only some; ``infos`` is a dict of arrays, each key ``k``
with its mask ``"_k"``. The default autoreset mode is ``NEXT_STEP``: the step after a truncation
resets that sub-environment (its action is ignored; reward 0, both flags False, the reset's
observation and info). ``SAME_STEP`` resets at once and returns ``infos["final_obs"]`` and
``infos["final_info"]``; ``DISABLED`` leaves resets to ``reset(options={"reset_mask": ...})``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numba import njit
from numpy.typing import NDArray

from microrobot_env import kinematics as kin
from microrobot_env.engine import Swimmers
from microrobot_env.noise import noise_level
from microrobot_env.settings import make_config

__all__ = ["MicroRobotChemotaxisVectorEnv"]

_INFO_KEYS = (
    "time",
    "position",
    "tangent",
    "normal",
    "binormal",
    "concentration",
    "c_sensed",
    "gain",
    "gait",
    "helix",
    "theta_h",
    "reward_r1",
    "reward_r2",
)
_MASK_KEYS = tuple("_" + k for k in _INFO_KEYS)


@njit(cache=True)
def _out_of_range(actions: NDArray[np.integer], n: int) -> bool:
    """Whether any action lies outside [0, n)."""
    for a in actions:
        if a < 0 or a >= n:
            return True
    return False


@njit(cache=True)
def _outcome(
    resetting: NDArray[np.bool_],
    decisions: NDArray[np.int64],
    elapsed: NDArray[np.int64],
    works: NDArray[np.float64],
    reward_index: int,
    n_decisions: int,
    max_steps: int,
    rewards: NDArray[np.float64],
    truncated: NDArray[np.bool_],
) -> None:
    """Steps since the reset, rewards and truncation after a step; a sub-environment being reset
    gets reward 0 and no truncation (its state is overwritten by the reset). ``max_steps`` 0: no
    limit."""
    for i in range(resetting.shape[0]):
        if resetting[i]:
            rewards[i] = 0.0
            truncated[i] = False
            continue
        elapsed[i] += 1
        rewards[i] = works[i, reward_index]
        truncated[i] = decisions[i] >= n_decisions or (max_steps > 0 and elapsed[i] >= max_steps)


class MicroRobotChemotaxisVectorEnv(VectorEnv):
    """``num_envs`` independent ``MicroRobotChemotaxis-v0`` swimmers stepped by one kernel call.

    ## Arguments
    ``num_envs`` (>= 1); every keyword of ``gym.make("MicroRobotChemotaxis-v0", ...)`` (``case``,
    ``n_memory``, ``reward``, ``sensing_noise``, ``motility_noise``, ...), the same for all
    sub-environments; ``decision_noise`` (epsilon in [0, 1]: with this probability a step swims a
    uniformly random gait instead of the chosen one, as the ``DecisionNoise`` wrapper does);
    ``autoreset_mode`` (``AutoresetMode`` or its value, default ``NEXT_STEP``);
    ``max_episode_steps`` (truncate after this many steps, as ``gym.make(...,
    max_episode_steps=k)`` does; default: the lifespan only); ``render_mode`` (``None``: render
    single environments from ``gym.make``).

    ## Spaces
    ``action_space`` ``MultiDiscrete([n_gaits] * num_envs)``; ``observation_space`` the batched
    ``Box((num_envs, 2 N_T))`` float32 of the single environment.
    """

    def __init__(
        self,
        num_envs: int = 1,
        *,
        decision_noise: float = 0.0,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        whole = isinstance(num_envs, (int, np.integer)) and not isinstance(num_envs, bool)
        if not whole or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r} is not allowed: it must be an integer >= 1")
        epsilon = noise_level("decision_noise", decision_noise, 1.0)
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            allowed = ", ".join(repr(m.value) for m in AutoresetMode)
            raise ValueError(
                f"autoreset_mode={autoreset_mode!r} is not allowed: use one of {allowed}"
            ) from None
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool)
            or not isinstance(max_episode_steps, (int, np.integer))
            or max_episode_steps < 1
        ):
            raise ValueError(
                f"max_episode_steps={max_episode_steps!r} is not allowed: "
                "it must be None or an integer >= 1"
            )
        if render_mode is not None:
            raise ValueError(
                f"render_mode={render_mode!r} is not allowed for the vector environment: use "
                "None, and gym.make('MicroRobotChemotaxis-v0', render_mode=...) for frames"
            )
        cfg = make_config(**kwargs)
        self.config = cfg
        self.num_envs = m = int(num_envs)
        self.decision_noise = epsilon
        self.autoreset_mode = mode
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.render_mode = None
        self.metadata = {"render_modes": [], "autoreset_mode": mode}

        self.single_action_space = spaces.Discrete(cfg.n_gaits)
        self.action_space = batch_space(self.single_action_space, m)
        kb = float(np.max(np.abs(cfg.kappa_star)))
        high = np.tile(np.array([cfg.c_bound, kb], dtype=np.float32), cfg.n_memory)
        self.single_observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, m)

        self.swimmers = Swimmers(cfg, m, epsilon)
        """The state of the sub-environments, stepped by :mod:`microrobot_env.engine`."""
        self._elapsed = np.zeros(m, dtype=np.int64)
        self._autoreset = np.zeros(m, dtype=bool)
        self._rngs: list[np.random.Generator | None] = [None] * m
        self._seeds: list[int | None] = [None] * m
        self._was_reset = np.zeros(m, dtype=bool)
        self._ready = False  # every sub-environment was reset once

    # -- seeding ------------------------------------------------------------------------------

    @property
    def np_random_seed(self) -> tuple[int | None, ...]:
        """The seed each sub-environment's generator was last made from."""
        return tuple(self._seeds)

    @property
    def np_random(self) -> tuple[np.random.Generator | None, ...]:
        """The numpy generators of the sub-environments."""
        return tuple(self._rngs)

    def _seed_list(self, seed: int | Sequence[int | None] | None) -> list[int | None]:
        m = self.num_envs
        if seed is None:
            return [None] * m
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            return [int(seed) + i for i in range(m)]
        seeds = list(seed)
        if len(seeds) != m:
            raise ValueError(f"seed has {len(seeds)} entries: a list of seeds needs num_envs={m}")
        return seeds

    # -- reset / step -------------------------------------------------------------------------

    def _reset_env(self, i: int, seed: int | None, options: Mapping[str, Any] | None) -> None:
        """Reset sub-environment ``i`` as ``gym.make``'s ``reset(seed=seed, options=options)``."""
        if seed is not None or self._rngs[i] is None:
            self._rngs[i], self._seeds[i] = seeding.np_random(seed)
        self.swimmers.reset(i, self._rngs[i], options)
        self._elapsed[i] = 0
        self._autoreset[i] = False
        self._was_reset[i] = True

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: Mapping[str, Any] | None = None,
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Reset all sub-environments (or those of ``options["reset_mask"]``)."""
        seeds = self._seed_list(seed)
        opts = dict(options) if options is not None else None
        mask = np.ones(self.num_envs, dtype=bool)
        if opts is not None and "reset_mask" in opts:
            mask = opts.pop("reset_mask")
            if (
                not isinstance(mask, np.ndarray)
                or mask.dtype != np.bool_
                or mask.shape != (self.num_envs,)
                or not mask.any()
            ):
                raise ValueError(
                    f"options['reset_mask']={mask!r} is not allowed: it must be a bool array of "
                    f"shape ({self.num_envs},) with at least one True"
                )
        for i in np.flatnonzero(mask):
            self._reset_env(int(i), seeds[i], opts or None)
        return self.swimmers.obs.copy(), self._infos(mask, zero_unmasked=True)

    def step(self, actions: Any) -> tuple[NDArray, NDArray, NDArray, NDArray, dict[str, Any]]:
        """One decision of every sub-environment (or the reset of those that finished)."""
        return self._step(actions, with_infos=True)

    def _step(
        self, actions: Any, with_infos: bool
    ) -> tuple[NDArray, NDArray, NDArray, NDArray, dict[str, Any]]:
        """``step``; with ``with_infos=False`` the infos hold only the final observations and
        infos of the episodes that end (``SAME_STEP``): the SB3 ``VecEnv`` needs no more, and
        the per-step info arrays cost more than the kernel call for a few swimmers."""
        if not self._ready:
            if not self._was_reset.all():
                raise RuntimeError("step() called before reset() of every sub-environment")
            self._ready = True
        cfg, m = self.config, self.num_envs
        acts = self._actions(actions)
        any_reset = bool(self._autoreset.any())
        if any_reset and self.autoreset_mode != AutoresetMode.NEXT_STEP:
            raise RuntimeError(
                f"step() on finished sub-environments {np.flatnonzero(self._autoreset)} "
                "with autoreset_mode=DISABLED: reset them with options={'reset_mask': ...}"
            )
        resetting = self._autoreset  # NEXT_STEP: these are reset instead of stepped
        idx = np.flatnonzero(~resetting) if any_reset else None
        # the draws of DecisionNoise and of env.step, per sub-environment; finished ones are
        # advanced too and then overwritten by their reset
        sw = self.swimmers
        sw.step(self._rngs, acts, idx)
        rewards = np.empty(m)
        truncated = np.empty(m, dtype=bool)
        _outcome(
            resetting,
            sw.decisions,
            self._elapsed,
            sw.works,
            sw.reward_index,
            cfg.n_decisions,
            self.max_episode_steps or 0,
            rewards,
            truncated,
        )
        if any_reset:
            for i in np.flatnonzero(resetting):
                self._reset_env(int(i), None, None)
        final: dict[str, Any] = {}
        if self.autoreset_mode == AutoresetMode.SAME_STEP and truncated.any():
            final_obs = np.full(m, None, dtype=object)
            done = np.flatnonzero(truncated)
            for i in done:
                final_obs[i] = sw.obs[i].copy()
            final_info = self._infos(truncated, zero_unmasked=True)
            for i in done:
                self._reset_env(int(i), None, None)
            final = {
                "final_obs": final_obs,
                "_final_obs": truncated.copy(),
                "final_info": final_info,
                "_final_info": truncated.copy(),
            }
        else:
            self._autoreset = truncated.copy()
        infos = self._infos(None) if with_infos else {}
        if final:
            infos.update(final)
        return sw.obs.copy(), rewards, np.zeros(m, dtype=bool), truncated, infos

    def _actions(self, actions: Any) -> NDArray[np.int64]:
        a = np.asarray(actions)
        n, m = self.config.n_gaits, self.num_envs
        if a.shape != (m,) or a.dtype.kind not in "iu" or _out_of_range(a, n):
            raise ValueError(
                f"actions={actions!r} is not allowed: use {m} integer gait indices in [0, {n})"
            )
        return a.astype(np.int64)  # a copy: decision noise may replace entries

    def _infos(self, mask: NDArray[np.bool_] | None, zero_unmasked: bool = False) -> dict[str, Any]:
        """The single environment's ``info`` keys as arrays over the sub-environments, each with
        its mask ``"_key"`` (all True for ``mask=None``); entries outside ``mask`` are zero when
        ``zero_unmasked``. The vectors are views of one copy of the state, as in the env."""
        m, sw = self.num_envs, self.swimmers
        f = sw.frames.copy()
        o = sw.out.copy()
        values = (
            sw.decisions * self.config.decision_interval,
            f[:, 0],
            f[:, 1],
            f[:, 2],
            f[:, 3],
            o[:, kin.OUT_C_TRUE],
            o[:, kin.OUT_C_SENSED],
            o[:, kin.OUT_C_TRUE] - sw.c_start,
            sw.gaits.copy(),
            o[:, kin.OUT_HELIX],
            o[:, kin.OUT_THETA_H],
            o[:, kin.OUT_R1],
            o[:, kin.OUT_R2],
        )
        if mask is None:
            masks = np.ones((len(_INFO_KEYS), m), dtype=bool)
        else:
            masks = np.tile(mask, (len(_INFO_KEYS), 1))
            if zero_unmasked and not mask.all():
                values = tuple(
                    np.where(mask.reshape(-1, *([1] * (v.ndim - 1))), v, 0).astype(v.dtype)
                    for v in values
                )
        infos = dict(zip(_INFO_KEYS, values, strict=True))
        infos.update(zip(_MASK_KEYS, masks, strict=True))
        return infos

    def close_extras(self, **kwargs: Any) -> None:
        self._rngs = [None] * self.num_envs

    def __repr__(self) -> str:
        return f"MicroRobotChemotaxisVectorEnv(num_envs={self.num_envs})"
