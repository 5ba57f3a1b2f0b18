"""Evaluation of strategies on paired, seeded random starts (the paper's test protocol: every
strategy swims from the same seeded starts).

Test ``i`` of an evaluation with ``seed`` resets the environment with the ``i``-th seed of
``numpy.random.SeedSequence(seed)``: start position, orientation and warm-up gaits depend on the
seed alone, so every policy evaluated with the same ``seed`` swims from the same starts, and
stochastic runs share the same noise streams up to their first diverging action.

Both backends follow SB3's recurrent ``predict`` contract: they pass the ``state`` the policy
returned at the previous decision and ``episode_start`` (true at each test's first decision), so
recurrent policies (sb3-contrib's ``RecurrentPPO``,
:class:`~microrobot_env.policies.AdaptiveSignalling`) carry their memory through a test; the
others ignore both.

The default ``backend="batch"`` advances all tests together, a batch of the stepping engine
(:class:`~microrobot_env.engine.Swimmers`, which the environment steps too), and asks the policy
for a batch of actions per decision (reference policies and SB3 models both accept batched
observations). It draws from each test's generator in exactly the order ``gym.make`` plus
:class:`~microrobot_env.noise.DecisionNoise` do, so it reproduces ``backend="gym"`` bit for
bit (tested), only faster.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from numba import njit, prange
from numpy.typing import NDArray

from microrobot_env import kinematics as kin
from microrobot_env import stats
from microrobot_env.engine import Swimmers
from microrobot_env.io import write_npz
from microrobot_env.mlp import greedy_gait, kernel_mlp
from microrobot_env.noise import DecisionNoise, decision_draws
from microrobot_env.policies import (
    AdaptiveSignalling,
    Alternating,
    ConstantGait,
    RandomGait,
    Shortsighted,
)
from microrobot_env.settings import make_config
from microrobot_env.swimmer import SwimmerConfig

__all__ = ["EvalResult", "evaluate", "make_policy", "test_seeds"]


def test_seeds(seed: int, n_tests: int) -> list[int]:
    """Reset seeds of the ``n_tests`` paired tests of an evaluation with ``seed``."""
    return [int(s) for s in np.random.SeedSequence(seed).generate_state(n_tests)]


test_seeds.__test__ = False  # type: ignore[attr-defined]  # not a pytest test


@dataclass
class EvalResult:
    """Per-test final gains ``c(r_end) - c(r_start)`` and, optionally, the recorded trajectories."""

    gains: NDArray[np.float64]
    seeds: list[int]
    trajectories: dict[str, NDArray[Any]] | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def mean(self) -> float:
        return float(np.mean(self.gains))

    @property
    def sem(self) -> float:
        """Standard error of the mean gain (:func:`microrobot_env.stats.sem`: NaN for one test)."""
        return float(stats.sem(self.gains))

    @property
    def median(self) -> float:
        return float(np.median(self.gains))

    @property
    def frac_positive(self) -> float:
        return float(np.mean(self.gains > 0))

    def summary(self) -> dict[str, Any]:
        return {
            "n_tests": len(self.gains),
            "mean": self.mean,
            "sem": self.sem,
            "median": self.median,
            "frac_positive": self.frac_positive,
            **self.meta,
        }

    def save(self, path: str | Path) -> None:
        """Write the gains, seeds and trajectories to an ``.npz`` file (atomically)."""
        arrays = {"gains": self.gains, "seeds": np.array(self.seeds, dtype=np.uint64)}
        arrays.update(self.trajectories or {})
        write_npz(path, arrays)


POLICIES = {
    "shortsighted": Shortsighted,
    "alternating": Alternating,
    "random": RandomGait,
    "constant": ConstantGait,
    "adaptive": AdaptiveSignalling,
}


def make_policy(name: str, cfg: SwimmerConfig, seed: int = 0) -> Any:
    """A reference policy by name: shortsighted, alternating, random, constant[:<gait>],
    adaptive (:class:`AdaptiveSignalling` with its default parameters)."""
    base, _, arg = name.partition(":")
    if base not in POLICIES:
        raise ValueError(f"policy={name!r} is not allowed: use one of {', '.join(POLICIES)}")
    if base == "random":
        return RandomGait(cfg, seed=seed)
    if base == "constant":
        return ConstantGait(cfg, int(arg) if arg else 0)
    return POLICIES[base](cfg)


def _as_actions(actions: Any, m: int, n_gaits: int) -> NDArray[np.int64]:
    a = np.asarray(actions).reshape(-1)
    if (
        a.shape != (m,)
        or not np.issubdtype(a.dtype, np.integer)
        or a.min() < 0
        or a.max() >= n_gaits
    ):
        raise ValueError(
            f"policy returned actions {actions!r}: expected {m} integer gaits in [0, {n_gaits})"
        )
    return a.astype(np.int64)


class _Recorder:
    """Per-decision arrays: time, position, centre (Eq. 6), gait, kappa, gain, theta_h, helix."""

    def __init__(self, cfg: SwimmerConfig, m: int, n_rec: int) -> None:
        self.cfg = cfg
        self.radius = np.array([g.radius for g in cfg.gaits])
        self.kappa = np.array([g.kappa for g in cfg.gaits])
        # NaN / -1 mark entries never recorded (the warm-up is invisible through the gym API)
        self.position = np.full((m, n_rec, 3), np.nan)
        self.centre = np.full((m, n_rec, 3), np.nan)
        self.gait = np.full((m, n_rec), -1, dtype=np.int64)
        self.gain = np.full((m, n_rec), np.nan)
        self.theta_h = np.full((m, n_rec), np.nan)
        self.helix = np.full((m, n_rec, 3), np.nan)

    def put(
        self,
        k: int,
        frames: NDArray,
        gaits: NDArray,
        outs: NDArray,
        c_start: NDArray,
        rows: slice = slice(None),
    ) -> None:
        """Record decision ``k`` of the swimmers ``rows`` (all of them by default)."""
        self.position[rows, k] = frames[:, 0]
        self.centre[rows, k] = frames[:, 0] + self.radius[gaits, None] * frames[:, 2]
        self.gait[rows, k] = gaits
        self.gain[rows, k] = outs[:, kin.OUT_C_TRUE] - c_start
        self.theta_h[rows, k] = outs[:, kin.OUT_THETA_H]
        self.helix[rows, k] = outs[:, kin.OUT_HELIX]

    def arrays(self) -> dict[str, NDArray]:
        n_rec = self.position.shape[1]
        return {
            "time": np.arange(n_rec) * self.cfg.decision_interval,
            "position": self.position,
            "centre": self.centre,
            "gait": self.gait,
            "kappa": np.where(self.gait >= 0, self.kappa[self.gait], np.nan),
            "gain": self.gain,
            "theta_h": self.theta_h,
            "helix": self.helix,
        }


def evaluate(
    policy: Any,
    env_kwargs: Mapping[str, Any] | None = None,
    n_tests: int = 40,
    seed: int = 0,
    epsilon: float = 0.0,
    record: bool = False,
    substep_stride: int = 0,
    deterministic: bool = True,
    options: Sequence[Mapping[str, Any]] | None = None,
    backend: str = "batch",
) -> EvalResult:
    """Run ``policy`` on ``n_tests`` paired seeded starts; return the final gains.

    ``policy``: anything with SB3's ``predict`` (reference policies, SB3 models) or a name for
    :func:`make_policy`. ``epsilon``: decision randomness (:class:`DecisionNoise`). ``record``:
    keep per-decision trajectories; ``substep_stride > 0`` also keeps the position every that many
    substeps (``path``; batch backend). ``options``: explicit reset options per test.
    """
    env_kwargs = dict(env_kwargs or {})
    cfg = make_config(**env_kwargs)
    if isinstance(n_tests, bool) or not isinstance(n_tests, (int, np.integer)) or n_tests < 1:
        raise ValueError(f"n_tests={n_tests!r} is not allowed: it must be an integer >= 1")
    if not (isinstance(epsilon, (int, float)) and 0.0 <= epsilon <= 1.0):
        raise ValueError(f"epsilon={epsilon!r} is not allowed: it must be in [0, 1]")
    if backend not in ("batch", "gym"):
        raise ValueError(f"backend={backend!r} is not allowed: use 'batch' or 'gym'")
    if options is not None and len(options) != n_tests:
        raise ValueError(f"options has {len(options)} entries: expected n_tests={n_tests}")
    if isinstance(policy, str):
        policy = make_policy(policy, cfg, seed)
    seeds = test_seeds(seed, n_tests)
    net = getattr(policy, "flat_mlp", None)
    if backend == "batch" and net is not None and not record:
        gains = _evaluate_compiled(kernel_mlp(*net), cfg, seeds, epsilon, options)
        if not np.all(np.isfinite(gains)):
            raise FloatingPointError(f"non-finite gains in evaluation: {gains}")
        return EvalResult(gains, seeds, None, {"seed": seed, "epsilon": epsilon})
    run = _evaluate_batch if backend == "batch" else _evaluate_gym
    gains, traj = run(
        policy, cfg, env_kwargs, seeds, epsilon, record, substep_stride, deterministic, options
    )
    if not np.all(np.isfinite(gains)):
        raise FloatingPointError(f"non-finite gains in evaluation: {gains}")
    return EvalResult(gains, seeds, traj, {"seed": seed, "epsilon": epsilon})


def _started(cfg, seeds, options, histories=None):
    """The tests' generators and their swimmers, reset from the seeds (and ``options``)."""
    rngs = [seeding.np_random(s)[0] for s in seeds]
    sw = Swimmers(cfg, len(seeds))
    for i, rng in enumerate(rngs):
        sw.reset(i, rng, options[i] if options else None, histories[i] if histories else None)
    return rngs, sw


def _evaluate_batch(
    policy, cfg, env_kwargs, seeds, epsilon, record, substep_stride, deterministic, options
):
    m, n_dec = len(seeds), cfg.n_decisions
    histories: list[list] = [[] for _ in range(m)]
    rngs, sw = _started(cfg, seeds, options, histories if record else None)
    sw.decision_noise = float(epsilon)
    c_start = sw.c_start
    rec = _Recorder(cfg, m, n_dec + 1) if record else None
    if rec is not None:
        for k in range(cfg.n_warmup + 1):
            rec.put(
                k,
                np.stack([h[k][0] for h in histories]),
                np.array([h[k][1] for h in histories]),
                np.stack([h[k][2] for h in histories]),
                c_start,
            )
    stride = int(substep_stride)
    per_dec = cfg.n_substeps // stride if stride > 0 else 0
    path = np.zeros((m, n_dec * per_dec, 3)) if (record and stride > 0) else None
    traj = np.zeros((m, per_dec, 3)) if path is not None else None
    state: Any = None  # a recurrent policy's state, carried here (SB3's recurrent contract)
    episode_start = np.ones(m, dtype=bool)
    for k in range(cfg.n_warmup, n_dec):
        actions, state = policy.predict(
            sw.obs, state=state, episode_start=episode_start, deterministic=deterministic
        )
        episode_start = np.zeros(m, dtype=bool)
        actions = _as_actions(actions, m, cfg.n_gaits)
        sw.step(rngs, actions, traj=traj, stride=max(stride, 1))
        if rec is not None:
            rec.put(k + 1, sw.frames, sw.gaits, sw.out, c_start)
        if path is not None:
            path[:, k * per_dec : (k + 1) * per_dec] = traj
    gains = sw.out[:, kin.OUT_C_TRUE] - c_start
    arrays = rec.arrays() if rec is not None else None
    if arrays is not None and path is not None:
        arrays["path"] = path[:, cfg.n_warmup * per_dec :]
    return gains, arrays


#: Tests per compiled call of :func:`_greedy_tests` (bounds the pre-drawn motility noise).
COMPILED_CHUNK = 64


def _evaluate_compiled(net, cfg, seeds, epsilon, options) -> NDArray[np.float64]:
    """The greedy tests of an MLP policy, :data:`COMPILED_CHUNK` tests per compiled call; the
    same gains, bit for bit, as the per-decision batch loop (tested)."""
    m = len(seeds)
    rngs, sw = _started(cfg, seeds, options)
    frames, works, obs = sw.frames, sw.works, sw.obs
    n = cfg.n_decisions - cfg.n_warmup
    for lo in range(0, m, COMPILED_CHUNK):
        rows = range(lo, min(m, lo + COMPILED_CHUNK))
        draws = [decision_draws(rngs[i], cfg, n, epsilon) for i in rows]
        u, random_gaits, noise, errors = (np.stack(x) for x in zip(*draws, strict=True))
        sl = slice(rows.start, rows.stop)
        _greedy_tests(
            frames[sl],
            works[sl],
            obs[sl],
            cfg.kernel_params,
            net,
            u,
            random_gaits,
            epsilon,
            noise,
            errors,
        )
    return works[:, kin.OUT_C_TRUE] - sw.c_start


@njit(cache=True, parallel=True)
def _greedy_tests(frames, works, obs, params, net, u, random_gaits, epsilon, noise, errors):
    """Every decision of m tests: the greedy gait of the MLP ``net``
    (:func:`~microrobot_env.mlp.kernel_mlp`), replaced by ``random_gaits[i, k]`` where
    ``u[i, k] < epsilon``, then :func:`~microrobot_env.kinematics.decision_step`. frames (m, 4, 3),
    works (m, 11 + 2 N_T), obs (m, 2 N_T) updated in place; u, random_gaits, errors (m, n);
    noise (m, n, n_sub or 0, 2). Tests are independent: one per thread at a time."""
    params_t, layout, acts, h0, _, _, norms = net
    for i in prange(frames.shape[0]):
        h = np.empty(h0.shape[0])  # scratch of this test
        s = np.empty(h0.shape[0])
        scratch = np.empty(h0.shape[0], dtype=np.int64)
        traj = frames[i, :0]
        for k in range(u.shape[1]):
            if u[i, k] < epsilon:
                gait = random_gaits[i, k]
            else:
                gait = greedy_gait(obs[i], params_t, layout, acts, h, s, scratch, norms)
            kin.decision_step(
                frames[i], works[i], obs[i], params, gait, noise[i, k], errors[i, k], traj, 1
            )


def _evaluate_gym(
    policy, cfg, env_kwargs, seeds, epsilon, record, substep_stride, deterministic, options
):
    import gymnasium as gym

    gains = np.empty(len(seeds))
    rec = _Recorder(cfg, len(seeds), cfg.n_decisions + 1) if record else None
    env = gym.make("MicroRobotChemotaxis-v0", **env_kwargs)
    if epsilon > 0:
        env = DecisionNoise(env, epsilon)
    for i, s in enumerate(seeds):
        obs, info = env.reset(seed=s, options=options[i] if options else None)
        core = env.unwrapped
        done, state, episode_start = False, None, np.ones(1, dtype=bool)
        while not done:
            action, state = policy.predict(
                obs, state=state, episode_start=episode_start, deterministic=deterministic
            )
            episode_start = np.zeros(1, dtype=bool)
            obs, _, _, done, info = env.step(int(np.asarray(action).reshape(())))
            if rec is not None:
                st = core.state
                rec.put(
                    st.decisions,
                    st.frame[None],
                    np.array([st.gait]),
                    st.out[None],
                    np.array([st.c_start]),
                    slice(i, i + 1),
                )
        gains[i] = info["gain"]
    env.close()
    return gains, rec.arrays() if rec is not None else None
