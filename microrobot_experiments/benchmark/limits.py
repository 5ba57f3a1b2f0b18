"""Physical limits of the benchmark's settings, the ``oracle`` reference, and the step that adds
both to a table (:mod:`microrobot_experiments.benchmark.run`; derivation in docs/benchmark.md).

    python -m microrobot_experiments.benchmark.limits            # results/benchmark.csv in place
    python -m microrobot_experiments.benchmark.limits --smoke    # seconds, for tests

For a linear field ``c = c0 + k_c (e . r)`` the gain of a test is ``k_c e . (r_end - r_start)``.
:func:`limits` bounds it for every sequence of gaits, whatever the policy:

- ``hard_limit = k_c v_max T``: no swimmer moves faster than its fastest gait (``T`` the lifespan,
  warm-up included: the gain is counted from the start before the warm-up).
- ``drift_limit = k_c u_max T``: the drift of the fastest helix (``u = v |tau| / sqrt(kappa^2 +
  tau^2)``, its axis speed) held along the gradient for the whole lifespan. It is *not* a bound:
  switching moves the helix centre, so a planar swimmer (``u = 0``) still gains.
- ``limit``: the bound. The centre of the (discrete) helix a gait would trace from the current frame
  moves at ``u_g`` along the helix axis while the gait is held and jumps by at most ``J_ab`` when
  the gait switches; the position lies within the helix radius of its centre. So
  ``gain <= k_c (max over gait sequences of [sum_k u_{g_k} DeltaT + sum_switches J] + 2 R_max)``,
  maximised exactly by dynamic programming over the decisions, and capped by ``hard_limit``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from microrobot_env.fields import LinearField
from microrobot_env.swimmer import SwimmerConfig
from microrobot_experiments.core.seeds import TEST_SEED

__all__ = [
    "LIMIT_COLUMNS",
    "ORACLE",
    "Limits",
    "add_limits",
    "limits",
    "pair_credit",
    "setting_limits",
    "switching_bound",
]

ORACLE = "oracle"
"""The privileged reference (:class:`~microrobot_env.policies.Oracle`), a row of the table."""
LIMIT_COLUMNS = ("limit", "hard_limit", "drift_limit", "score")


@dataclass(frozen=True)
class Limits:
    """Per setting, in concentration units (the gain's): see the module docstring."""

    limit: float
    hard_limit: float
    drift_limit: float


def _geometry(cfg: SwimmerConfig):
    """Per gait: axis speed ``u``, discrete helix radius ``R_d`` and rotation per substep."""
    g = cfg.gait_array
    v, kappa, tau = g[:, 0], g[:, 1], g[:, 2]
    w = np.hypot(kappa, tau)
    u = v * np.abs(tau) / w
    phi = v * w * cfg.dt  # frame rotation per Euler substep
    half = np.where(phi > 0, (phi / 2) / np.sin(np.maximum(phi, 1e-300) / 2), 1.0)
    radius = kappa / w**2 * (1.0 if cfg.integrator == "exact" else half)
    return u, radius, (0.0 if cfg.integrator == "exact" else 1.0) * phi


def _jumps(cfg: SwimmerConfig):
    """Per gait the drift ``u DeltaT`` and the frame's rotation angle over one interval; per pair
    of gaits ``|R_a - R_b|`` and the Euler slack ``min(R_a, R_b) (phi_a + phi_b) / 2`` of a
    switch (0 for exact kinematics)."""
    u, radius, phi = _geometry(cfg)
    d_radius = np.abs(radius[:, None] - radius[None, :])
    slack = np.minimum(radius[:, None], radius[None, :]) * (phi[:, None] + phi[None, :]) / 2
    np.fill_diagonal(slack, 0.0)
    g = cfg.gait_array
    turn = g[:, 0] * np.hypot(g[:, 1], g[:, 2]) * cfg.decision_interval
    return u * cfg.decision_interval, turn, d_radius, slack


def pair_credit(d_radius: float, slack: float, angle: float) -> float:
    """Bound of the centre's two jumps of a switch pair ``a -> b -> a`` whose normal turned by at
    most ``angle`` in between: ``|R_a - R_b| 2 sin(min(pi, angle) / 2)`` plus twice the slack."""
    return float(d_radius * 2.0 * math.sin(min(math.pi, angle) / 2.0) + 2.0 * slack)


def switching_bound(cfg: SwimmerConfig) -> float:
    """``max over gait sequences of [drift + jumps] + 2 R_max`` in length units: the furthest the
    swimmer can move along any fixed direction in a lifespan (docs/benchmark.md).

    Two gaits: the switches alternate ``a -> b``, ``b -> a``, so the jumps pair up, ``(s1, s2),
    (s3, s4), ...``, each pair bounded by :func:`pair_credit` of the rotation in between, a last
    unpaired switch by ``J``; the maximum is a dynamic programme over the decisions whose state is
    the gait and, for an open pair, the intervals since it opened. More gaits: every switch ``J``.
    """
    step, turn, d_radius, slack = _jumps(cfg)
    jump = d_radius + slack  # J_ab: one switch a -> b moves the centre by at most this
    _, radius, _ = _geometry(cfg)
    ng, n = cfg.n_gaits, cfg.n_decisions
    if ng != 2:
        best = step.copy()  # best[g]: the largest sum ending with gait g
        for _ in range(n - 1):
            best = np.max(best[:, None] + jump, axis=0) + step
        return float(best.max() + 2.0 * radius.max())
    j_cap = int(math.ceil(math.pi / max(float(turn.min()), 1e-12)))
    credit = np.array(
        [[pair_credit(d_radius[0, 1], slack[0, 1], j * turn[g]) for j in range(j_cap + 1)]
         for g in range(2)]
    )  # fmt: skip
    closed = step.copy()  # closed[g]: no pair open, gait g in the last interval
    opened = np.full((2, j_cap + 1), -np.inf)  # opened[g, j]: a pair open j intervals of g ago
    for _ in range(n - 1):
        other = closed[::-1]
        close = np.max(opened + credit, axis=1)[::-1]  # switch back from the other gait
        new_closed = np.maximum(closed, close) + step
        new_opened = np.full_like(opened, -np.inf)
        new_opened[:, 1] = other + step
        new_opened[:, 2:] = opened[:, 1:-1] + step[:, None]
        new_opened[:, -1] = np.maximum(new_opened[:, -1], opened[:, -1] + step)
        closed, opened = new_closed, new_opened
    return float(max(closed.max(), opened.max() + jump[0, 1]) + 2.0 * radius.max())


def limits(cfg: SwimmerConfig) -> Limits:
    """The limits of one setting (a linear field, no motility noise: the bound's assumptions)."""
    if not isinstance(cfg.field, LinearField):
        raise ValueError(
            f"field={cfg.field.kind!r} is not allowed for the benchmark's limits: they are "
            "derived for a linear field"
        )
    if cfg.motility_noise > 0:
        raise ValueError(
            f"motility_noise={cfg.motility_noise!r} is not allowed for the benchmark's limits: "
            "the bound holds for noise-free kinematics (use 0)"
        )
    t_life = cfg.n_decisions * cfg.decision_interval
    k_c = cfg.field.k_c
    u, _, _ = _geometry(cfg)
    hard = k_c * max(g.v for g in cfg.gaits) * t_life
    return Limits(
        limit=min(hard, k_c * switching_bound(cfg)),
        hard_limit=hard,
        drift_limit=k_c * float(u.max()) * t_life,
    )


def setting_limits(ekw: Mapping[str, Any], seeds: Sequence[int]) -> Limits:
    """The limits of any setting of the benchmark's variants (``ekw``: its ``gym.make``
    keyword arguments; ``seeds``: the reset seeds of its tests, for a source field).

    - a linear field without motility noise: :func:`limits`;
    - with motility noise the bound is ``hard_limit`` (the switching bound assumes noise-free
      helices; the noise changes curvature and torsion, never the speed), ``drift_limit`` that
      of the noise-free gaits;
    - a source field (radial, Gaussian): per test, no gain exceeds the concentration at the
      source less the one at the start, nor ``k_c v_max T`` (``k_c`` the field's largest
      gradient); ``limit`` is the mean over the tests' starts of the smaller of the two.
    """
    from gymnasium.utils import seeding

    from microrobot_env.engine import Swimmers
    from microrobot_env.settings import make_config

    cfg = make_config(**ekw)
    if isinstance(cfg.field, LinearField):
        if cfg.motility_noise == 0:
            return limits(cfg)
        lim = limits(make_config(**{**ekw, "motility_noise": 0.0}))
        return Limits(lim.hard_limit, lim.hard_limit, lim.drift_limit)
    t_life = cfg.n_decisions * cfg.decision_interval
    hard = cfg.field.k_c * max(g.v for g in cfg.gaits) * t_life
    u, _, _ = _geometry(cfg)
    sw = Swimmers(cfg, len(seeds))
    for i, s in enumerate(seeds):
        sw.reset(i, seeding.np_random(int(s))[0])
    peak = float(cfg.field.concentration(np.asarray(cfg.field.source, float)))
    per_test = np.minimum(peak - np.asarray(sw.c_start, float), hard)
    return Limits(float(per_test.mean()), hard, cfg.field.k_c * float(u.max()) * t_life)


def oracle_gains(ekw: Mapping[str, Any], n_tests: int, seed: int) -> list[float]:
    """Test gains of :class:`~microrobot_env.policies.Oracle` on the paired starts of ``seed``."""
    from microrobot_env.evaluation import evaluate, test_seeds
    from microrobot_env.policies import Oracle

    policy = Oracle(ekw, test_seeds(seed, n_tests))
    return evaluate(policy, ekw, n_tests=n_tests, seed=seed).gains.tolist()


def add_limits(
    rows: Sequence[Mapping[str, Any]],
    smoke: bool = False,
    n_tests: int = 1000,
    test_seed: int = TEST_SEED,
) -> list[dict[str, Any]]:
    """``rows`` of the table with ``limit``, ``hard_limit``, ``drift_limit`` and ``score`` (mean /
    limit) from each row's setting (:func:`setting_limits` over the ``n_tests`` test starts of
    ``test_seed``; they matter for a source field only)."""
    from microrobot_env.evaluation import test_seeds
    from microrobot_experiments.benchmark.settings import row_setting, setting_of

    cache: dict[str, Limits] = {}
    out = []
    for r in rows:
        s = setting_of(row_setting(r))
        key = f"{s.case}-{s.n_memory}-{s.variant}"  # the reward changes no limit
        if key not in cache:
            cache[key] = setting_limits(s.env_kwargs(smoke), test_seeds(test_seed, n_tests))
        lim = cache[key]
        mean = float(r["mean"])
        out.append(
            {
                **r,
                "limit": lim.limit,
                "hard_limit": lim.hard_limit,
                "drift_limit": lim.drift_limit,
                "score": mean / lim.limit if math.isfinite(mean) else math.nan,
            }
        )
    return out
