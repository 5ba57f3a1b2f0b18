"""The benchmark's physical limits and its oracle: the limit is an upper bound that no policy
tried exceeds (an exhaustive search over short periodic switching patterns included), it equals
its closed form where one exists, and the oracle, which reads the swimmer's state, stays below
it while it turns and holds."""

import numpy as np
import pytest

from microrobot_env.evaluation import evaluate, test_seeds
from microrobot_env.policies import Oracle, Shortsighted
from microrobot_env.settings import make_config
from microrobot_experiments.benchmark.limits import (
    _geometry,
    _jumps,
    add_limits,
    limits,
    pair_credit,
    switching_bound,
)
from microrobot_experiments.benchmark.settings import PAPER_SETTINGS, parse_setting

ENVS = sorted({parse_setting(s)[:2] for s in PAPER_SETTINGS})  # the ten settings' (case, N_T)


class Periodic:
    """Plays a fixed periodic gait pattern from the first decision of every test."""

    def __init__(self, pattern):
        self.pattern = np.asarray(pattern, dtype=np.int64)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        k = 0 if episode_start is not None and np.all(episode_start) else int(state)
        a = np.full(len(observation), self.pattern[k % len(self.pattern)], dtype=np.int64)
        return a, k + 1


def patterns(max_period):
    for p in range(1, max_period + 1):
        for code in range(2**p):
            yield [(code >> j) & 1 for j in range(p)]


@pytest.mark.parametrize("case,nt", ENVS)
def test_no_periodic_switching_pattern_exceeds_the_limit(case, nt):
    """Every periodic pattern of period <= 5 (62 of them) from 8 starts, 3 s lifespans."""
    ekw = {"case": case, "n_memory": nt, "t_life": 3.0}
    lim = limits(make_config(**ekw))
    best = -np.inf
    for pat in patterns(5):
        best = max(best, evaluate(Periodic(pat), ekw, n_tests=8, seed=3).gains.max())
    assert best < lim.limit <= lim.hard_limit
    assert best > 0.3 * lim.limit  # the search reaches a fair part of the bound: it is no sham


def brute_force_bound(cfg):
    """The bound of docs/benchmark.md by enumerating every gait sequence."""
    step, turn, d_radius, slack = _jumps(cfg)
    _, radius, _ = _geometry(cfg)
    n, best = cfg.n_decisions, -np.inf
    for code in range(2**n):
        seq = [(code >> k) & 1 for k in range(n)]
        total = sum(step[g] for g in seq)
        switches = [k for k in range(1, n) if seq[k] != seq[k - 1]]
        for s1, s2 in zip(switches[::2], switches[1::2], strict=False):
            total += pair_credit(d_radius[0, 1], slack[0, 1], (s2 - s1) * turn[seq[s1]])
        if len(switches) % 2:
            total += d_radius[0, 1] + slack[0, 1]
        best = max(best, total)
    return best + 2 * radius.max()


@pytest.mark.parametrize("case,nt", [("I", 2), ("I", 4), ("III", 4), ("IV", 4)])
def test_the_bound_equals_brute_force_over_every_gait_sequence(case, nt):
    """The dynamic programme against all 2^12 sequences of 12 decisions."""
    dt = make_config(case=case, n_memory=nt).decision_interval
    cfg = make_config(case=case, n_memory=nt, t_life=12 * dt)
    assert cfg.n_decisions == 12
    assert switching_bound(cfg) == pytest.approx(brute_force_bound(cfg), rel=1e-12)


def test_the_limit_has_its_closed_forms():
    # planar with exact kinematics: no drift, and at most one |R_1 - R_2| per switch
    cfg = make_config(case="I", n_memory=2, integrator="exact")
    r = [1 / 5.5, 1 / 7.5]
    simple = (cfg.n_decisions - 1) * abs(r[0] - r[1]) + 2 * max(r)
    assert 0.9 * simple < switching_bound(cfg) <= simple * (1 + 1e-12)  # ~ half a turn a step
    assert limits(cfg).drift_limit == 0.0
    # case IV, N_T = 2: switching never pays, so the bound is the drift of the faster helix held
    # for the lifespan (v tau / sqrt(kappa^2 + tau^2) T) plus twice the largest radius
    cfg = make_config(case="IV", n_memory=2, integrator="exact")
    t_life = cfg.n_decisions * cfg.decision_interval
    u = 2.1 * 7.7 / np.hypot(5.5, 7.7)
    assert limits(cfg).drift_limit == pytest.approx(u * t_life, rel=1e-12)
    assert limits(cfg).limit == pytest.approx(u * t_life + 2 * 7.5 / (7.5**2 + 5.7**2))
    assert limits(cfg).hard_limit == pytest.approx(2.1 * t_life)
    # the Euler scheme's discrete helix is a little wider: its bound is a little larger
    assert switching_bound(make_config(case="IV", n_memory=2)) > switching_bound(cfg)


def test_the_limit_scales_with_the_gradient_and_refuses_what_it_does_not_bound():
    base = limits(make_config(case="IV", n_memory=4))
    steep = limits(make_config(case="IV", n_memory=4, field={"kind": "linear", "gradient": 3.0}))
    assert steep.limit == pytest.approx(3 * base.limit)
    with pytest.raises(ValueError, match="motility_noise"):
        limits(make_config(case="IV", n_memory=4, motility_noise=0.05))
    with pytest.raises(ValueError, match="linear field"):
        limits(make_config(case="IV", n_memory=4, field={"kind": "radial"}))


def test_add_limits_scores_rows_by_their_setting():
    """A row of a paper setting (here of a table without the ``setting`` column) gets its
    switching bound, one of a motility-noise variant the hard limit."""
    old = {"case": "IV", "n_memory": "4", "reward": "R1", "mean": "69.0"}
    rows = add_limits([old, {"setting": "IV-4-R1-sigma0.06", "mean": "69.0"}])
    lim = limits(make_config(case="IV", n_memory=4))
    assert rows[0]["limit"] == lim.limit and rows[0]["score"] == pytest.approx(69.0 / lim.limit)
    assert rows[1]["limit"] == lim.hard_limit > lim.limit


@pytest.mark.parametrize("case,nt", ENVS)
def test_the_oracle_stays_below_the_limit(case, nt):
    ekw = {"case": case, "n_memory": nt, "t_life": 6.0}
    lim = limits(make_config(**ekw))
    gains = evaluate(Oracle(ekw, test_seeds(5, 8), depth=2), ekw, n_tests=8, seed=5).gains
    assert gains.max() < lim.limit


def test_the_oracle_turns_and_holds():
    """Case IV, 20 s: from random orientations it ends with its helix along the gradient and
    gains most of the drift limit, far more than shortsighted on the same starts."""
    ekw = {"case": "IV", "n_memory": 4, "t_life": 20.0}
    lim = limits(make_config(**ekw))
    res = evaluate(Oracle(ekw, test_seeds(7, 8), depth=2), ekw, n_tests=8, seed=7, record=True)
    ref = evaluate(Shortsighted(make_config(**ekw)), ekw, n_tests=8, seed=7)
    assert np.all(res.trajectories["theta_h"][:, -1] < 15.0)
    assert res.mean > 0.75 * lim.drift_limit and res.mean > ref.mean + 5.0


def test_the_oracle_refuses_an_environment_that_is_not_its_twin():
    ekw = {"case": "IV", "n_memory": 4, "t_life": 2.0}
    with pytest.raises(ValueError, match="twin"):
        evaluate(Oracle(ekw, test_seeds(1, 4)), ekw, n_tests=4, seed=2)
    with pytest.raises(ValueError, match="depth"):
        Oracle(ekw, test_seeds(1, 4), depth=0)
