"""The ``MicroRobotChemotaxis-v0`` Gymnasium environment."""

from __future__ import annotations

import inspect
import math
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from microrobot_env import kinematics as kin
from microrobot_env.engine import Swimmers, SwimmerState
from microrobot_env.settings import EnvSettings
from microrobot_env.swimmer import SwimmerConfig

__all__ = ["MicroRobotChemotaxisEnv", "make_env"]


class MicroRobotChemotaxisEnv(gym.Env[NDArray[np.float32], np.int64]):
    """Chemotaxis of a two-gait flagellated microrobot (Mo et al., Phys. Rev. E 108, 044408, 2023).

    ## Description
    The robot swims on a Frenet-Serret trajectory (Eq. 2) with the speed, curvature and torsion of
    its current gait, in a chemoattractant field (linear ``c = k_c y + c0`` by default, Eq. 15).
    Every decision interval ``DeltaT`` it senses the concentration, remembers the last ``N_T``
    samples of ``(c, kappa)`` and chooses the gait for the next interval. ``N_T DeltaT = 2 pi /
    omega`` with ``omega`` the mean helical frequency (``omega_convention``). Each interval is a
    whole number of substeps of a jitted Euler/Rodrigues kernel (docs/model.md, Swimmer kinematics).

    ## Action space
    ``Discrete(n_gaits)``: the gait to swim during the next interval (two gaits in Table II).

    ## Observation space
    ``Box(2 N_T,)`` float32, pairs ``(c*, kappa*)`` newest first:
    ``c* = (c - mean of the memory) kbar / |k_c|`` (Eq. 13) and
    ``kappa* = 2 (kappa - kbar) / |kappa_1 - kappa_2|`` (Eq. 14). Torsion and speed are not
    observed.

    ## Rewards
    - ``"R1"`` (Eq. 16, autonomous): change of the memory's mean sensed concentration,
      ``(c_new - c_dropped) / (N_T |k_c| |r_1 - r_2|)``.
    - ``"R2"`` (Eq. 17, omniscient, 3D only): ``h . e_grad``, the helix vector (Eq. 18) of the gait
      just swum on the end frame, dotted with the gradient direction.

    ## Starting state
    Position uniform in ``start_box``, orientation uniform over rotations (in the plane z = 0 for
    case I), gait with the larger curvature. ``warmup="random"`` then swims ``N_T - 1`` intervals
    with random gaits inside ``reset`` so that the first observation holds ``N_T`` real samples;
    ``warmup="none"`` fills the memory with copies of the start sample.
    ``reset(options={"position", "tangent", "normal", "gait"})`` places the robot exactly.

    ## Episode end
    ``truncated=True`` after ``round(t_life / DeltaT)`` intervals (warm-up included); nothing
    terminates an episode early. ``info["gain"]`` is ``c(r) - c(r_start)`` of the true field.

    ## Arguments
    ``case`` ("I"-"IV", Table II; default "IV") or ``gaits`` (Gait or (v, kappa, tau) triples),
    ``n_memory`` (N_T, 4), ``reward`` ("R1"), ``omega_convention`` ("midpoint" or "eq5"),
    ``t_life`` (80.0), ``dt`` (preferred substep, 0.002), ``field`` (a field object, a kind name or
    a dict such as ``{"kind": "radial", "source": [5, 30, 0]}``), ``sensing_noise`` (xi),
    ``motility_noise`` (sigma*), ``warmup`` ("random"), ``start_box`` (10.0 or (low, high)),
    ``integrator`` ("euler" or "exact"), ``dim`` (2 or 3; default 2 for case I / zero torsion).
    ``render_mode`` (None, "rgb_array" or "human": a picture of the path so far; the path is
    recorded only when a render mode is set).

    ## Info
    ``time, position, tangent, normal, binormal, concentration, c_sensed, gain, gait, helix,
    theta_h`` (degrees between ``h`` and the gradient), ``reward_r1, reward_r2``, on every step.

    ## Version history
    - v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode={render_mode!r} is not allowed: use None, 'human' or 'rgb_array'"
            )
        self.settings = EnvSettings.from_kwargs(kwargs)
        self.configure(self.settings.resolve())
        self.render_mode = render_mode
        self._path = None  # the swim so far, recorded only when rendering (rendering.SwimPath)
        if render_mode is not None:
            from microrobot_env.rendering import SwimPath, require_matplotlib

            require_matplotlib(render_mode)
            self._path = SwimPath(self.config)

    def configure(self, config: SwimmerConfig) -> None:
        """Install a configuration resolved from :attr:`settings`. Takes effect now."""
        self.config = config
        cfg = config
        self.swimmers = Swimmers(cfg, 1)
        """The state, a batch of one swimmer of :mod:`microrobot_env.engine`, which steps it."""
        self.action_space = spaces.Discrete(cfg.n_gaits)
        kb = float(np.max(np.abs(cfg.kappa_star)))
        high = np.tile(np.array([cfg.c_bound, kb], dtype=np.float32), cfg.n_memory)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self._state = None

    def reset(
        self, *, seed: int | None = None, options: Mapping[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        history = None if self._path is None else []
        self.swimmers.reset(0, self.np_random, options, history)
        self._state = self.swimmers.row(0)
        if self._path is not None:
            self._path.start(history, self._state)
        if self.render_mode == "human":  # Gymnasium's convention: the window follows the swim
            self.render()
        return self._state.obs.copy(), self._info()

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        obs, reward, truncated = self.advance(action)
        if self.render_mode == "human":
            self.render()
        return obs, reward, False, truncated, self._info()

    def advance(self, action: Any) -> tuple[NDArray[np.float32], float, bool]:
        """:meth:`step` without the info dict: ``(observation, reward, truncated)``. The episode
        never terminates. For loops that need the info only at the end of an episode (the
        training's fast rollout); the state advances exactly as in ``step``."""
        s = self._state
        if s is None:
            raise RuntimeError("step() called before reset()")
        cfg = self.config
        a = (
            action
            if type(action) is int and 0 <= action < cfg.n_gaits
            else _as_action(action, cfg.n_gaits)
        )
        swimmers = self.swimmers
        if self._path is None:
            decisions = swimmers.step_one(self.np_random, a)
        else:
            traj, stride = self._path.buffer()
            decisions = swimmers.step_one(self.np_random, a, traj, stride)
            self._path.step(s)
        truncated = decisions >= cfg.n_decisions
        reward = float(s.work[swimmers.reward_index])
        # Construction bounds every input; this catches what no bound foresaw, with the state. A
        # non-finite frame makes R1 and R2 non-finite, a non-finite position or concentration R1
        # (and the observation), within the step where it appears.
        if not math.isfinite(reward):
            raise self.non_finite_error(reward)
        return s.obs.copy(), reward, truncated

    @property
    def state(self) -> SwimmerState | None:
        """The swimmer, read and written in place (:class:`~microrobot_env.engine.SwimmerState`,
        a row of :attr:`swimmers`); None before the first ``reset``."""
        return self._state

    def non_finite_error(self, reward: float) -> FloatingPointError:
        """The error of a step that ended in a non-finite state (reward), with the state."""
        s = self._state
        return FloatingPointError(
            f"step {s.decisions}: non-finite state (reward={reward!r}, "
            f"c_sensed={s.work[kin.OUT_C_SENSED]!r}, position={s.frame[0].tolist()}, "
            f"gait={s.gait}) with {self!r}"
        )

    def __repr__(self) -> str:
        kwargs = ", ".join(f"{k}={v!r}" for k, v in self.settings.to_kwargs().items())
        c = self.config
        return (
            f"MicroRobotChemotaxisEnv({kwargs}) [gaits {c.gait_array.tolist()}, N_T={c.n_memory}, "
            f"reward {c.reward}, DeltaT={c.decision_interval:.6g}, {c.n_substeps} substeps, "
            f"{c.n_decisions} decisions]"
        )

    def render(self) -> Any:
        """``rgb_array``: an (H, W, 3) uint8 picture of the swim so far; ``human``: the same in a
        matplotlib window, drawn by every ``reset`` and ``step`` too (one warning when there is
        no display). See :mod:`microrobot_env.rendering`."""
        if self._path is None:
            return None
        from microrobot_env import rendering

        return rendering.render(self, self.render_mode)

    def close(self) -> None:
        if self._path is not None:
            self._path.close()

    def _info(self) -> dict[str, Any]:
        s, sw = self._state, self.swimmers
        f = s.frame.copy()  # one copy; the vectors below are views of it
        c, sensed, r1, r2, th, hx, hy, hz = s.work[:8].tolist()
        return {
            "time": sw.decisions.item(0) * self.config.decision_interval,
            "position": f[0],
            "tangent": f[1],
            "normal": f[2],
            "binormal": f[3],
            "concentration": c,
            "c_sensed": sensed,
            "gain": c - sw.c_start.item(0),
            "gait": sw.gaits.item(0),
            "helix": np.array((hx, hy, hz)),
            "theta_h": th,
            "reward_r1": r1,
            "reward_r2": r2,
        }


def _as_action(action: Any, n: int) -> int:
    """The action as an int in [0, n), or a ValueError naming the value and what is allowed."""
    if isinstance(action, (int, np.integer)) and not isinstance(action, bool):
        a = int(action)
    elif (
        isinstance(action, np.ndarray)
        and action.size == 1
        and np.issubdtype(action.dtype, np.integer)
    ):
        a = int(action.reshape(()))
    else:
        raise ValueError(f"action={action!r} is not allowed: use an integer gait index in [0, {n})")
    if not 0 <= a < n:
        raise ValueError(f"action={action!r} is not allowed: use an integer gait index in [0, {n})")
    return a


def _signature() -> inspect.Signature:
    """``__init__``'s signature for ``help()`` and IDEs: ``render_mode`` and every field of
    :class:`~microrobot_env.settings.EnvSettings` (the one declaration of the parameters)."""
    import dataclasses
    import typing

    hints = typing.get_type_hints(EnvSettings)
    params = [
        inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD),
        inspect.Parameter(
            "render_mode", inspect.Parameter.KEYWORD_ONLY, default=None, annotation=str | None
        ),
    ]
    params += [
        inspect.Parameter(
            f.name, inspect.Parameter.KEYWORD_ONLY, default=f.default, annotation=hints[f.name]
        )
        for f in dataclasses.fields(EnvSettings)
    ]
    return inspect.Signature(params, return_annotation=None)


MicroRobotChemotaxisEnv.__init__.__signature__ = _signature()  # type: ignore[attr-defined]


def make_env(render_mode: Any = None, **kwargs: Any) -> gym.Env:
    """The registered entry point of ``gym.make("MicroRobotChemotaxis-v0", ...)``: the class,
    with ``render_mode`` checked by the environment itself.

    Given the class, ``gym.make`` would first compare ``render_mode`` with the class's render
    modes and fail on a value that is not a string (``render_mode=1``) with an ``AttributeError``
    inside gymnasium; a function has no render modes to compare, so every value reaches the
    environment's own check (one ``ValueError``). ``"rgb_array_list"`` is wrapped in gymnasium's
    ``RenderCollection`` here, as ``gym.make`` does for a class.
    """
    modes = MicroRobotChemotaxisEnv.metadata["render_modes"]
    if isinstance(render_mode, str) and render_mode.endswith("_list") and render_mode[:-5] in modes:
        from gymnasium.wrappers import RenderCollection

        return RenderCollection(MicroRobotChemotaxisEnv(render_mode=render_mode[:-5], **kwargs))
    return MicroRobotChemotaxisEnv(render_mode=render_mode, **kwargs)
