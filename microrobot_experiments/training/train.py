"""Train a double-DQN chemotaxis agent with the paper's protocol (Table III).

    microrobot-train --case IV --reward R1 --n-memory 4 --seed 0

writes `runs/<name>/`:
- `config.json`: every resolved parameter (script arguments, environment configuration, agent
  keyword arguments), package versions, git commit, command line;
- `episodes.csv`: one row per episode (return, gain, final theta_h, epsilon, learning rate, loss,
  counters, wall time);
- `tb/`: TensorBoard events of the same scalars, x-axis = episode;
- `checkpoints/episode_XXXXX.zip` (+ `_buffer.pkl`) every `checkpoint_every` episodes, all kept;
- `model.zip` at the end;
- `.lock`: the run folder is locked for the whole run (a second training into it is refused).

`--resume` restarts from the newest intact checkpoint (the model with its schedules, counters and
random generator, the replay buffer, `episodes.csv` checked and cut back to that episode) and
gives the same curve and final model as an uninterrupted run with the same seed on the same
machine. Ctrl-C or SIGTERM stops at the end of the episode with a checkpoint and prints the
command that resumes. Details: docs/training.md and :mod:`microrobot_experiments.core.checkpoints`.
"""

from __future__ import annotations

import io
import re
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from microrobot_env import EnvSettings, checks
from microrobot_env import io as mrio
from microrobot_env.agents.protocol import TableIII
from microrobot_env.gaits import CASES
from microrobot_experiments.core import checkpoints as ckpt
from microrobot_experiments.core import cli, provenance
from microrobot_experiments.core.episode_log import CSV_FIELDS, EpisodeLog
from microrobot_experiments.core.identity import RunKey
from microrobot_experiments.core.runlock import LOCK_NAME, RunLock

# Arguments that may differ between an interrupted run and its resumption.
RESUME_FREE = ("resume", "progress", "episodes", "checkpoint_every", "runs_dir", "test_after")


@dataclass(frozen=True)
class Args(TableIII, EnvSettings):
    """Train a double-DQN agent on MicroRobotChemotaxis-v0 (paper protocol by default). The
    environment options are those of :class:`microrobot_env.EnvSettings` and the agent options
    those of :class:`microrobot_env.agents.TableIII`, with their defaults."""

    # ---- run ----
    name: str = ""
    """run name (folder under runs_dir); default case<case>_NT<n>_<reward>_seed<seed>"""
    runs_dir: str = "runs"
    """parent folder of the run folders"""
    seed: int = 0
    """seed of the agent (network init, exploration, minibatches) and of every episode's start"""
    checkpoint_every: int = 100
    """save a resumable checkpoint every this many episodes (0: only at the end)"""
    resume: bool = False
    """continue from the newest checkpoint in runs/<name>/ (same curve as an uninterrupted run)"""
    smoke: bool = False
    """tiny run for tests: 3 episodes of 2 s lifespan, checkpoint every episode"""
    progress: bool = True
    """show a progress bar"""
    torch_threads: int = 1
    """torch.set_num_threads (the 4x32 network gains nothing from more)"""
    test_after: int = 0
    """after training, test the model against the reference strategies on this many paired
    starts and print the comparison (0: no test)"""
    decision_noise: float = 0.0
    """probability that the env replaces the chosen gait by a random one (DecisionNoise wrapper)"""


def resolve(args: Args) -> Args:
    """Fill defaults that depend on other arguments (name, smoke sizes) and validate."""
    from dataclasses import replace

    if args.smoke:
        args = replace(
            args, episodes=min(args.episodes, 3), t_life=min(args.t_life, 2.0), checkpoint_every=1
        )
    settings = env_settings(args)
    settings.resolve()  # every environment value checked before any work
    if not args.name:
        case = checks.choice("case", args.case or "IV", tuple(CASES), casefold=True, quote=False)
        init = "" if args.init == TableIII.init else args.init  # keep both starts apart
        label = None if args.gaits is not None else case  # None: custom gaits
        key = RunKey(label, args.n_memory, args.reward, args.seed, init=init)
        args = replace(args, name=key.name)
    if args.episodes < 1:
        raise ValueError(f"episodes={args.episodes!r}: must be >= 1")
    if args.checkpoint_every < 0:
        raise ValueError(f"checkpoint_every={args.checkpoint_every!r}: must be >= 0")
    if not re.fullmatch(r"[A-Za-z0-9_.\-]+", args.name):
        raise ValueError(f"name={args.name!r}: use letters, digits, '_', '-', '.' only")
    return args


def env_settings(args: Args) -> EnvSettings:
    """The environment part of ``args``."""
    return EnvSettings(**{name: getattr(args, name) for name in EnvSettings.names()})


def env_kwargs(args: Args) -> dict[str, Any]:
    """The keyword arguments of gym.make (plain JSON), leaving env defaults alone."""
    return env_settings(args).to_kwargs()


def make_env(args: Args):
    import gymnasium as gym

    import microrobot_env  # noqa: F401  (registers the env)
    from microrobot_env.noise import DecisionNoise

    env = gym.make("MicroRobotChemotaxis-v0", **env_kwargs(args))
    if args.decision_noise > 0:
        env = DecisionNoise(env, args.decision_noise)
    return env


def agent_kwargs(args: Args) -> dict[str, Any]:
    """``DoubleDQN`` keyword arguments of the agent options of ``args`` (a :class:`TableIII`)."""
    names = [f.name for f in fields(TableIII)]
    return TableIII(**{k: getattr(args, k) for k in names}).agent_kwargs(args.reward)


has_checkpoint = ckpt.has_checkpoint


def _resume(args: Args, run: Path, env) -> tuple[Any, int, float, list[str]]:
    """Model, episode, wall time and CSV lines of the newest intact checkpoint of ``run``."""
    from microrobot_env.agents import DoubleDQN

    def load(zpath: Path, bpath: Path):
        model = DoubleDQN.load(zpath, env=env)
        model.load_replay_buffer(bpath)
        return model

    start, model, _ = ckpt.load_newest(run, load)
    complete = (run / "model.zip").is_file() and (run / "summary.json").is_file()
    if start >= args.episodes and complete:
        raise ValueError(
            f"nothing to resume: {run} is complete ({start} episodes); give --episodes larger "
            f"than {start} to train it further"
        )
    if start > args.episodes:
        raise ValueError(
            f"resume: the checkpoint of {run} is at episode {start}, past episodes={args.episodes}"
        )
    lines = ckpt.csv_lines_through(run / "episodes.csv", CSV_FIELDS, start)
    wall0 = float(lines[-1].split(",")[CSV_FIELDS.index("wall_s")]) if start else 0.0
    print(
        f"resuming {run} from episode {start} (checkpoints/episode_{start:05d}.zip): "
        f"episodes {start + 1}..{args.episodes} to go",
        flush=True,
    )
    return model, start, wall0, lines


def _new_run(args: Args, run: Path, env, kwargs: dict[str, Any]):
    from microrobot_env.agents import DoubleDQN

    if (run / "model.zip").exists():
        raise ValueError(
            f"run folder {run} already holds a finished run: pick another name or delete it"
        )
    if has_checkpoint(run):
        last = ckpt.checkpoint_paths(run)[-1][0]
        raise ValueError(
            f"run folder {run} holds an interrupted run (checkpoint at episode {last}): continue "
            f"it with --resume, or pick another name or delete the folder"
        )
    model = DoubleDQN(env=env, seed=args.seed, **kwargs)
    mrio.write_json(run / "config.json", _config(args, env.unwrapped, kwargs, model))
    return model


def main(args: Args) -> Path:
    """Train (or resume) one run, holding its folder locked; returns the folder."""
    args = resolve(args)  # every argument checked before torch is imported (seconds)
    import torch as th

    th.set_num_threads(args.torch_threads)
    run = Path(args.runs_dir) / args.name
    env = make_env(args)
    kwargs = agent_kwargs(args)
    if args.resume and not run.is_dir():
        raise FileNotFoundError(f"nothing to resume: {run} does not exist; drop --resume")
    created = not run.exists()
    with RunLock(run) as lock:
        try:
            with ckpt.StopOnSignal() as stop:  # a signal stops at the next episode boundary
                _train_locked(args, run, env, kwargs, stop)
        finally:
            env.close()
            if created and {p.name for p in run.iterdir()} == {LOCK_NAME}:
                lock.release()  # refused before anything was written: leave no empty folder
                (run / LOCK_NAME).unlink(missing_ok=True)
                run.rmdir()
    if args.test_after > 0:
        from microrobot_experiments.training import test_model

        test_model.main(test_model.Args(run=str(run), n_tests=args.test_after))
    return run


def _train_locked(args: Args, run: Path, env, kwargs: dict[str, Any], stop) -> None:
    """The run itself, with ``run`` locked and signals turned into ``stop`` requests."""
    ckpt.clean_temporaries(run)
    start, wall0, lines = 0, 0.0, None
    if args.resume:
        ckpt.check_resumable(run, asdict(args), RESUME_FREE)
        model, start, wall0, lines = _resume(args, run, env)
    else:
        model = _new_run(args, run, env, kwargs)
    if stop.requested:
        again = ckpt.resume_command(args, resume=has_checkpoint(run))
        raise ckpt.TrainingInterrupted(
            f"interrupted before episode {start + 1} of {run} started: nothing new to save; "
            f"continue with: {again}",
            stop.code,
        )
    recorder = EpisodeLog(model, args, run, start, wall0, lines, stop)
    model.episode_callback = recorder
    cpu0 = time.process_time()
    try:
        model.learn_episodes(args.episodes)
    except KeyboardInterrupt:  # a second signal: stopped mid-episode, no new checkpoint
        again = ckpt.resume_command(args, resume=has_checkpoint(run))
        raise ckpt.TrainingInterrupted(
            f"interrupted during episode {model.n_episodes + 1} of {run}: the last checkpoint is"
            f" at episode {recorder.last_checkpoint}; continue with: {again}",
            stop.code,
        ) from None
    finally:
        wall = recorder.close()
        model.episode_callback = None
    if recorder.stopped_at is not None:
        raise ckpt.TrainingInterrupted(
            f"interrupted after episode {recorder.stopped_at} of {args.episodes}: checkpoint "
            f"saved in {run}/checkpoints; resume with: {ckpt.resume_command(args)}",
            stop.code,
        )
    # A signal from here on is too late to matter: the run completes.
    if recorder.last_checkpoint != args.episodes:
        ckpt.save_checkpoint(model, run, args.episodes)
    buf = io.BytesIO()
    model.save(buf)
    mrio.atomic_write_bytes(run / "model.zip", buf.getvalue())
    mrio.write_json(
        run / "summary.json",
        {
            "episodes": model.n_episodes,
            "decisions": model.num_timesteps,
            "gradient_steps": model._n_updates,
            "target_copies": model.n_target_copies,
            "wall_s": wall,
            "decisions_per_s": model.num_timesteps / max(wall, 1e-9),
            # process CPU seconds of this invocation's training (one torch thread by default);
            # of the whole run only when it did not resume (resumed_from_episode 0)
            "cpu_s": time.process_time() - cpu0,
            "resumed_from_episode": start,
        },
    )
    print(
        f"trained {run}: {model.n_episodes} episodes ({model.num_timesteps} decisions, "
        f"{wall:.1f} s); model {run / 'model.zip'}, curve {run / 'episodes.csv'}",
        flush=True,
    )


def _config(args: Args, core, kwargs: dict[str, Any], model) -> dict[str, Any]:
    """The content of config.json: every resolved parameter and the provenance of the run."""
    return {
        "args": asdict(args),
        "env_id": "MicroRobotChemotaxis-v0",
        "env_kwargs": env_kwargs(args),
        "env_config": _env_summary(core),
        "agent_class": "microrobot_env.agents.DoubleDQN",
        "agent_kwargs": kwargs,
        "agent_resolved": {
            k: getattr(model, k)
            for k in (
                "gamma",
                "buffer_size",
                "batch_size",
                "tau",
                "gradient_steps",
                "loss",
                "lr_schedule_steps",
                "epsilon_schedule",
                "target_update_episodes",
                "timeout_as_terminal",
                "sample_without_replacement",
                "max_grad_norm",
                "seed_entropy",
                "init",
            )
        },
        "q_network": str(model.q_net.q_net),
        "optimizer": repr(model.policy.optimizer),
        "versions": provenance.package_versions(),
        "git": provenance.commit_record(),
        "command": provenance.command_line(),
    }


def _env_summary(core) -> dict[str, Any]:
    cfg = core.config
    out: dict[str, Any] = {}
    for f in fields(cfg):
        out[f.name] = getattr(cfg, f.name)
    for name in (
        "n_gaits",
        "kbar",
        "taubar",
        "decision_interval",
        "n_decisions",
        "n_substeps",
        "dt",
        "omega",
    ):
        if hasattr(cfg, name):
            out[name] = getattr(cfg, name)
    return out


def cli_main(argv: list[str] | None = None) -> int:
    """Console script ``microrobot-train``."""
    return cli.run(main, Args, argv)


if __name__ == "__main__":
    raise SystemExit(cli_main())
