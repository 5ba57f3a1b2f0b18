"""Contracts of `microrobot_env.agents.DoubleDQN` on a tiny stand-in environment.

The double-Q target against a hand computation, the episode-based schedules of Table III
(gradient steps, epsilon, learning rate, target copies), the buffer bookkeeping, same-seed
determinism, save/load and exact resume, and the numba forward pass against torch.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from microrobot_env.agents import (
    DoubleDQN,
    ExponentialEpsilon,
    InverseTimeDecay,
    double_q_target,
    paper_protocol,
)

th.set_num_threads(1)


class TinyEnv(gym.Env):
    """Fixed-length episodes (truncated after `length` steps), 4-d observation, 2 actions.

    The reward favours action 1 when obs[0] > 0, so there is something to learn. A hidden warm-up
    of `warmup` random steps runs inside reset(), as in the chemotaxis env.
    """

    def __init__(self, length: int = 7, warmup: int = 2) -> None:
        self.observation_space = spaces.Box(-5.0, 5.0, (4,), np.float32)
        self.action_space = spaces.Discrete(2)
        self.length = length
        self.warmup = warmup

    def _obs(self) -> np.ndarray:
        return self.state.astype(np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.state = self.np_random.normal(size=4)
        for _ in range(self.warmup):
            self.state = 0.9 * self.state + 0.1 * self.np_random.normal(size=4)
        self.t = 0
        return self._obs(), {}

    def step(self, action):
        reward = float((1.0 if action == 1 else -1.0) * np.sign(self.state[0]))
        self.state = 0.9 * self.state + 0.3 * self.np_random.normal(size=4)
        self.t += 1
        info = {"gain": float(self.state[1]), "theta_h": float(self.t)}
        return self._obs(), reward, False, self.t >= self.length, info


def make_agent(seed: int = 0, **overrides) -> DoubleDQN:
    kwargs = paper_protocol("R1", **overrides)
    return DoubleDQN(env=TinyEnv(), seed=seed, **kwargs)


def q_params(model: DoubleDQN) -> list[np.ndarray]:
    return [p.detach().numpy().copy() for p in model.q_net.parameters()]


# ---- Eq. 10 -------------------------------------------------------------------------------------
def test_double_q_target_matches_hand_computation_and_differs_from_vanilla():
    # Online and target nets disagree on the argmax in rows 0 and 1.
    q_online = th.tensor([[1.0, 2.0], [3.0, 0.5], [0.0, 0.1]])
    q_target = th.tensor([[10.0, -4.0], [-2.0, 7.0], [1.0, 5.0]])
    rewards = th.tensor([[0.5], [-1.0], [2.0]])
    dones = th.tensor([[0.0], [0.0], [1.0]])
    gamma = 0.9
    got = double_q_target(q_online, q_target, rewards, dones, gamma)
    # row 0: online picks a=1 -> Q^-=-4; row 1: online picks a=0 -> Q^-=-2; row 2: terminal
    expected = th.tensor([[0.5 + 0.9 * -4.0], [-1.0 + 0.9 * -2.0], [2.0]])
    assert th.allclose(got, expected)
    vanilla = rewards + (1 - dones) * gamma * q_target.max(dim=1, keepdim=True).values
    assert not th.allclose(got[:2], vanilla[:2])
    assert th.allclose(got[2], vanilla[2])


def test_train_step_loss_is_mse_to_double_q_target():
    model = make_agent(seed=3)
    model._setup_learn(10, None)
    rng = np.random.default_rng(0)
    buf = model.replay_buffer
    n = 5
    obs, nxt = rng.normal(size=(n, 4)), rng.normal(size=(n, 4))
    acts, rew = np.array([0, 1, 1, 0, 1]), rng.normal(size=n)
    done = np.array([0, 0, 1, 0, 0], dtype=np.float32)
    for i in range(n):
        buf.add(obs[i], nxt[i], np.array([acts[i]]), np.array([rew[i]]), np.array([done[i]]), [{}])
    # Make the target net differ from the online net.
    with th.no_grad():
        for p in model.q_net_target.parameters():
            p.add_(0.5 * th.randn_like(p))
    o, x = th.tensor(obs, dtype=th.float32), th.tensor(nxt, dtype=th.float32)
    with th.no_grad():
        q_on, q_tg, q_now = model.q_net(x), model.q_net_target(x), model.q_net(o)
    a_star = q_on.argmax(1)
    assert (a_star != q_tg.argmax(1)).any(), "test needs an argmax disagreement"
    target = rew + 0.9 * (1 - done) * q_tg[th.arange(n), a_star].numpy()
    expected = np.mean((q_now[th.arange(n), th.tensor(acts)].numpy() - target) ** 2)
    vanilla = rew + 0.9 * (1 - done) * q_tg.max(1).values.numpy()
    model.train(gradient_steps=1, batch_size=128)  # batch = min(5, 128): the whole buffer
    assert model.last_loss == pytest.approx(expected, rel=1e-5)
    wrong = np.mean((q_now[th.arange(n), th.tensor(acts)].numpy() - vanilla) ** 2)
    assert abs(wrong - expected) > 1e-3
    assert model.last_learning_rate == pytest.approx(0.01)


# ---- Table III counters -------------------------------------------------------------------------
def test_counters_after_n_episodes_match_protocol():
    model = make_agent(epsilon_schedule=ExponentialEpsilon(1.0, 0.9, 0.1))
    records = []
    model.episode_callback = records.append
    n_ep = 60
    model.learn_episodes(n_ep)
    length = TinyEnv().length
    assert model.n_episodes == n_ep == len(records)
    assert model._n_updates == n_ep  # one gradient step per episode
    assert model.num_timesteps == n_ep * length
    assert model.replay_buffer.size() == n_ep * length  # nothing from the hidden warm-up
    assert model.n_target_copies == n_ep // 25
    for k, rec in enumerate(records):
        assert rec.episode == k + 1
        assert rec.length == length
        assert rec.epsilon == pytest.approx(max(0.1, 0.9**k))
        assert rec.learning_rate == pytest.approx(0.01 / (1 + 0.1 * k))
        assert rec.n_updates == k + 1
        assert rec.n_target_copies == (k + 1) // 25
        assert rec.theta_h == length  # the final info is the one reported
    assert records[-1].epsilon == 0.1
    assert model.epsilon == 0.1
    assert model.policy.optimizer.param_groups[0]["lr"] == pytest.approx(0.01 / (1 + 0.1 * 59))
    # Only the last transition of each episode is terminal (end of lifespan, no bootstrap).
    dones = model.replay_buffer.dones[: n_ep * length, 0].reshape(n_ep, length)
    assert (dones[:, -1] == 1).all() and (dones[:, :-1] == 0).all()
    assert (model.replay_buffer.timeouts == 0).all()


def test_target_network_copied_exactly_every_25_episodes():
    model = make_agent()
    model.learn_episodes(50)
    for p, q in zip(model.q_net.parameters(), model.q_net_target.parameters(), strict=True):
        assert th.equal(p, q)
    model.learn_episodes(51)
    assert model.n_target_copies == 2
    differ = any(
        not th.equal(p, q)
        for p, q in zip(model.q_net.parameters(), model.q_net_target.parameters(), strict=True)
    )
    assert differ


def test_buffer_wraps_like_repeated_add():
    model = make_agent(buffer_size=30)
    model.learn_episodes(6)  # 42 transitions into 30 slots
    buf = model.replay_buffer
    assert buf.full and buf.pos == 42 % 30
    # The newest transition sits just before pos and is terminal.
    assert buf.dones[(buf.pos - 1) % 30, 0] == 1.0
    assert buf.dones[(buf.pos - 1 - 7) % 30, 0] == 1.0


def test_epsilon_is_not_overwritten_by_sb3_on_step():
    model = make_agent(epsilon_schedule=ExponentialEpsilon(0.5, 1.0, 0.1))
    model.learn_episodes(3)
    model._on_step()
    assert model.exploration_rate == 0.5


# ---- determinism, save/load, resume -------------------------------------------------------------
def test_same_seed_same_weights_and_different_seed_differs():
    a, b, c = make_agent(seed=1), make_agent(seed=1), make_agent(seed=2)
    for m in (a, b, c):
        m.learn_episodes(30)
    for x, y in zip(q_params(a), q_params(b), strict=True):
        np.testing.assert_array_equal(x, y)
    assert any(not np.array_equal(x, y) for x, y in zip(q_params(a), q_params(c), strict=True))


def test_save_load_keeps_schedules_and_resume_is_exact(tmp_path):
    full = make_agent(seed=5)
    full_records = []
    full.episode_callback = full_records.append
    full.learn_episodes(40)

    part = make_agent(seed=5)
    part_records = []
    part.episode_callback = part_records.append
    part.learn_episodes(20)
    part.save(tmp_path / "ckpt.zip")
    part.save_replay_buffer(tmp_path / "buffer.pkl")

    resumed = DoubleDQN.load(tmp_path / "ckpt.zip", env=TinyEnv())
    resumed.load_replay_buffer(tmp_path / "buffer.pkl")
    assert resumed.n_episodes == 20 and resumed._n_updates == 20
    assert resumed.epsilon == pytest.approx(0.998**20)
    assert resumed.lr_schedule_steps == InverseTimeDecay(0.01, 0.1)
    assert resumed.epsilon_schedule == ExponentialEpsilon(1.0, 0.998, 0.1)
    assert resumed.n_target_copies == 0 and resumed.target_update_episodes == 25
    assert resumed.rng.bit_generator.state == part.rng.bit_generator.state
    assert resumed._max_episodes is None  # a plain learn() on a loaded model is not stopped
    resumed.episode_callback = part_records.append
    resumed.learn_episodes(40)
    assert resumed.n_target_copies == 1
    for x, y in zip(q_params(full), q_params(resumed), strict=True):
        np.testing.assert_array_equal(x, y)
    assert [r.as_dict() for r in part_records] == [r.as_dict() for r in full_records]


# ---- numba forward pass -------------------------------------------------------------------------
def test_numba_greedy_matches_torch_predict():
    model = make_agent(seed=7)
    model.learn_episodes(5)
    greedy = model.greedy_policy()
    obs = np.random.default_rng(1).normal(scale=2.0, size=(500, 4)).astype(np.float32)
    with th.no_grad():
        q_torch = model.q_net(th.tensor(obs)).numpy()
    q_numba = np.array([greedy.q_values(o) for o in obs])
    np.testing.assert_allclose(q_numba, q_torch, rtol=1e-5, atol=1e-5)
    torch_actions, _ = model.predict(obs, deterministic=True)
    fast_actions, _ = greedy.predict(obs)
    clear = np.abs(q_torch[:, 0] - q_torch[:, 1]) > 1e-4
    np.testing.assert_array_equal(torch_actions[clear], fast_actions[clear])
    single, _ = greedy.predict(obs[0])
    assert single.shape == () and int(single) == fast_actions[0]


def test_fast_and_sb3_paths_follow_same_schedules():
    fast, slow = make_agent(seed=4), make_agent(seed=4, fast_rollout=False)
    for m in (fast, slow):
        m.learn_episodes(27)
        assert m.n_episodes == 27 and m._n_updates == 27 and m.n_target_copies == 1
        assert m.replay_buffer.size() == 27 * 7
    assert slow.exploration_rate == pytest.approx(0.998**26)


# ---- bad input ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(loss="l1"), "loss='l1'"),
        (dict(target_update_episodes=0), "target_update_episodes=0"),
        (dict(exploration_final_eps=0.1), "exploration_final_eps"),
        (dict(learning_rate=-1.0), "learning_rate=-1.0"),
    ],
)
def test_bad_agent_arguments_raise(kwargs, message):
    with pytest.raises(ValueError, match=message):
        make_agent(**kwargs)


def test_bad_schedules_and_reward_raise():
    with pytest.raises(ValueError, match="decay=1.5"):
        ExponentialEpsilon(1.0, 1.5, 0.1)
    with pytest.raises(ValueError, match="initial=0.0"):
        InverseTimeDecay(0.0, 0.1)
    with pytest.raises(ValueError, match="reward='R3'"):
        paper_protocol("R3")
    assert paper_protocol("R2")["gamma"] == 0.1
    assert math.isclose(paper_protocol("R1")["gamma"], 0.9)


# ---- SB3 logging ----------------------------------------------------------------------------
def test_episode_scalars_reach_sb3s_logger_and_tensorboard(tmp_path, capsys):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    model = DoubleDQN(
        env=TinyEnv(),
        seed=0,
        tensorboard_log=str(tmp_path),
        verbose=1,
        **paper_protocol("R1", policy_kwargs=dict(net_arch=[8])),
    )
    model.learn_episodes(4, progress_bar=True)
    out = capsys.readouterr().out  # verbose=1: SB3 prints its table (sections "episode/", ...)
    assert "| episode/" in out and "|    return " in out and "| train/" in out
    (run,) = list(tmp_path.iterdir())
    acc = EventAccumulator(str(run))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {
        "episode/return",
        "episode/gain",
        "train/epsilon",
        "train/learning_rate",
        "train/loss",
        "episode/theta_h_final",
        "rollout/ep_rew_mean",
    } <= tags
    returns = [e.value for e in acc.Scalars("episode/return")]
    assert len(returns) == 4


def test_several_envs_with_episode_training_are_refused():
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([TinyEnv, TinyEnv])
    with pytest.raises(ValueError, match=r"needs one environment, got n_envs=2: pass a single"):
        DoubleDQN(env=venv, **paper_protocol("R1"))
