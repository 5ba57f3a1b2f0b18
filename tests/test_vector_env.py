"""The native vector env: bit-identical to gym.make sub-environments, Gymnasium semantics."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import microrobot_env  # noqa: F401  (registers the env)
from microrobot_env.engine import reset_swimmer
from microrobot_env.lanes import LANES, batch_decision_step_lanes, lanes_apply
from microrobot_env.noise import DecisionNoise
from microrobot_env.settings import make_config
from microrobot_env.vector import MicroRobotChemotaxisVectorEnv

ENV_ID = "MicroRobotChemotaxis-v0"


def sync_env(m, epsilon=0.0, mode=AutoresetMode.NEXT_STEP, max_episode_steps=None, **kw):
    def make():
        env = gym.make(ENV_ID, max_episode_steps=max_episode_steps, **kw)
        return DecisionNoise(env, epsilon) if epsilon > 0 else env

    return SyncVectorEnv([make for _ in range(m)], autoreset_mode=mode)


def assert_same(a, b, where):
    """Equal values, dtypes and (for dicts) keys, recursively; object arrays element by element."""
    if isinstance(a, dict):
        assert sorted(a) == sorted(b), where
        for k in a:
            assert_same(a[k], b[k], f"{where}[{k!r}]")
        return
    if isinstance(a, tuple):
        assert len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{k}]")
        return
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape, (where, a.dtype, b.dtype, a.shape, b.shape)
    if a.dtype == object:
        for x, y in zip(a, b, strict=True):
            assert (x is None and y is None) or np.array_equal(x, y), where
    else:
        assert np.array_equal(a, b), where


def compare(m, n_steps, seed=3, epsilon=0.0, mode=AutoresetMode.NEXT_STEP, mes=None, **kw):
    ref = sync_env(m, epsilon, mode, mes, **kw)
    vec = gym.make_vec(
        ENV_ID, m, decision_noise=epsilon, autoreset_mode=mode, max_episode_steps=mes, **kw
    )
    assert isinstance(vec.unwrapped, MicroRobotChemotaxisVectorEnv)
    assert vec.metadata["autoreset_mode"] == mode
    assert_same(vec.reset(seed=seed), ref.reset(seed=seed), "reset")
    rng = np.random.default_rng(seed)
    n_done = 0
    for k in range(n_steps):
        actions = rng.integers(vec.single_action_space.n, size=m)
        got, want = vec.step(actions), ref.step(actions)
        assert_same(got, want, f"step {k}")
        n_done += int(got[3].sum())
    ref.close()
    vec.close()
    return n_done


# Short lifespans so that every run crosses automatic resets; m = 11 leaves a partial lane block.
@pytest.mark.parametrize(
    "kw",
    [
        dict(case="I", n_memory=4),
        dict(case="II", n_memory=2, reward="R2"),
        dict(case="III", n_memory=4, field={"kind": "radial", "source": [5.0, 30.0, 0.0]}),
        dict(case="IV", n_memory=4),
        dict(case="IV", n_memory=4, warmup="none"),
        dict(case="IV", n_memory=3, integrator="exact"),
        dict(case="IV", n_memory=4, sensing_noise=0.1),
        dict(case="IV", n_memory=4, sensing_noise=0.1, motility_noise=0.1),
        dict(case="I", n_memory=2, motility_noise=0.2),
    ],
    ids=lambda kw: "-".join(str(v) for v in kw.values()),
)
def test_bit_identical_to_sync_gym_make(kw):
    assert compare(11, 70, t_life=2.5, **kw) >= 11  # every sub-env finished at least once


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_decision_noise_and_autoreset_modes(mode):
    assert compare(5, 60, epsilon=0.3, mode=mode, case="IV", t_life=2.5, sensing_noise=0.05) >= 5


def test_max_episode_steps_matches_time_limit():
    assert compare(3, 40, mes=7, case="IV", t_life=2.5) >= 3 * 4


def test_sub_env_equals_its_own_gym_make_rollout():
    """Sub-environment 2 of reset(seed=[...]) is gym.make reset with its seed, across resets."""
    m, seeds = 4, [10, 20, 30, 40]
    vec = gym.make_vec(ENV_ID, m, case="IV", t_life=2.0)
    single = gym.make(ENV_ID, case="IV", t_life=2.0)
    obs, _ = vec.reset(seed=seeds)
    o, _ = single.reset(seed=seeds[2])
    assert np.array_equal(obs[2], o)
    rng = np.random.default_rng(0)
    done = False
    resets = 0
    for _ in range(60):
        actions = rng.integers(2, size=m)
        obs, r, term, trunc, info = vec.step(actions)
        if done:  # NEXT_STEP: this step is the reset of the single env
            o, i = single.reset()
            resets += 1
            assert r[2] == 0.0 and not trunc[2]
        else:
            o, rr, _, t, i = single.step(int(actions[2]))
            assert r[2] == rr and trunc[2] == t
        done = bool(trunc[2])
        assert np.array_equal(obs[2], o)
        assert np.array_equal(info["position"][2], i["position"]) and info["gain"][2] == i["gain"]
    assert resets >= 2


def test_lane_kernel_equals_batch_kernel_for_long_runs():
    """The SIMD lane kernel against kinematics.batch_decision_step: 948 decisions, equal bits."""
    from gymnasium.utils import seeding

    from microrobot_env import kinematics as kin

    cfg = make_config(case="IV", n_memory=4)
    assert lanes_apply(cfg.kernel_params)
    assert not lanes_apply(make_config(case="IV", integrator="exact").kernel_params)
    assert not lanes_apply(make_config(case="IV", motility_noise=0.1).kernel_params)
    m = 2 * LANES + 3
    states = [reset_swimmer(seeding.np_random(i)[0], cfg) for i in range(m)]
    a = [np.stack([getattr(s, k) for s in states]) for k in ("frame", "work", "obs")]
    b = [x.copy() for x in a]
    rng = np.random.default_rng(1)
    errs = 0.1 * rng.standard_normal(m)
    for _ in range(cfg.n_decisions - cfg.n_warmup):
        acts = rng.integers(2, size=m)
        kin.batch_decision_step(
            *a, cfg.kernel_params, acts, np.zeros((m, 0, 2)), errs, np.zeros((m, 0, 3)), 1
        )
        batch_decision_step_lanes(*b, cfg.kernel_params, acts, errs)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)
    # and the frames stayed orthonormal (the physics, not just agreement)
    t, n, bb = a[0][:, 1], a[0][:, 2], a[0][:, 3]
    assert np.allclose(np.einsum("ij,ij->i", t, n), 0, atol=1e-9)
    assert np.allclose(np.cross(t, n), bb, atol=1e-9)


def test_seeds_reset_mask_and_spaces():
    vec = gym.make_vec(ENV_ID, 3, case="IV", t_life=2.0)
    assert vec.action_space == gym.spaces.MultiDiscrete([2, 2, 2])
    assert vec.observation_space.shape == (3, 8) and vec.single_observation_space.shape == (8,)
    o1, _ = vec.reset(seed=5)
    o2, _ = vec.reset(seed=[5, 6, 7])
    assert np.array_equal(o1, o2)
    assert vec.unwrapped.np_random_seed == (5, 6, 7)
    vec.step(np.array([0, 1, 0]))
    before, _, _, _, _ = vec.step(np.array([0, 1, 0]))
    mask = np.array([False, True, False])
    obs, info = vec.reset(seed=[None, 6, None], options={"reset_mask": mask})
    assert np.array_equal(obs[1], o2[1]) and np.array_equal(obs[0], before[0])
    assert info["_gain"].tolist() == [False, True, False] and info["time"][0] == 0.0
    vec.close()
    opts = {"position": [1.0, 2.0, 3.0], "tangent": [1.0, 0, 0], "normal": [0, 1.0, 0]}
    vec = gym.make_vec(ENV_ID, 3, case="IV", warmup="none")
    _, info = vec.reset(seed=0, options=opts)
    assert np.array_equal(info["position"], np.tile([1.0, 2.0, 3.0], (3, 1)))
    assert np.array_equal(info["binormal"], np.tile([0.0, 0.0, 1.0], (3, 1)))


def test_errors_name_the_parameter():
    with pytest.raises(ValueError, match="num_envs=0"):
        MicroRobotChemotaxisVectorEnv(0)
    with pytest.raises(ValueError, match="decision_noise=1.5"):
        MicroRobotChemotaxisVectorEnv(2, decision_noise=1.5)
    with pytest.raises(ValueError, match="autoreset_mode='later'"):
        MicroRobotChemotaxisVectorEnv(2, autoreset_mode="later")
    with pytest.raises(ValueError, match="max_episode_steps=0"):
        MicroRobotChemotaxisVectorEnv(2, max_episode_steps=0)
    with pytest.raises(ValueError, match="case='V'"):
        MicroRobotChemotaxisVectorEnv(2, case="V")
    vec = MicroRobotChemotaxisVectorEnv(2)
    with pytest.raises(RuntimeError, match="before reset"):
        vec.step(np.array([0, 0]))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="actions="):
        vec.step(np.array([0, 2]))
    with pytest.raises(ValueError, match="actions="):
        vec.step(np.array([0.0, 1.0]))
    with pytest.raises(ValueError, match="seed has 3 entries"):
        vec.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": [True, False]})


def test_disabled_autoreset_requires_explicit_reset():
    vec = MicroRobotChemotaxisVectorEnv(2, autoreset_mode="Disabled", case="IV", t_life=1.0)
    vec.reset(seed=0)
    trunc = np.zeros(2, dtype=bool)
    while not trunc.any():
        _, _, _, trunc, _ = vec.step(np.array([0, 1]))
    with pytest.raises(RuntimeError, match="DISABLED"):
        vec.step(np.array([0, 1]))
    vec.reset(options={"reset_mask": trunc})
    vec.step(np.array([0, 1]))


def test_step_without_infos_is_step_less_the_per_step_infos():
    # the SB3 adapter's step: same transitions, and the same final observations and infos
    kw = dict(case="IV", t_life=1.0, sensing_noise=0.05, decision_noise=0.1)
    full, lean = (MicroRobotChemotaxisVectorEnv(3, autoreset_mode="SameStep", **kw) for _ in "ab")
    full.reset(seed=7)
    lean.reset(seed=7)
    rng = np.random.default_rng(1)
    ends = 0
    for _ in range(25):
        actions = rng.integers(2, size=3)
        *a, info_a = full.step(actions)
        *b, info_b = lean._step(actions, with_infos=False)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
        if a[3].any():
            ends += 1
            assert set(info_b) == {"final_obs", "_final_obs", "final_info", "_final_info"}
            for i in np.flatnonzero(a[3]):
                np.testing.assert_array_equal(info_a["final_obs"][i], info_b["final_obs"][i])
            for key, value in info_a["final_info"].items():
                np.testing.assert_array_equal(value, info_b["final_info"][key])
        else:
            assert info_b == {} and "gain" in info_a
    assert ends >= 2


def test_sb3_vec_env_equals_dummy_vec_env():
    from stable_baselines3.common.vec_env import DummyVecEnv

    from microrobot_env.agents.vec_env import MicroRobotChemotaxisSB3VecEnv

    kw = dict(case="IV", t_life=2.0, sensing_noise=0.05)
    ours = MicroRobotChemotaxisSB3VecEnv(3, **kw)
    ref = DummyVecEnv([lambda: gym.make(ENV_ID, **kw) for _ in range(3)])
    ours.seed(4)
    ref.seed(4)
    assert np.array_equal(ours.reset(), ref.reset())
    rng = np.random.default_rng(0)
    n_done = 0
    for _ in range(60):
        actions = rng.integers(2, size=3)
        o1, r1, d1, i1 = ours.step(actions)
        o2, r2, d2, i2 = ref.step(actions)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(d1, d2)
        assert r1.dtype == r2.dtype and d1.dtype == d2.dtype
        for a, b in zip(i1, i2, strict=True):
            assert a["TimeLimit.truncated"] == b["TimeLimit.truncated"]
            if "terminal_observation" in b:
                assert np.array_equal(a["terminal_observation"], b["terminal_observation"])
                assert a["gain"] == b["gain"]
        n_done += int(d1.sum())
    assert n_done >= 3
    opts = {"position": [1.0, 2.0, 3.0], "tangent": [1.0, 0, 0], "normal": [0, 1.0, 0]}
    ours.set_options([{}, opts, {}])
    ours.reset()
    start = ours.venv.swimmers.c_start[1]  # the field at the start position of the options
    assert start == ours.venv.config.field.concentration(np.array([1.0, 2.0, 3.0]))
    assert ours.venv.swimmers.c_start[0] != start
    assert ours.get_attr("render_mode") == [None] * 3


def _sb3_pair(m, epsilon=0.0, mes=None, **kw):
    """The adapter and DummyVecEnv over Monitor(gym.make) environments of the same swimmers."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from microrobot_env.agents.vec_env import MicroRobotChemotaxisSB3VecEnv

    def make():
        env = gym.make(ENV_ID, max_episode_steps=mes, **kw)
        return Monitor(DecisionNoise(env, epsilon) if epsilon > 0 else env)

    ours = MicroRobotChemotaxisSB3VecEnv(m, decision_noise=epsilon, max_episode_steps=mes, **kw)
    return ours, DummyVecEnv([make for _ in range(m)])


def test_sb3_vec_env_keeps_monitor_episode_records():
    ours, ref = _sb3_pair(3, t_life=1.5, sensing_noise=0.05)
    ours.seed(2)
    ref.seed(2)
    assert np.array_equal(ours.reset(), ref.reset())
    rng = np.random.default_rng(1)
    records = 0
    for _ in range(45):
        actions = rng.integers(2, size=3)
        *_, i1 = ours.step(actions)
        *_, i2 = ref.step(actions)
        for a, b in zip(i1, i2, strict=True):
            assert ("episode" in a) == ("episode" in b)
            if "episode" in b:
                assert (a["episode"]["r"], a["episode"]["l"]) == (
                    b["episode"]["r"],
                    b["episode"]["l"],
                )
                assert type(a["episode"]["r"]) is type(b["episode"]["r"]) and a["episode"]["t"] >= 0
                records += 1
    assert records >= 6


def test_sb3_vec_env_indices_and_wrappers_call_by_call():
    from stable_baselines3.common.monitor import Monitor

    ours, ref = _sb3_pair(3, epsilon=0.1, mes=12, case="IV", t_life=2.0)
    ours.seed(4)
    ref.seed(4)
    assert np.array_equal(ours.reset(), ref.reset())
    step = lambda env, a: env.step(np.asarray(a))  # noqa: E731
    assert np.array_equal(step(ours, [0, 1, 0])[0], step(ref, [0, 1, 0])[0])
    # get_attr / set_attr honour indices
    for env in (ours, ref):
        env.set_attr("lesson", 7, indices=[0])
        env.set_attr("lesson", 9, indices=2)
    for idx in (None, [0], [0, 2], 1):
        if idx is None or idx == 1:
            with pytest.raises(AttributeError):
                ref.get_attr("lesson", indices=idx)
            with pytest.raises(AttributeError):
                ours.get_attr("lesson", indices=idx)
        else:
            assert ours.get_attr("lesson", indices=idx) == ref.get_attr("lesson", indices=idx)
    assert ours.get_attr("np_random_seed") == ref.get_attr("np_random_seed") == [4, 5, 6]
    assert ours.get_attr("action_space", [1]) == ref.get_attr("action_space", [1])
    assert ours.get_attr("observation_space", [2]) == ref.get_attr("observation_space", [2])
    assert ours.env_method("get_wrapper_attr", "lesson", indices=[2]) == [9]
    # env_method("reset") resets the indexed sub-environment alone and returns (obs, info)
    for kw in ({}, {"seed": 11}):
        ((o1, info1),) = ours.env_method("reset", indices=[1], **kw)
        ((o2, info2),) = ref.env_method("reset", indices=[1], **kw)
        assert np.array_equal(o1, o2) and sorted(info1) == sorted(info2)
        for key in info2:
            np.testing.assert_array_equal(info1[key], info2[key])
        for _ in range(14):  # the others go on; TimeLimit (12) ends episodes with records
            a = [1, 0, 1]
            (x1, r1, d1, i1), (x2, r2, d2, i2) = step(ours, a), step(ref, a)
            assert np.array_equal(x1, x2) and np.array_equal(r1, r2) and np.array_equal(d1, d2)
            for a1, a2 in zip(i1, i2, strict=True):
                assert a1.get("episode", {}).get("l") == a2.get("episode", {}).get("l")
                assert a1.get("episode", {}).get("r") == a2.get("episode", {}).get("r")
    assert ours.env_method("render", indices=[0, 1]) == [None, None]
    # env_is_wrapped per sub-environment, as gym.make + Monitor (+ TimeLimit, DecisionNoise)
    for wrapper in (
        Monitor,
        gym.wrappers.TimeLimit,
        DecisionNoise,
        gym.wrappers.OrderEnforcing,
        gym.wrappers.RecordEpisodeStatistics,
        gym.ObservationWrapper,
    ):
        for idx in (None, [2]):
            assert ours.env_is_wrapped(wrapper, idx) == ref.env_is_wrapped(wrapper, idx), wrapper
    plain, plain_ref = _sb3_pair(2, t_life=1.0)
    assert plain.env_is_wrapped(gym.wrappers.TimeLimit) == [False, False]
    assert plain.env_is_wrapped(DecisionNoise) == plain_ref.env_is_wrapped(DecisionNoise)
    # what one lane of the batched kernel cannot do is refused, naming what can
    with pytest.raises(ValueError, match="'decision_noise' is shared by the 3 sub-environments"):
        ours.set_attr("decision_noise", 0.2, indices=[0])
    ours.set_attr("decision_noise", 0.2)
    assert ours.get_attr("decision_noise") == [0.2] * 3
    with pytest.raises(ValueError, match="env_method\\('step'\\) is not allowed"):
        ours.env_method("step", 0, indices=[0])
    with pytest.raises(IndexError, match="indices=\\[3\\] is not allowed"):
        ours.get_attr("config", indices=[3])


def test_vec_monitor_on_the_adapter_counts_each_episode_once():
    from stable_baselines3.common.vec_env import VecMonitor

    ours, _ = _sb3_pair(4, t_life=1.0)
    with pytest.warns(UserWarning, match="Monitor"):
        env = VecMonitor(ours)
    env.seed(0)
    env.reset()
    records = []
    for _ in range(3 * 12):
        *_, infos = env.step(np.zeros(4, dtype=np.int64))
        records += [i["episode"] for i in infos if "episode" in i]
    length = ours.venv.config.n_decisions - ours.venv.config.n_warmup
    assert len(records) == 4 * (36 // length) and {r["l"] for r in records} == {length}


@pytest.mark.parametrize("algo", ["PPO", "A2C"])
def test_sb3_on_policy_algorithms_log_returns_without_vec_monitor(algo):
    import stable_baselines3 as sb3

    from microrobot_env.agents.vec_env import MicroRobotChemotaxisSB3VecEnv

    env = MicroRobotChemotaxisSB3VecEnv(8, case="IV", t_life=2.0)
    extra = dict(n_steps=32, batch_size=64, n_epochs=1) if algo == "PPO" else dict(n_steps=8)
    model = getattr(sb3, algo)("MlpPolicy", env, seed=0, device="cpu", **extra)
    model.learn(256)
    assert len(model.ep_info_buffer) > 0  # what rollout/ep_rew_mean is the mean of


@pytest.mark.filterwarnings("ignore:The environment is already wrapped with a `Monitor`")
@pytest.mark.parametrize("algo", ["PPO", "A2C"])
def test_sb3_on_policy_algorithms_train_on_the_adapter(algo):
    import stable_baselines3 as sb3
    from stable_baselines3.common.vec_env import VecMonitor

    from microrobot_env.agents.vec_env import MicroRobotChemotaxisSB3VecEnv

    env = VecMonitor(MicroRobotChemotaxisSB3VecEnv(8, case="IV", t_life=2.0))
    extra = dict(n_steps=32, batch_size=64, n_epochs=1) if algo == "PPO" else dict(n_steps=8)
    model = getattr(sb3, algo)("MlpPolicy", env, seed=0, device="cpu", **extra)
    model.learn(512)
    assert model.num_timesteps >= 512
    assert len(model.ep_info_buffer) > 0  # episodes finished and were counted by VecMonitor
    actions, _ = model.predict(env.reset(), deterministic=True)
    assert actions.shape == (8,)
