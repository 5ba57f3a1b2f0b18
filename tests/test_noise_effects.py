"""Each noise of Sec. IV.C reaches the level it should, shown on scripted episodes.

- decision randomness epsilon: a constant-gait script is overridden by the other gait in a
  fraction epsilon / 2 of its decisions (Eq. 12), through the batched evaluator and the wrapper;
- sensing noise xi: sensed minus true concentration has mean 0 and s.d. xi |k_c|, and the noisy
  value is what the observation (Eq. 13) and R1 (Eq. 16) see;
- motility noise sigma*: in the plane (case I, b = e_z) the heading of a constant-gait swimmer
  diffuses about the noise-free one with variance v^2 (sigma* kbar)^2 T (Euler-Maruyama).
"""

import math

import gymnasium as gym
import numpy as np
import pytest

import microrobot_env  # noqa: F401
from microrobot_env import make_config
from microrobot_env.evaluation import evaluate
from microrobot_env.noise import DecisionNoise
from microrobot_env.policies import ConstantGait

ENV_ID = "MicroRobotChemotaxis-v0"


def _binomial_ok(k: int, n: int, p: float, z: float = 4.5) -> bool:
    return abs(k - n * p) <= z * math.sqrt(n * p * (1 - p)) + 1


@pytest.mark.parametrize("epsilon", [0.0, 0.2, 0.6, 1.0])
def test_decision_randomness_overrides_a_fraction_epsilon_over_two(epsilon):
    kw = {"case": "IV", "n_memory": 4, "t_life": 20.0}
    cfg = make_config(**kw)
    res = evaluate(ConstantGait(cfg, 0), kw, n_tests=60, seed=3, epsilon=epsilon, record=True)
    # gait swum after each agent decision (the warm-up entries are random by design)
    gaits = res.trajectories["gait"][:, cfg.n_warmup + 1 :]
    k, n = int(np.sum(gaits == 1)), gaits.size
    if epsilon == 0.0:
        assert k == 0
    else:
        assert _binomial_ok(k, n, epsilon / 2), (k, n, epsilon / 2)


def test_decision_noise_wrapper_rate_matches():
    env = DecisionNoise(gym.make(ENV_ID, case="II", n_memory=2, t_life=40.0), 0.3)
    switched = total = 0
    for seed in range(5):
        env.reset(seed=seed)
        done = False
        while not done:
            _, _, _, done, info = env.step(0)
            switched += info["gait"] == 1
            total += 1
    assert _binomial_ok(switched, total, 0.15)


@pytest.mark.parametrize("xi, k_c", [(0.08, 1.0), (0.3, 2.5)])
def test_sensing_noise_has_sd_xi_kc_and_feeds_observation_and_r1(xi, k_c):
    field = {"kind": "linear", "gradient": k_c}
    env = gym.make(ENV_ID, case="IV", n_memory=4, sensing_noise=xi, field=field, t_life=80.0)
    cfg = env.unwrapped.config
    errs, sensed = [], []
    obs, info = env.reset(seed=11)
    done = False
    while not done:
        obs, r, _, done, info = env.step(0)
        errs.append(info["c_sensed"] - info["concentration"])
        sensed.append(info["c_sensed"])
        if len(sensed) > cfg.n_memory:
            mem = np.array(sensed[::-1][: cfg.n_memory])  # newest first
            # Eq. 13 on the sensed values
            np.testing.assert_allclose(obs[0::2], (mem - mem.mean()) * cfg.kbar / k_c, atol=2e-4)
            # Eq. 16 on the sensed values
            dropped = sensed[-1 - cfg.n_memory]
            r1 = (sensed[-1] - dropped) / (cfg.n_memory * k_c * cfg.radius_range)
            assert info["reward_r1"] == pytest.approx(r1, rel=1e-9, abs=1e-12)
    errs = np.asarray(errs)
    n = errs.size
    sd = xi * k_c
    assert abs(errs.mean()) < 5 * sd / math.sqrt(n)
    # sample s.d. within ~5 standard errors (s.e. of s.d. ~ sd / sqrt(2 n))
    assert errs.std(ddof=1) == pytest.approx(sd, rel=5 / math.sqrt(2 * n))


def test_no_sensing_noise_means_exact_sensing():
    env = gym.make(ENV_ID, case="IV", n_memory=2, t_life=5.0)
    env.reset(seed=0)
    _, _, _, _, info = env.step(1)
    assert info["c_sensed"] == info["concentration"]


def _heading(t):
    return math.atan2(t[1], t[0])


def _headings(env, seed, options):
    env.reset(seed=seed, options=options)
    phis, done = [], False
    while not done:
        _, _, _, done, info = env.step(0)
        phis.append(_heading(info["tangent"]))
    return np.asarray(phis), info["time"]


@pytest.mark.parametrize("sigma", [0.03, 0.12])
def test_motility_noise_heading_diffuses_at_the_euler_maruyama_rate(sigma):
    kw = dict(case="I", n_memory=4, t_life=4.0, warmup="none")
    options = {"position": [0.0, 0.0, 0.0], "tangent": [1.0, 0.0, 0.0], "normal": [0.0, 1.0, 0.0]}
    phi0, t_end = _headings(gym.make(ENV_ID, **kw), 0, options)
    noisy = gym.make(ENV_ID, motility_noise=sigma, **kw)
    cfg = noisy.unwrapped.config
    dphi = []
    for seed in range(300):
        phi, _ = _headings(noisy, seed, options)
        # heading difference to the noise-free swimmer, unwrapped interval by interval
        dphi.append(np.unwrap(phi - phi0)[-1])
    dphi = np.asarray(dphi)
    v = cfg.gaits[0].v
    expected = v**2 * (sigma * cfg.kbar) ** 2 * t_end
    assert cfg.sigma_tau == 0.0  # planar: no torsion noise
    assert abs(dphi.mean()) < 5 * math.sqrt(expected / dphi.size)
    assert dphi.var(ddof=1) == pytest.approx(expected, rel=5 * math.sqrt(2 / dphi.size))


def test_motility_noise_amplitudes_follow_spec():
    # sigma_kappa = sigma* kbar, sigma_tau = sigma* |taubar| (zero in case II)
    c2 = make_config(case="II", motility_noise=0.06)
    c4 = make_config(case="IV", motility_noise=0.06)
    assert c2.sigma_kappa == pytest.approx(0.06 * 6.5) and c2.sigma_tau == 0.0
    assert c4.sigma_kappa == pytest.approx(0.06 * 6.5)
    assert c4.sigma_tau == pytest.approx(0.06 * 6.7)


def test_noise_levels_change_a_scripted_episode_only_when_nonzero():
    """Same seed: zero noise reproduces the clean episode; each noise alone changes it."""
    base = dict(case="IV", n_memory=4, t_life=10.0, warmup="none")
    cfg = make_config(**base)
    pol = ConstantGait(cfg, 0)
    ref = evaluate(pol, base, n_tests=5, seed=2).gains
    same = evaluate(pol, {**base, "sensing_noise": 0.0, "motility_noise": 0.0}, 5, 2, 0.0).gains
    np.testing.assert_array_equal(ref, same)
    for kw, eps in (({}, 0.3), ({"sensing_noise": 0.08}, 0.0), ({"motility_noise": 0.06}, 0.0)):
        g = evaluate(pol, {**base, **kw}, n_tests=5, seed=2, epsilon=eps).gains
        if kw.get("sensing_noise"):
            # a constant gait ignores what it senses: the path is unchanged
            np.testing.assert_array_equal(g, ref)
        else:
            assert not np.array_equal(g, ref)
