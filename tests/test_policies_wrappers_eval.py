"""Reference policies on scripted observations, noise wrappers, and the paired evaluation."""

import gymnasium as gym
import numpy as np
import pytest

from microrobot_env import make_config
from microrobot_env.evaluation import evaluate, test_seeds
from microrobot_env.noise import DecisionNoise, MotilityNoise, SensingNoise
from microrobot_env.policies import Alternating, ConstantGait, RandomGait, Shortsighted
from microrobot_experiments.training.evaluate import cli_main as main

ENV_ID = "MicroRobotChemotaxis-v0"


def obs_of(cs, gaits, cfg):
    """Observation from raw concentrations and gait indices (newest first)."""
    cs = np.asarray(cs, dtype=float)
    kstar = cfg.kappa_star[np.asarray(gaits)]
    out = np.empty(2 * len(cs), dtype=np.float32)
    out[0::2] = (cs - cs.mean()) * cfg.kbar
    out[1::2] = kstar
    return out


def test_shortsighted_follows_algorithm_1():
    cfg = make_config(case="IV", n_memory=4)
    pol = Shortsighted(cfg)
    # case IV: gait 0 (kappa 5.5, tau 7.7) has the smaller helix radius, 0.0614 < 0.0845
    assert cfg.gaits[0].radius < cfg.gaits[1].radius
    small, large = 0, 1
    assert pol.predict(obs_of([5, 4, 3, 2], [1, 1, 1, 1], cfg))[0] == small  # newest is max
    assert pol.predict(obs_of([1, 4, 3, 2], [0, 0, 0, 0], cfg))[0] == large  # newest is min
    assert pol.predict(obs_of([3, 4, 1, 2], [0, 1, 1, 1], cfg))[0] == 0  # in between: keep
    assert pol.predict(obs_of([3, 4, 1, 2], [1, 0, 0, 0], cfg))[0] == 1
    assert pol.predict(obs_of([4, 4, 1, 2], [1, 1, 1, 1], cfg))[0] == small  # a tie is a max
    batch = np.stack([obs_of([5, 4, 3, 2], [0] * 4, cfg), obs_of([1, 4, 3, 2], [1] * 4, cfg)])
    assert pol.predict(batch)[0].tolist() == [small, large]


def test_alternating_switches_every_half_memory():
    cfg4 = make_config(case="I", n_memory=4)
    alt = Alternating(cfg4)
    assert alt.predict(obs_of([1, 2, 3, 4], [0, 0, 1, 1], cfg4))[0] == 1
    assert alt.predict(obs_of([1, 2, 3, 4], [1, 0, 0, 1], cfg4))[0] == 1  # one interval: keep
    cfg2 = make_config(case="I", n_memory=2)
    assert Alternating(cfg2).predict(obs_of([1, 2], [0, 1], cfg2))[0] == 1
    assert Alternating(cfg2).predict(obs_of([1, 2], [1, 1], cfg2))[0] == 0
    # in the environment the gait sequence is AABB...
    env = gym.make(ENV_ID, case="I", n_memory=4)
    obs, info = env.reset(seed=0)
    seq = [info["gait"]]
    for _ in range(12):
        obs, *_, info = env.step(int(alt.predict(obs)[0]))
        seq.append(info["gait"])
    runs = np.diff(np.flatnonzero(np.diff(seq)))
    assert np.all(runs == 2)


def test_controls():
    cfg = make_config(case="IV")
    assert ConstantGait(cfg, 1).predict(np.zeros((5, 8)))[0].tolist() == [1] * 5
    a = RandomGait(cfg, seed=1).predict(np.zeros((400, 8)))[0]
    assert set(a.tolist()) == {0, 1} and abs(a.mean() - 0.5) < 0.1
    with pytest.raises(ValueError, match=r"gait=2 is not allowed: use an integer in \[0, 2\)"):
        ConstantGait(cfg, 2)


def rollout(env, seed=3, n=40):
    obs, info = env.reset(seed=seed)
    rows = []
    for k in range(n):
        obs, r, _, _, info = env.step(k % 2)
        rows.append([*obs, r, info["gain"]])
    return np.array(rows)


def test_noise_wrappers_equal_keyword_arguments():
    base = gym.make(ENV_ID, case="IV")
    assert np.array_equal(
        rollout(SensingNoise(gym.make(ENV_ID, case="IV"), 0.08)),
        rollout(gym.make(ENV_ID, case="IV", sensing_noise=0.08)),
    )
    assert np.array_equal(
        rollout(MotilityNoise(gym.make(ENV_ID, case="IV"), 0.06)),
        rollout(gym.make(ENV_ID, case="IV", motility_noise=0.06)),
    )
    assert not np.array_equal(
        rollout(base), rollout(gym.make(ENV_ID, case="IV", sensing_noise=0.08))
    )


def test_sensing_noise_has_the_stated_spread():
    env = gym.make(ENV_ID, case="IV", sensing_noise=0.2, field={"kind": "linear", "gradient": 3.0})
    env.reset(seed=0)
    err = []
    for _ in range(3000):
        *_, info = env.step(0)
        err.append(info["c_sensed"] - info["concentration"])
    assert np.std(err) == pytest.approx(0.2 * 3.0, rel=0.05)
    assert abs(np.mean(err)) < 0.05


def test_motility_noise_spreads_the_heading():
    """sigma_kappa = sigma* kbar: the tangent decorrelates faster with noise than without."""

    def final_tangents(sigma):
        env = gym.make(ENV_ID, case="II", motility_noise=sigma, warmup="none")
        ts = []
        for s in range(40):
            env.reset(
                seed=s, options={"tangent": [1, 0, 0], "normal": [0, 1, 0], "position": [0, 0, 0]}
            )
            for _ in range(60):
                *_, info = env.step(0)
            ts.append(info["tangent"])
        return np.array(ts)

    quiet, noisy = final_tangents(0.0), final_tangents(0.3)
    assert np.allclose(quiet, quiet[0])  # deterministic without noise
    assert np.linalg.norm(noisy.mean(axis=0)) < 0.7


def test_decision_noise_flips_at_rate_epsilon_over_two():
    env = DecisionNoise(gym.make(ENV_ID, case="IV"), 0.3)
    env.reset(seed=0)
    flips = sum(env.step(0)[4]["gait"] != 0 for _ in range(4000))
    assert flips / 4000 == pytest.approx(0.15, abs=0.02)
    with pytest.raises(ValueError, match=r"epsilon=1.5 is not allowed: it must be in \[0, 1.0\]"):
        DecisionNoise(gym.make(ENV_ID), 1.5)
    with pytest.raises(ValueError, match="action=3 is not allowed"):
        env.step(3)


def test_evaluation_is_paired_and_batch_equals_gym():
    kw = dict(case="IV", n_memory=4, sensing_noise=0.05, motility_noise=0.05, t_life=10.0)
    ss = evaluate(Shortsighted(make_config(**kw)), kw, n_tests=4, seed=11, epsilon=0.1)
    gym_ss = evaluate(
        Shortsighted(make_config(**kw)), kw, n_tests=4, seed=11, epsilon=0.1, backend="gym"
    )
    assert np.array_equal(ss.gains, gym_ss.gains)
    a = evaluate("alternating", dict(case="II"), n_tests=5, seed=2, record=True)
    b = evaluate("shortsighted", dict(case="II"), n_tests=5, seed=2, record=True)
    assert np.array_equal(a.trajectories["position"][:, :4], b.trajectories["position"][:, :4])
    assert not np.array_equal(a.gains, b.gains)
    assert a.seeds == b.seeds == test_seeds(2, 5)
    tr = b.trajectories
    assert tr["position"].shape == (5, make_config(case="II").n_decisions + 1, 3)
    assert np.allclose(tr["gain"][:, -1], b.gains)
    assert np.all(tr["gain"][:, 0] == 0.0)


def test_eval_summary_statistics():
    r = evaluate("shortsighted", dict(case="I", n_memory=4), n_tests=20, seed=0)
    s = r.summary()
    assert s["mean"] == pytest.approx(r.gains.mean())
    assert s["sem"] == pytest.approx(r.gains.std(ddof=1) / np.sqrt(20))
    assert s["median"] == pytest.approx(np.median(r.gains))
    assert s["frac_positive"] == np.mean(r.gains > 0)
    # the reference policies behave as the paper describes: shortsighted climbs in case I
    assert s["frac_positive"] == 1.0 and s["mean"] > 5
    alt = evaluate("alternating", dict(case="I", n_memory=4), n_tests=20, seed=0)
    assert abs(alt.mean) < 3 * alt.sem + 1.0


def test_substep_path_and_npz(tmp_path):
    r = evaluate(
        "alternating",
        dict(case="I", n_memory=2, t_life=5.0),
        n_tests=2,
        seed=0,
        record=True,
        substep_stride=4,
    )
    cfg = make_config(case="I", n_memory=2, t_life=5.0)
    path = r.trajectories["path"]
    assert path.shape[1] == (cfg.n_decisions - cfg.n_warmup) * (cfg.n_substeps // 4)
    end = cfg.n_substeps // 4 - 1  # end of the first agent decision, sampled at its last substep
    if cfg.n_substeps % 4 == 0:
        assert np.allclose(path[:, end], r.trajectories["position"][:, cfg.n_warmup + 1])
    r.save(tmp_path / "t.npz")
    data = np.load(tmp_path / "t.npz")
    assert np.array_equal(data["gains"], r.gains)


def test_cli_writes_summary(tmp_path, capsys):
    out = tmp_path / "eval.json"
    assert main(["--case", "II", "--n-tests", "3", "--t-life", "5", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "shortsighted" in text and out.exists()


def test_gym_backend_records_each_test_in_its_own_row():
    """Recorded trajectories agree between backends after the warm-up (NaN in the gym backend,
    which cannot see the warm-up), test by test."""
    kw = dict(case="IV", t_life=3.0, sensing_noise=0.05)
    b = evaluate("shortsighted", kw, n_tests=3, seed=1, record=True, epsilon=0.1)
    g = evaluate("shortsighted", kw, n_tests=3, seed=1, record=True, epsilon=0.1, backend="gym")
    k0 = make_config(**kw).n_warmup + 1
    for key in ("position", "centre", "gain", "theta_h", "kappa", "helix"):
        assert np.isnan(g.trajectories[key][:, :k0]).all(), key
        assert np.array_equal(b.trajectories[key][:, k0:], g.trajectories[key][:, k0:]), key
    assert not np.array_equal(b.trajectories["position"][0], b.trajectories["position"][1])
