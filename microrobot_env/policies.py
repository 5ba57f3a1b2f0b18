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
- :class:`Oracle`: a privileged reference that reads the swimmer's state (not the observation
  alone): it turns its helix up the gradient and holds it.
- :class:`AdaptiveSignalling`: a biological controller, an adaptive signalling module after the
  sperm chemotaxis model of Friedrich and Juelicher (PNAS 2007) whose output picks the gait. It has
  internal state beyond the memory, carried by the caller through the recurrent ``predict``
  contract (``state``, ``episode_start``), as for sb3-contrib's ``RecurrentPPO``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from numpy.typing import NDArray

from microrobot_env import kinematics as kin
from microrobot_env.engine import Swimmers
from microrobot_env.settings import make_config
from microrobot_env.swimmer import SwimmerConfig

__all__ = [
    "AdaptiveSignalling",
    "Alternating",
    "ConstantGait",
    "Oracle",
    "RandomGait",
    "Shortsighted",
]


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


def _expm(m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Matrix exponential of a small matrix: scaling and squaring of a Taylor series (exact to
    rounding for the well-scaled matrices of :class:`AdaptiveSignalling`; numpy only)."""
    norm = float(np.max(np.sum(np.abs(m), axis=1)))
    squarings = max(0, int(np.ceil(np.log2(norm / 0.25)))) if norm > 0.25 else 0
    a = m / 2.0**squarings
    out = np.eye(len(m))
    term = np.eye(len(m))
    for k in range(1, 20):  # ||a|| <= 1/4: the remainder is below 1e-20
        term = term @ a / k
        out = out + term
    for _ in range(squarings):
        out = out @ out
    return out


class AdaptiveSignalling(_Policy):
    """An adaptive signalling module choosing the gait, after Friedrich and Juelicher's model of
    sperm chemotaxis along helical paths (B. M. Friedrich and F. Juelicher, "Chemotaxis of sperm
    cells", PNAS 104, 13256, 2007).

    In that model the stimulus ``s(t)`` (the concentration the swimmer senses) drives a receptor
    activity ``a`` whose sensitivity ``p`` adapts, ``sigma a' = p s - a`` and ``mu p' = p (1 - a)``,
    and the activity modulates the flagellar curvature. Here the same system, linearised about its
    adapted state (``a = 1 + alpha``, ``p = (1 + pi) / s_0``), filters the stimulus ``u(t)``:

        sigma alpha' = u - alpha + pi        (relaxation: the activity follows the stimulus)
        mu    pi'    = -alpha                (adaptation: the sensitivity cancels a lasting one)

    For a constant stimulus the system returns to ``alpha = 0`` (perfect adaptation, ``pi = -u``):
    ``alpha`` reports how the stimulus *changed* over the last ``~sigma`` to ``~mu`` seconds. The
    response to a step ``u = U H(t)`` from rest is ``alpha(t) = U (e^{r1 t} - e^{r2 t}) / (sigma
    (r1 - r2))`` with ``r1,2`` the roots of ``sigma r^2 + r + 1/mu = 0``.

    The stimulus: the observation holds the sensed concentrations only relative to the memory's
    mean (``c* = (c - mean) kbar / |k_c|``), so the controller rebuilds ``u`` up to a constant from
    successive differences, ``u_k = u_{k-1} + c*_0 - c*_1`` (``c*_0 - c*_1 = (c(t_k) - c(t_{k-1}))
    kbar / |k_c|``, the mean cancels). The filter, linear and started adapted, is blind to that
    constant. On an episode's first decision the state starts adapted to the oldest memory entry
    and takes in the ``N_T - 1`` newer ones, so it uses every genuine sample the memory holds.

    Discretisation: exact. Between decisions ``u`` is taken linear between its samples, and the
    state is advanced over one decision interval ``DeltaT`` with the matrix exponential of the
    system augmented by ``u`` and its slope (an exponential integrator; no step-size error).

    The gait: with ``polarity = +1``, when ``alpha`` rises above ``threshold`` (the concentration
    has been rising) the swimmer takes the gait with the smallest helix radius, when it falls below
    ``-threshold`` the gait with the largest one, and in between it keeps its gait (hysteresis);
    ``polarity = -1`` swaps the two. This is the module's curvature modulation made discrete.

    Parameters (defaults chosen once by ``python -m microrobot_experiments.sweeps.adaptive_scan``:
    the
    largest mean gain, averaged over the benchmark's eight (case, N_T) environments, on 100 starts
    of training seed 0, disjoint from the test starts of seed 1000):

    - ``relaxation``: ``sigma`` in helix periods ``T_h = N_T DeltaT`` (> 0).
    - ``adaptation``: ``mu`` in helix periods (> 0).
    - ``threshold``: switching threshold on ``alpha``, in units of ``c*`` (>= 0).
    - ``polarity``: +1 or -1, which way a rising concentration switches.

    ``predict(observation, state, episode_start, deterministic)`` follows the recurrent SB3
    contract: ``state`` is ``None`` (every row starts an episode) or the ``(m, 3)`` array this
    method returned for the previous decision of the same ``m`` swimmers (``alpha``, ``pi``, ``u``
    per row); rows with ``episode_start`` true restart. Call it exactly once per decision.
    """

    STATE_WIDTH = 3

    def __init__(
        self,
        env: gym.Env | SwimmerConfig,
        relaxation: float = 0.125,
        adaptation: float = 0.5,
        threshold: float = 0.0,
        polarity: int = 1,
    ) -> None:
        for name, value, low in (
            ("relaxation", relaxation, "> 0"),
            ("adaptation", adaptation, "> 0"),
            ("threshold", threshold, ">= 0"),
        ):
            ok = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(
                value, bool
            )
            ok = ok and np.isfinite(value) and (value >= 0 if low == ">= 0" else value > 0)
            if not ok:
                raise ValueError(
                    f"{name}={value!r} is not allowed: it must be a finite number {low}"
                )
        if polarity not in (1, -1) or isinstance(polarity, bool):
            raise ValueError(f"polarity={polarity!r} is not allowed: use +1 or -1")
        super().__init__(env)
        if self.n_memory < 2:
            raise ValueError(
                f"n_memory={self.n_memory!r} is not allowed: AdaptiveSignalling reads the change "
                "between the two newest samples, so N_T must be >= 2"
            )
        radii = np.array([g.radius for g in self.config.gaits])
        self.small_radius = int(np.argmin(radii))
        self.large_radius = int(np.argmax(radii))
        self.relaxation, self.adaptation = float(relaxation), float(adaptation)
        self.threshold, self.polarity = float(threshold), int(polarity)
        self.delta_t = float(self.config.decision_interval)
        period = self.n_memory * self.delta_t
        self.sigma, self.mu = self.relaxation * period, self.adaptation * period
        self.phi, self.g_u, self.g_v = self.propagator(self.sigma, self.mu, self.delta_t)

    @staticmethod
    def propagator(
        sigma: float, mu: float, delta_t: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Exact one-interval update ``x_k = phi x_{k-1} + g_u u_{k-1} + g_v (u_k - u_{k-1})``
        of ``x = (alpha, pi)`` for a stimulus linear between samples."""
        m = np.zeros((4, 4))
        m[0, :3] = [-1.0 / sigma, 1.0 / sigma, 1.0 / sigma]  # sigma alpha' = u - alpha + pi
        m[1, 0] = -1.0 / mu  # mu pi' = -alpha
        m[2, 3] = 1.0  # u' = slope, slope' = 0
        e = _expm(m * delta_t)
        return e[:2, :2].copy(), e[:2, 2].copy(), e[:2, 3] / delta_t

    def _advance(self, x: NDArray[np.float64], u0: NDArray, u1: NDArray) -> NDArray[np.float64]:
        return x @ self.phi.T + u0[:, None] * self.g_u + (u1 - u0)[:, None] * self.g_v

    def initial_state(self, obs: NDArray[np.float32]) -> NDArray[np.float64]:
        """State after the memory of a first observation: adapted to the oldest sample, then the
        newer samples fed in order."""
        c = obs[:, 0::2].astype(np.float64)
        m = len(obs)
        x = np.zeros((m, 2))
        for j in range(self.n_memory - 1, 0, -1):  # oldest -> newest
            x = self._advance(x, c[:, j] - c[:, -1], c[:, j - 1] - c[:, -1])
        return np.column_stack([x, c[:, 0] - c[:, -1]])

    def step_state(self, obs: NDArray[np.float32], state: NDArray[np.float64]) -> NDArray:
        """State one decision later, from the newest change ``c*_0 - c*_1``."""
        u0 = state[:, 2]
        u1 = u0 + (obs[:, 0].astype(np.float64) - obs[:, 2].astype(np.float64))
        return np.column_stack([self._advance(state[:, :2], u0, u1), u1])

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Actions (() or (m,)) and the new ``(m, 3)`` state; see the class docstring."""
        obs, single = self._batch(observation)
        m = len(obs)
        fresh = self.initial_state(obs)
        if state is None:
            new = fresh
        else:
            prev = np.asarray(state, dtype=np.float64)
            if prev.shape != (m, self.STATE_WIDTH):
                raise ValueError(
                    f"state of shape {prev.shape} is not allowed: expected ({m}, "
                    f"{self.STATE_WIDTH}) for {m} observations (or None)"
                )
            start = (
                np.zeros(m, dtype=bool)
                if episode_start is None
                else np.asarray(episode_start, dtype=bool).reshape(-1)
            )
            if start.shape != (m,):
                raise ValueError(
                    f"episode_start of shape {start.shape} is not allowed: expected ({m},)"
                )
            new = np.where(start[:, None], fresh, self.step_state(obs, prev))
        signal = self.polarity * new[:, 0]
        current = self.gaits_in_memory(obs)[:, 0]
        actions = np.where(
            signal > self.threshold,
            self.small_radius,
            np.where(signal < -self.threshold, self.large_radius, current),
        ).astype(np.int64)
        return (actions[0] if single else actions), new


class Oracle:
    """A privileged reference: it reads the swimmer's state (frame, helix axis, the gradient),
    which no observation holds, turns its helix up the gradient and holds it.

    It reads the state from a twin: the ``m`` test swimmers rebuilt from ``env_kwargs`` and the
    tests' reset ``seeds`` (:func:`microrobot_env.evaluation.test_seeds`), drawing from each test's
    generator in the order the batch evaluator does and advanced with the actions it returns, so
    the twin *is* the environment's state (checked: every observation passed in must equal the
    twin's, else a ValueError). Use it with :func:`~microrobot_env.evaluation.evaluate` on the
    batch backend, ``epsilon = 0``, the same ``env_kwargs`` and seeds, one ``predict`` per decision.

    The decision: every sequence of ``depth`` gaits is swum ahead (noise-free) from the state, and
    the first gait of the best sequence taken; a leaf ``(r, n)`` at time ``t`` is worth
    ``max_g [e . (r + R_g n) + R_g + u_g (T - t) (h_g . e)]`` (the centre of gait ``g``'s helix,
    the best point of its circle, and the drift still to come along its axis ``h_g``; ``u_g``
    the axis speed ``v |tau| / sqrt(kappa^2 + tau^2)``, ``e`` the gradient direction), or the
    concentration ``c(r)`` itself at the end of the lifespan. Far from the end the drift term
    dominates (turn), once aligned holding the fastest drifting gait is best (hold).
    """

    def __init__(self, env_kwargs: dict[str, Any] | None, seeds: list[int], depth: int = 4) -> None:
        if isinstance(depth, bool) or not isinstance(depth, int) or depth < 1:
            raise ValueError(f"depth={depth!r} is not allowed: it must be an integer >= 1")
        if len(seeds) < 1:
            raise ValueError("seeds=[] is not allowed: give the tests' reset seeds")
        self.config = cfg = make_config(**dict(env_kwargs or {}))
        self.n_memory, self.depth = cfg.n_memory, depth
        self._seeds = [int(s) for s in seeds]
        g = cfg.gait_array
        w = np.hypot(g[:, 1], g[:, 2])
        self.radius = g[:, 1] / w**2
        self.axis_speed = g[:, 0] * np.abs(g[:, 2]) / w
        self.helix_angle = np.arctan2(g[:, 2], g[:, 1])
        self._started = False

    def _restart(self) -> None:
        cfg = self.config
        self._rngs = [seeding.np_random(s)[0] for s in self._seeds]
        self._twin = Swimmers(cfg, len(self._seeds))
        for i, rng in enumerate(self._rngs):
            self._twin.reset(i, rng)
        self.frames, self.works, self.obs = self._twin.frames, self._twin.works, self._twin.obs
        self.decision = cfg.n_warmup
        self._started = True

    def _value(self, frames: NDArray[np.float64], time: float) -> NDArray[np.float64]:
        r, t, n, b = frames[:, 0], frames[:, 1], frames[:, 2], frames[:, 3]
        field = self.config.field
        if time >= self.config.n_decisions * self.config.decision_interval - 1e-12:
            return field.concentration(r)
        e = field.gradient_direction(r)
        c = field.concentration(r)
        remaining = self.config.n_decisions * self.config.decision_interval - time
        best = np.full(len(frames), -np.inf)
        for g, th in enumerate(self.helix_angle):
            sgn = 1.0 if th >= 0 else -1.0
            h = sgn * (np.sin(th) * t + np.cos(th) * b)
            v = c + field.k_c * (
                self.radius[g] * (np.sum(n * e, axis=1) + 1.0)
                + self.axis_speed[g] * remaining * np.sum(h * e, axis=1)
            )
            best = np.maximum(best, v)
        return best

    def _swim(self, frames, works, obs, actions, noise, errs) -> None:
        m = len(frames)
        kin.batch_decision_step(
            frames, works, obs, self.config.kernel_params, actions, noise, errs,
            np.zeros((m, 0, 3)), 1,
        )  # fmt: skip

    def _choose(self) -> NDArray[np.int64]:
        cfg, m = self.config, len(self.frames)
        ng = cfg.n_gaits
        depth = min(self.depth, cfg.n_decisions - self.decision)
        frames, works, obs = self.frames.copy(), self.works.copy(), self.obs.copy()
        for _ in range(depth):
            k = len(frames)
            frames = np.tile(frames, (ng, 1, 1))
            works, obs = np.tile(works, (ng, 1)), np.tile(obs, (ng, 1))
            actions = np.repeat(np.arange(ng, dtype=np.int64), k)
            self._swim(frames, works, obs, actions, np.zeros((len(frames), 0, 2)),
                       np.zeros(len(frames)))  # fmt: skip
        value = self._value(frames, (self.decision + depth) * cfg.decision_interval)
        value = value.reshape((ng,) * depth + (m,))  # axes: last gait first, ..., first gait
        value = value.reshape(-1, ng, m).max(axis=0) if depth > 1 else value
        return np.argmax(value, axis=0).astype(np.int64)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.int64], Any]:
        """SB3's signature; ``episode_start`` all true (the evaluator's first decision) resets."""
        obs = np.asarray(observation, dtype=np.float32)
        start = episode_start is not None and bool(np.all(episode_start))
        if start or not self._started:
            self._restart()
        if obs.shape != self.obs.shape or not np.array_equal(obs, self.obs):
            raise ValueError(
                f"observation of shape {obs.shape} is not the Oracle's twin's {self.obs.shape}: "
                "evaluate it on the batch backend with epsilon 0 and the env_kwargs and test "
                "seeds it was built with, one predict per decision"
            )
        if self.decision >= self.config.n_decisions:
            raise ValueError("predict called after the end of the lifespan: reset with "
                             "episode_start true")  # fmt: skip
        actions = self._choose()
        self._twin.step(self._rngs, actions)
        self.decision += 1
        return actions, state
