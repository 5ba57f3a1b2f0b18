"""Contracts of MicroRobotChemotaxis-v0: checkers, determinism, serialisation, rewards, timing."""

import json
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import microrobot_env
from microrobot_env import CASES, Gait, helix_vector, make_config, steering_step

ENV_ID = "MicroRobotChemotaxis-v0"
SETTINGS = [
    dict(case=case, reward=reward, n_memory=nt, **noise)
    for case in ("I", "II", "III", "IV")
    for reward in (("R1",) if case == "I" else ("R1", "R2"))
    for nt in (2, 4)
    for noise in ({}, {"sensing_noise": 0.08, "motility_noise": 0.06})
]


def ids(kw):
    return "-".join(f"{v}" for v in kw.values())


@pytest.mark.parametrize("kwargs", SETTINGS, ids=ids)
def test_checkers_pass(kwargs):
    env = gym.make(ENV_ID, t_life=3.0, **kwargs)
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=True)


def rollout(env, seed, n=50, actions=None):
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for k in range(n):
        a = int(rng.integers(2)) if actions is None else actions[k]
        obs, r, term, trunc, info = env.step(a)
        out.append(np.append(obs, [r, info["gain"], *info["position"]]))
    return np.concatenate(out)


@pytest.mark.parametrize("noise", [{}, {"sensing_noise": 0.1, "motility_noise": 0.1}])
def test_same_seed_same_rollout(noise):
    a = rollout(gym.make(ENV_ID, case="IV", **noise), seed=7)
    b = rollout(gym.make(ENV_ID, case="IV", **noise), seed=7)
    c = rollout(gym.make(ENV_ID, case="IV", **noise), seed=8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_pickle_and_spec_json_round_trip():
    env = gym.make(ENV_ID, case="II", n_memory=2, reward="R2", field={"kind": "radial"})
    env.reset(seed=1)
    env.step(0)
    clone = pickle.loads(pickle.dumps(env))
    assert np.array_equal(clone.step(1)[0], env.step(1)[0])
    spec = gym.spec(ENV_ID)
    assert spec.id == ENV_ID
    text = env.spec.to_json()
    again = gym.make(gym.envs.registration.EnvSpec.from_json(text))
    assert json.loads(again.spec.to_json())["kwargs"] == json.loads(text)["kwargs"]
    assert np.array_equal(rollout(again, 3), rollout(gym.make(env.spec), 3))


def test_make_vec():
    vec = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="sync", case="IV", t_life=2.0)
    obs, info = vec.reset(seed=0)
    assert obs.shape == (3, 8)
    obs, r, term, trunc, info = vec.step(np.array([0, 1, 0]))
    assert r.shape == (3,) and info["gain"].shape == (3,)
    vec.close()


def test_timing_and_spaces_follow_spec():
    cfg = make_config(case="IV", n_memory=4)
    assert cfg.omega == pytest.approx(18.6698, abs=1e-4)
    assert cfg.decision_interval == pytest.approx(0.0841, abs=1e-4)
    assert cfg.n_substeps == 42 and cfg.dt * 42 == pytest.approx(cfg.decision_interval)
    assert make_config(case="I").omega == pytest.approx(13.0)
    eq5 = make_config(case="I", omega_convention="eq5").omega
    assert eq5 == pytest.approx((2.1 * 5.5 + 1.9 * 7.5) / 2)
    env = gym.make(ENV_ID, case="IV", n_memory=4)
    assert env.action_space == gym.spaces.Discrete(2)
    assert env.observation_space.shape == (8,) and env.observation_space.dtype == np.float32
    assert np.all(np.isfinite(env.observation_space.high))
    obs, info = env.reset(seed=0)
    steps, trunc = 0, False
    while not trunc:
        obs, r, term, trunc, info = env.step(steps % 2)
        assert not term
        steps += 1
    assert steps == cfg.n_decisions - 3  # warm-up intervals happen in reset
    assert info["time"] == pytest.approx(cfg.n_decisions * cfg.decision_interval)
    assert abs(info["time"] - 80.0) <= cfg.decision_interval / 2


def test_alternating_centreline_turns_with_midpoint_not_with_eq5():
    """Case I: an alternating period turns 2 pi exactly with eq5, 2.77 deg short with midpoint."""
    for conv, deficit in (("eq5", 0.0), ("midpoint", 2.77)):
        cfg = make_config(case="I", n_memory=2, omega_convention=conv)
        turn = sum(g.angular_frequency * cfg.decision_interval for g in cfg.gaits)
        assert math.degrees(2 * math.pi - turn) == pytest.approx(deficit, abs=0.01)


def test_info_keys_and_start_options():
    env = gym.make(ENV_ID, case="IV")
    t, n = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    obs, info = env.reset(
        seed=0, options={"position": [1, 2, 3], "tangent": t, "normal": n, "gait": 0}
    )
    keys = {
        "time",
        "position",
        "tangent",
        "normal",
        "binormal",
        "concentration",
        "gain",
        "gait",
        "helix",
        "theta_h",
    }
    assert keys <= set(info)
    _, _, _, _, info2 = env.step(0)
    assert set(info2) == set(info)
    env2 = gym.make(ENV_ID, case="IV", warmup="none")
    _, info = env2.reset(seed=0, options={"position": [1, 2, 3], "tangent": t, "normal": n})
    assert np.array_equal(info["position"], [1, 2, 3]) and info["gain"] == 0.0
    assert np.allclose(info["binormal"], np.cross(t, n))
    assert info["gait"] == 1  # the larger curvature


def test_r1_and_r2_equal_hand_computation():
    env = gym.make(ENV_ID, case="IV", n_memory=4, warmup="none", reward="R1", sensing_noise=0.05)
    obs, info = env.reset(seed=5)
    cfg = env.unwrapped.config
    sensed = [info["c_sensed"]] * 4  # memory starts as copies of the start sample
    actions = [0, 0, 1, 0, 1, 1, 1, 0, 0, 1]
    r1_norm = 4 * 1.0 * abs(CASES["IV"][0].radius - CASES["IV"][1].radius)
    for a in actions:
        obs, r, _, _, info = env.step(a)
        sensed.insert(0, info["c_sensed"])
        assert info["c_sensed"] != info["concentration"]  # noise reaches the memory
        assert r == pytest.approx((sensed[0] - sensed[4]) / r1_norm, rel=1e-12)
        assert r == pytest.approx(
            (np.mean(sensed[:4]) - np.mean(sensed[1:5]))
            / (1.0 * abs(CASES["IV"][0].radius - CASES["IV"][1].radius)),
            rel=1e-9,
        )
        mem = np.array(sensed[:4])
        assert np.allclose(obs[0::2], (mem - mem.mean()) * cfg.kbar, atol=1e-5)
        assert np.allclose(obs[1::2][0], 2 * (CASES["IV"][a].kappa - 6.5) / 2.0)
        h = helix_vector(CASES["IV"][a], info["tangent"], info["binormal"])
        assert np.allclose(info["helix"], h, atol=1e-12)
        assert info["reward_r2"] == pytest.approx(h[1], abs=1e-12)
        assert info["theta_h"] == pytest.approx(math.degrees(math.acos(h[1])), abs=1e-9)


def test_r2_is_the_helix_alignment():
    env = gym.make(ENV_ID, case="II", reward="R2")
    env.reset(seed=2)
    _, r, _, _, info = env.step(1)
    assert r == info["reward_r2"] == pytest.approx(float(info["helix"] @ [0, 1, 0]))


@pytest.mark.parametrize("case, expected", [("II", 162.10), ("III", 0.27), ("IV", 17.23)])
def test_steering_step(case, expected):
    assert steering_step(*CASES[case]) == pytest.approx(expected, abs=0.02)


def test_custom_gaits_and_more_than_two():
    env = gym.make(ENV_ID, gaits=[(2.0, 5.0, 1.0), (2.0, 6.0, 3.0), Gait(1.5, 8.0, -1.0)])
    assert env.action_space.n == 3
    obs, _ = env.reset(seed=0)
    for a in (0, 1, 2):
        env.step(a)
    assert env.observation_space.contains(obs)


def test_radial_field_points_to_its_source():
    field = microrobot_env.RadialField(source=(1.0, 2.0, 3.0), gradient=2.0, c0=10.0)
    r = np.array([[4.0, 6.0, 3.0]])
    assert field.concentration(r)[0] == pytest.approx(10.0 - 2.0 * 5.0)
    assert np.allclose(field.gradient_direction(r)[0], [-0.6, -0.8, 0.0])
    eps = 1e-6
    grad = [
        (field.concentration(r + eps * e) - field.concentration(r - eps * e))[0] / (2 * eps)
        for e in np.eye(3)
    ]
    assert np.allclose(grad / np.linalg.norm(grad), field.gradient_direction(r)[0], atol=1e-6)
    g = microrobot_env.GaussianField()
    x = np.array([[3.0, 10.0, 1.0]])
    grad = [
        (g.concentration(x + eps * e) - g.concentration(x - eps * e))[0] / (2 * eps)
        for e in np.eye(3)
    ]
    assert np.allclose(grad / np.linalg.norm(grad), g.gradient_direction(x)[0], atol=1e-6)


def test_haar_orientations_are_uniform():
    env = gym.make(ENV_ID, case="IV", warmup="none")
    t = np.array([env.reset(seed=s)[1]["tangent"] for s in range(2000)])
    assert np.abs(t.mean(axis=0)).max() < 0.06
    assert np.abs((t**2).mean(axis=0) - 1 / 3).max() < 0.04


def test_each_field_class_carries_the_kind_id_its_kernel_branches_on():
    from microrobot_env import field_kernels as fk

    kinds = {"linear": fk.LINEAR, "radial": fk.RADIAL, "gaussian": fk.GAUSSIAN}
    for cls in (
        microrobot_env.LinearField,
        microrobot_env.RadialField,
        microrobot_env.GaussianField,
    ):
        field = cls()
        assert cls.kind_id == kinds[cls.kind]
        r = np.array([[0.3, -1.2, 2.5]])
        # the batched method is the point kernel, value for value
        assert field.concentration(r)[0] == fk.field_value(cls.kind_id, field.params(), *r[0])
