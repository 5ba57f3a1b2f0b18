"""Training on MicroRobotChemotaxis-v0: warm-up never stored, the training script's outputs,
exact resume, and (slow) that a short R2 case IV N_T=4 training beats the alternating pattern."""

from __future__ import annotations

import dataclasses
import json
import os
import shlex
import signal
import subprocess
import sys
import threading
from pathlib import Path
from time import monotonic, sleep

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import microrobot_env  # noqa: F401
from microrobot_env import io as mrio
from microrobot_env.agents import DoubleDQN, paper_protocol
from microrobot_experiments.core import cli
from microrobot_experiments.training import test_model, train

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
        {k: v for k, v in r.items() if k != "wall_s"} for r in mrio.read_csv(run / "episodes.csv")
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
    whole, last = (json.loads((r / "summary.json").read_text()) for r in (full, resumed))
    assert whole["resumed_from_episode"] == 0 and last["resumed_from_episode"] == 4
    assert 0 < last["cpu_s"] and 0 < whole["cpu_s"] < 10 * whole["wall_s"] + 1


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


# ---- reliability: locks, resume from damaged files, interruptions (issue 20) --------------------
REPO = Path(__file__).resolve().parents[1]


def _subprocess_env():
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    return env


def _train_argv(tmp_path, name, *extra):
    return [
        "--runs-dir",
        str(tmp_path),
        "--name",
        name,
        "--t-life",
        "2.0",
        "--seed",
        "3",
        "--no-progress",
        *extra,
    ]


def _same_weights(a_zip, b_zip):
    a, b = DoubleDQN.load(a_zip), DoubleDQN.load(b_zip)
    for net in ("q_net", "q_net_target"):
        for x, y in zip(getattr(a, net).parameters(), getattr(b, net).parameters(), strict=True):
            assert th.equal(x, y)
    assert (a.n_episodes, a.num_timesteps, a._n_updates) == (
        b.n_episodes,
        b.num_timesteps,
        b._n_updates,
    )


def test_a_locked_run_folder_is_refused_naming_the_holder(tmp_path, capsys):
    run = tmp_path / "busy"
    holder_code = (  # another training's lock: an flock on <run>/.lock that names its holder
        "import fcntl, os, socket, sys, time\n"
        "os.makedirs(sys.argv[1])\n"
        "fh = open(os.path.join(sys.argv[1], '.lock'), 'w')\n"
        "fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)\n"
        "fh.write(f'pid={os.getpid()} host={socket.gethostname()} since=2026-12-16T23:00:00')\n"
        "fh.flush()\n"
        "print('locked', flush=True)\n"
        "time.sleep(120)\n"
    )
    holder = subprocess.Popen(
        [sys.executable, "-c", holder_code, str(run)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        code = train.cli_main(_train_argv(tmp_path, "busy", "--episodes", "2"))
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1
        assert f"in use by PID {holder.pid} on host" in err[0] and "Traceback" not in err[0]
        assert not (run / "episodes.csv").exists() and not (run / "config.json").exists()
    finally:
        holder.kill()
        holder.wait()
    # the holder is dead: its lock went with it
    assert train.cli_main(_train_argv(tmp_path, "busy", "--episodes", "2")) == 0


def _interrupted_copy(tmp_path, name, episodes=5):
    """A run stopped after `episodes` (checkpoints every 2 and at the end), model.zip removed."""
    run = train.main(small_args(tmp_path, name=name, episodes=episodes))
    (run / "model.zip").unlink()
    (run / "summary.json").unlink()
    return run


@pytest.mark.parametrize("damaged", ["zip", "buffer"])
def test_resume_skips_a_truncated_checkpoint_naming_it(tmp_path, capsys, damaged):
    full = train.main(small_args(tmp_path, name="full"))
    run = _interrupted_copy(tmp_path, "part")
    suffix = ".zip" if damaged == "zip" else "_buffer.pkl"
    bad = run / "checkpoints" / f"episode_00005{suffix}"
    bad.write_bytes(bad.read_bytes()[: bad.stat().st_size // 2])  # a write cut by a crash
    capsys.readouterr()
    resumed = train.main(small_args(tmp_path, name="part", resume=True))
    out = capsys.readouterr()
    assert f"rejected checkpoint {run / 'checkpoints' / 'episode_00005.zip'}" in out.err
    assert "resuming" in out.out and "from episode 4" in out.out
    assert _rows(resumed) == _rows(full)
    _same_weights(full / "model.zip", resumed / "model.zip")


def test_resume_with_every_checkpoint_damaged_lists_them(tmp_path, capsys):
    run = _interrupted_copy(tmp_path, "part", episodes=4)
    for p in (run / "checkpoints").glob("*.zip"):
        p.write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(FileNotFoundError, match="no intact checkpoint .2 rejected"):
        train.main(small_args(tmp_path, name="part", resume=True))
    err = capsys.readouterr().err
    assert "episode_00004.zip" in err and "episode_00002.zip" in err


def test_resume_refuses_an_episodes_csv_shorter_than_its_checkpoint(tmp_path):
    run = _interrupted_copy(tmp_path, "part")
    text = (run / "episodes.csv").read_text()
    lines = text.splitlines(keepends=True)
    (run / "episodes.csv").write_text("".join(lines[:4]) + lines[4][:9])  # row 4 cut mid-line
    with pytest.raises(ValueError, match=r"complete rows for episodes 1\.\.3 only.*episode 5"):
        train.main(small_args(tmp_path, name="part", resume=True))
    # rows after the checkpoint (an interrupted attempt, last one cut) are dropped as before
    (run / "episodes.csv").write_text(text + "6,1,2,3")
    resumed = train.main(small_args(tmp_path, name="part", resume=True))
    assert [int(r["episode"]) for r in _rows(resumed)] == list(range(1, 7))


def test_resume_refuses_nothing_to_resume_and_complete_runs(tmp_path, capsys):
    with pytest.raises(FileNotFoundError, match="nothing to resume: .* does not exist"):
        train.main(small_args(tmp_path, name="none", resume=True))
    assert not (tmp_path / "none").exists()
    done = train.main(small_args(tmp_path, name="done", episodes=2))
    assert f"trained {done}: 2 episodes" in capsys.readouterr().out  # the final summary
    with pytest.raises(ValueError, match=r"nothing to resume: .* is complete \(2 episodes\)"):
        train.main(small_args(tmp_path, name="done", episodes=2, resume=True))
    for p in (done / "checkpoints").iterdir():
        p.unlink()
    (done / "model.zip").unlink()
    with pytest.raises(FileNotFoundError, match="holds no checkpoint yet"):
        train.main(small_args(tmp_path, name="done", episodes=2, resume=True))
    # a fresh start over an interrupted run would overwrite its episodes.csv: refused
    _interrupted_copy(tmp_path, "part", episodes=4)
    with pytest.raises(ValueError, match="holds an interrupted run .checkpoint at episode 4"):
        train.main(small_args(tmp_path, name="part"))


def test_resume_command_round_trips():
    from microrobot_experiments.core import checkpoints as ckpt

    args = train.resolve(
        train.Args(
            smoke=True,
            case="II",
            net_arch=(16, 8),
            start_box=None,
            field='{"kind": "linear", "direction": [0, 0, 1]}',
            fast_rollout=False,
            runs_dir="/tmp/x y",
        )
    )
    cmd = shlex.split(ckpt.resume_command(args))
    assert cmd[0] == "microrobot-train" and cmd[-1] == "--resume"
    again = train.resolve(cli.parse_args(train.Args, cmd[1:]))
    assert again == dataclasses.replace(args, resume=True)


def test_concurrent_checkpoint_writes_do_not_collide(tmp_path):
    from microrobot_experiments.core import checkpoints as ckpt

    env = gym.make("MicroRobotChemotaxis-v0", case="IV", n_memory=2, t_life=2.0)
    models = [DoubleDQN(env=env, seed=s, **paper_protocol("R1")) for s in (0, 1)]
    for m in models:
        m.learn_episodes(1)
    errors = []

    def save(m):
        try:
            for _ in range(5):
                ckpt.save_checkpoint(m, tmp_path, 1)
        except Exception as err:  # collected: the test reports it
            errors.append(err)

    threads = [threading.Thread(target=save, args=(m,)) for m in models]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert sorted(p.name for p in (tmp_path / "checkpoints").iterdir()) == [
        "episode_00001.zip",
        "episode_00001_buffer.pkl",
    ]
    m = DoubleDQN.load(tmp_path / "checkpoints" / "episode_00001.zip")
    m.load_replay_buffer(tmp_path / "checkpoints" / "episode_00001_buffer.pkl")
    assert m.n_episodes == 1


def test_ctrl_c_checkpoints_at_the_episode_boundary_and_resumes_exactly(
    tmp_path, capsys, monkeypatch
):
    sizes = ("--episodes", "60", "--checkpoint-every", "100")
    argv = _train_argv(tmp_path, "cc", *sizes)
    handler_before = signal.getsignal(signal.SIGINT)  # SIG_IGN when pytest runs in the background
    ref = train.main(cli.parse_args(train.Args, _train_argv(tmp_path, "ref", *sizes)))
    record = train.EpisodeLog.__call__

    def press_ctrl_c_in_episode_4(log, rec):
        # A real SIGINT, as from the keyboard, sent from the training's own thread while episode
        # 4 is being recorded (a timer thread can be starved of the GIL on a loaded machine and
        # press too late, after the run completed).
        if rec.episode == 4:
            os.kill(os.getpid(), signal.SIGINT)
        record(log, rec)

    monkeypatch.setattr(train.EpisodeLog, "__call__", press_ctrl_c_in_episode_4)
    capsys.readouterr()
    code = train.cli_main(argv)
    monkeypatch.undo()
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 130 and "Traceback" not in "\n".join(err)
    msg = err[-1]
    stopped = int(msg.split("interrupted after episode ")[1].split()[0])
    assert 4 <= stopped < 60
    assert [p.name for p in (tmp_path / "cc" / "checkpoints").glob("*.zip")] == [
        f"episode_{stopped:05d}.zip"
    ]
    assert len(_rows(tmp_path / "cc")) == stopped
    cmd = shlex.split(msg.split("resume with: ")[1])
    assert train.cli_main(cmd[1:]) == 0
    assert f"from episode {stopped}" in capsys.readouterr().out
    assert _rows(tmp_path / "cc") == _rows(ref)
    _same_weights(ref / "model.zip", tmp_path / "cc" / "model.zip")
    assert signal.getsignal(signal.SIGINT) is handler_before  # handlers restored


def _popen_train(tmp_path, name, *extra):
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "microrobot_experiments.training.train",
            *_train_argv(tmp_path, name, *extra),
        ],
        env=_subprocess_env(),
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for_rows(run, proc, n, timeout=180):
    t0 = monotonic()
    while monotonic() - t0 < timeout and proc.poll() is None:
        if len(_rows_or_empty(run)) >= n:
            return
        sleep(0.01)
    raise AssertionError(f"{proc.pid} never wrote {n} rows into {run}")


@pytest.mark.slow
def test_two_trainings_into_one_folder_the_second_is_refused(tmp_path):
    first = _popen_train(tmp_path, "dup", "--episodes", "1000", "--t-life", "20")
    _wait_for_rows(tmp_path / "dup", first, 1)
    second = _popen_train(tmp_path, "dup", "--episodes", "1000", "--t-life", "20")
    out2, err2 = second.communicate(timeout=120)
    assert first.poll() is None, "the first training should still be running"
    assert second.returncode == 2
    assert err2.strip().count("\n") == 0 and f"in use by PID {first.pid}" in err2
    first.send_signal(signal.SIGINT)
    out1, err1 = first.communicate(timeout=120)
    assert first.returncode == 130, err1
    episodes = [int(r["episode"]) for r in _rows(tmp_path / "dup")]
    assert episodes == list(range(1, len(episodes) + 1))  # one writer: no interleaved rows


@pytest.mark.slow
def test_sigterm_checkpoints_and_the_printed_command_resumes(tmp_path):
    ref = train.main(cli.parse_args(train.Args, _train_argv(tmp_path, "ref", "--episodes", "150")))
    proc = _popen_train(tmp_path, "term", "--episodes", "150")
    _wait_for_rows(tmp_path / "term", proc, 5)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143 and "Traceback" not in err
    cmd = shlex.split(err.strip().splitlines()[-1].split("resume with: ")[1])
    fin = subprocess.run(
        [sys.executable, "-m", "microrobot_experiments.training.train", *cmd[1:]],
        env=_subprocess_env(),
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert fin.returncode == 0, fin.stderr
    assert _rows(tmp_path / "term") == _rows(ref)
    _same_weights(ref / "model.zip", tmp_path / "term" / "model.zip")


def _rows_or_empty(run):
    try:
        return _rows(run)
    except (OSError, KeyError):
        return []


def test_episodes_csv_is_fsynced_before_every_checkpoint(tmp_path, monkeypatch):
    from microrobot_experiments.core import checkpoints as ckpt
    from microrobot_experiments.core import episode_log

    synced: dict[str, int] = {}
    real_fsync, real_save = os.fsync, ckpt.save_checkpoint

    def fsync(fd):
        real_fsync(fd)
        path = os.readlink(f"/proc/self/fd/{fd}") if Path("/proc/self/fd").is_dir() else ""
        if path.endswith("episodes.csv"):
            synced["bytes"] = os.fstat(fd).st_size

    seen = []

    def save(model, run, episode):
        csv_bytes = (run / "episodes.csv").stat().st_size
        seen.append((episode, synced.get("bytes"), csv_bytes))
        real_save(model, run, episode)

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(episode_log.ckpt, "save_checkpoint", save)
    train.main(small_args(tmp_path, name="sync", episodes=4))
    assert [e for e, *_ in seen] == [2, 4]
    for _, on_disk, size in seen:  # every row before the checkpoint had reached the disk
        assert on_disk == size


def test_save_figure_is_atomic(tmp_path):
    from microrobot_experiments.figures import plotting

    plt = plotting.setup_matplotlib()
    path = tmp_path / "f.png"
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    plotting.save_figure(fig, path)
    good = path.read_bytes()
    assert good.startswith(b"\x89PNG")

    def broken(fh, **kw):  # a render that fails half-way through its output
        fh.write(good[: len(good) // 2])
        raise RuntimeError("renderer died")

    fig.savefig = broken
    with pytest.raises(RuntimeError, match="renderer died"):
        plotting.save_figure(fig, path)
    plt.close(fig)
    assert path.read_bytes() == good and [p.name for p in tmp_path.iterdir()] == ["f.png"]


def test_the_compiled_rollout_trains_exactly_as_stepping_through_every_wrapper(monkeypatch):
    # The compiled rollout runs all but each episode's last decision in one numba call. Bit for
    # bit the same as going through Monitor and gym.make's wrappers at every decision: weights,
    # replay buffer, episode records and the Monitor's episode statistics.
    from microrobot_env.agents.dqn import rollout
    from microrobot_env.env import MicroRobotChemotaxisEnv

    def trained(compiled: bool):
        infos = []
        info = MicroRobotChemotaxisEnv._info
        monkeypatch.setattr(MicroRobotChemotaxisEnv, "_info", lambda e: infos.append(1) or info(e))
        if not compiled:
            monkeypatch.setattr(rollout, "_compiled_stack", lambda env: None)
        env = gym.make("MicroRobotChemotaxis-v0", case="IV", n_memory=4, t_life=6.0)
        m = DoubleDQN(env=env, seed=3, **paper_protocol("R1"))
        records = []
        m.episode_callback = records.append
        m.learn_episodes(30)
        monitor = m.env.envs[0]
        monkeypatch.undo()
        return m, records, monitor, len(infos)

    fast, fast_rec, fast_mon, fast_infos = trained(True)
    slow, slow_rec, slow_mon, slow_infos = trained(False)
    # the compiled path builds the info dict at each reset and last step only
    assert fast_infos <= 2 * 30 + 1 < slow_infos
    assert rollout._compiled_stack(fast.env.envs[0]) is None  # after its last step: needs reset
    for a, b in zip(fast.q_net.parameters(), slow.q_net.parameters(), strict=True):
        assert th.equal(a, b)
    n = fast.replay_buffer.size()
    assert n == slow.replay_buffer.size() == 30 * len(fast_mon.rewards)
    for name in ("observations", "next_observations", "actions", "rewards", "dones"):
        np.testing.assert_array_equal(
            getattr(fast.replay_buffer, name)[:n], getattr(slow.replay_buffer, name)[:n]
        )
    assert [r.as_dict() for r in fast_rec] == [r.as_dict() for r in slow_rec]
    assert fast_mon.episode_returns == slow_mon.episode_returns
    assert fast_mon.episode_lengths == slow_mon.episode_lengths
    assert fast_mon.total_steps == slow_mon.total_steps == fast.num_timesteps
    assert fast.num_timesteps == slow.num_timesteps
