"""Training on MicroRobotChemotaxis-v0: warm-up never stored, the training script's outputs,
exact resume, and (slow) that a short R2 case IV N_T=4 training beats the alternating pattern."""

from __future__ import annotations

import dataclasses
import json

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import microrobot_env  # noqa: F401
from microrobot_env import io as mrio
from microrobot_env.agents import DoubleDQN, paper_protocol
from microrobot_experiments import cli, test_model, train

th.set_num_threads(1)


class ResetRecorder(gym.Wrapper):
    """Keeps the observations that reset() hands to the agent."""

    def __init__(self, env):
        super().__init__(env)
        self.reset_obs = []

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.reset_obs.append((obs.copy(), info["time"]))
        return obs, info


@pytest.mark.parametrize("n_memory", [2, 4])
def test_warmup_transitions_never_reach_the_buffer(n_memory):
    env = ResetRecorder(
        gym.make("MicroRobotChemotaxis-v0", case="IV", n_memory=n_memory, t_life=2.0)
    )
    model = DoubleDQN(env=env, seed=0, **paper_protocol("R1"))
    model.learn_episodes(3)
    cfg = env.unwrapped.config
    per_episode = cfg.n_decisions - (n_memory - 1)
    buf = model.replay_buffer
    assert model.num_timesteps == buf.size() == 3 * per_episode
    for ep, (obs, time) in enumerate(env.reset_obs[-3:]):
        # the agent's first decision is after the N_T - 1 warm-up intervals
        assert time == pytest.approx((n_memory - 1) * cfg.decision_interval)
        np.testing.assert_array_equal(buf.observations[ep * per_episode, 0], obs)
    dones = buf.dones[: buf.size(), 0].reshape(3, per_episode)
    assert (dones[:, -1] == 1).all() and dones[:, :-1].sum() == 0


def small_args(tmp_path, **kw) -> train.Args:
    base = dict(
        runs_dir=str(tmp_path), t_life=2.0, episodes=6, checkpoint_every=2, progress=False, seed=3
    )
    base.update(kw)
    return train.Args(**base)


def _rows(run):
    return [
        {k: v for k, v in r.items() if k != "wall_s"}
        for r in mrio.read_csv(run / "episodes.csv")
    ]


def test_train_script_writes_run_folder_and_resume_is_exact(tmp_path):
    full = train.main(small_args(tmp_path, name="full"))
    for f in ("config.json", "episodes.csv", "model.zip", "summary.json"):
        assert (full / f).exists(), f
    cfg = json.loads((full / "config.json").read_text())
    assert cfg["agent_resolved"]["gamma"] == 0.9
    assert cfg["agent_kwargs"]["epsilon_schedule"]["decay"] == 0.998
    assert cfg["env_config"]["n_memory"] == 4 and "torch" in cfg["versions"]
    assert len(cfg["git"]["commit"]) in (40, 7) or cfg["git"]["commit"] == "unknown"
    rows = _rows(full)
    assert [int(r["episode"]) for r in rows] == list(range(1, 7))
    assert [float(r["epsilon"]) for r in rows] == pytest.approx([0.998**k for k in range(6)])
    assert sorted(p.name for p in (full / "checkpoints").glob("*.zip")) == [
        "episode_00002.zip",
        "episode_00004.zip",
        "episode_00006.zip",
    ]

    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(full / "tb"))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {
        "episode/return",
        "episode/gain",
        "train/epsilon",
        "train/learning_rate",
        "train/loss",
        "episode/theta_h_final",
    } <= tags
    assert [e.step for e in acc.Scalars("episode/return")] == list(range(1, 7))

    # An interrupted run: stopped after episode 5, its last checkpoint is episode 4.
    part = train.main(small_args(tmp_path, name="part", episodes=5))
    for p in part.glob("checkpoints/episode_00005*"):
        p.unlink()
    (part / "model.zip").unlink()
    resumed = train.main(small_args(tmp_path, name="part", resume=True))
    assert _rows(resumed) == rows
    a = DoubleDQN.load(full / "model.zip")
    b = DoubleDQN.load(resumed / "model.zip")
    for x, y in zip(a.q_net.parameters(), b.q_net.parameters(), strict=True):
        assert th.equal(x, y)
    assert b.n_episodes == 6 and b._n_updates == 6


def test_resume_refuses_changed_arguments(tmp_path):
    train.main(small_args(tmp_path, name="r", episodes=2))
    with pytest.raises(ValueError, match="arguments differ"):
        train.main(small_args(tmp_path, name="r", episodes=4, resume=True, learning_rate=0.1))
    with pytest.raises(ValueError, match="already holds a finished run"):
        train.main(small_args(tmp_path, name="r", episodes=2))


def test_train_cli_parses_every_field():
    args = cli.parse_args(
        train.Args,
        [
            "--case",
            "II",
            "--n-memory",
            "2",
            "--reward",
            "R2",
            "--net-arch",
            "16",
            "16",
            "--gamma",
            "0.5",
            "--no-fast-rollout",
            "--start-box",
            "none",
        ],
    )
    assert (args.case, args.n_memory, args.reward, args.net_arch) == ("II", 2, "R2", (16, 16))
    assert args.gamma == 0.5 and args.fast_rollout is False and args.start_box is None
    assert {f.name for f in dataclasses.fields(train.Args)} <= set(cli.field_docs(train.Args))
    custom = cli.parse_args(train.Args, ["--gaits", "[[2.1, 5.5, 0], [1.9, 7.5, 0]]"])
    kw = train.env_kwargs(custom)
    assert "case" not in kw and kw["gaits"] == [[2.1, 5.5, 0], [1.9, 7.5, 0]]
    assert train.resolve(custom).name == "custom_NT4_R1_seed0"


def test_bad_train_arguments_raise(tmp_path):
    with pytest.raises(ValueError, match="episodes=0"):
        train.main(small_args(tmp_path, episodes=0))
    with pytest.raises(ValueError, match="activation='gelu'"):
        train.main(small_args(tmp_path, activation="gelu"))


def test_test_model_compares_on_paired_starts(tmp_path):
    run = train.main(small_args(tmp_path, name="t", episodes=2))
    summary = test_model.main(test_model.Args(run=str(run), n_tests=4, seed=5))
    assert set(summary) == {"drl", "shortsighted", "alternating"}
    data = json.loads((run / "test_seed5.json").read_text())
    assert len(data["gains"]["drl"]) == 4 and len(data["seeds"]) == 4
    # The greedy numba policy and SB3's predict act identically on the same starts.
    from microrobot_env.evaluation import evaluate

    env_kw = test_model.run_env_kwargs(run)
    model = test_model.load_model(run)
    a = evaluate(model, env_kw, n_tests=4, seed=5).gains
    b = evaluate(model.greedy_policy(), env_kw, n_tests=4, seed=5).gains
    np.testing.assert_allclose(a, b)


@pytest.mark.slow
def test_short_r2_case_iv_training_beats_alternating(tmp_path):
    """R2, case IV, N_T=4: 300 episodes of the paper protocol (faster epsilon decay)."""
    run = train.main(
        train.Args(
            runs_dir=str(tmp_path),
            name="r2",
            case="IV",
            n_memory=4,
            reward="R2",
            episodes=300,
            epsilon_decay=0.985,
            checkpoint_every=0,
            progress=False,
            seed=0,
        )
    )
    res = test_model.compare(run, n_tests=40, seed=77, strategies=("drl", "alternating"))
    drl, alt = res["drl"].gains, res["alternating"].gains
    diff = drl - alt  # paired starts
    assert diff.mean() > 3 * diff.std(ddof=1) / np.sqrt(diff.size)
    assert res["drl"].frac_positive > res["alternating"].frac_positive
