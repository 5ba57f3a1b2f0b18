"""Train a double-DQN chemotaxis agent with the paper's protocol (Table III).

    microrobot-train --case IV --reward R1 --n-memory 4 --seed 0

writes `runs/<name>/`:
- `config.json`: every resolved parameter (script arguments, environment configuration, agent
  keyword arguments), package versions, git commit, command line;
- `episodes.csv`: one row per episode (return, gain, final theta_h, epsilon, learning rate, loss,
  counters, wall time);
- `tb/`: TensorBoard events of the same scalars, x-axis = episode;
- `checkpoints/episode_XXXXX.zip` (+ `_buffer.pkl`) every `checkpoint_every` episodes;
- `model.zip` at the end.

`--resume` restarts from the newest checkpoint: the model with its schedules, counters and random
generator, the replay buffer, and `episodes.csv` cut back to that episode. Because every episode
starts from a seed derived from (seed, episode index), the resumed run gives the same curve as an
uninterrupted one with the same seed on the same machine.
"""

from __future__ import annotations

import csv
import json
import os
import re
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from microrobot_env import EnvSettings, checks
from microrobot_env import io as mrio
from microrobot_env.agents.protocol import TableIII
from microrobot_env.gaits import CASES
from microrobot_experiments import cli, provenance

CSV_FIELDS = (
    "episode",
    "timesteps",
    "length",
    "episode_return",
    "gain",
    "theta_h",
    "epsilon",
    "learning_rate",
    "loss",
    "n_updates",
    "n_target_copies",
    "wall_s",
)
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
        label = "custom" if args.gaits is not None else f"case{case}"
        init = "" if args.init == TableIII.init else f"_init{args.init}"  # keep both starts apart
        args = replace(
            args, name=f"{label}_NT{args.n_memory}_{args.reward}{init}_seed{args.seed}"
        )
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
    from microrobot_env.wrappers import DecisionNoise

    env = gym.make("MicroRobotChemotaxis-v0", **env_kwargs(args))
    if args.decision_noise > 0:
        env = DecisionNoise(env, args.decision_noise)
    return env


def agent_kwargs(args: Args) -> dict[str, Any]:
    """``DoubleDQN`` keyword arguments of the agent options of ``args`` (a :class:`TableIII`)."""
    names = [f.name for f in fields(TableIII)]
    return TableIII(**{k: getattr(args, k) for k in names}).agent_kwargs(args.reward)


def _checkpoints(run: Path) -> list[tuple[int, Path]]:
    out = []
    for p in (run / "checkpoints").glob("episode_*.zip"):
        m = re.fullmatch(r"episode_(\d+)\.zip", p.name)
        if m and (run / "checkpoints" / f"episode_{m.group(1)}_buffer.pkl").exists():
            out.append((int(m.group(1)), p))
    return sorted(out)


def _save_checkpoint(model, run: Path, episode: int) -> None:
    ck = run / "checkpoints"
    ck.mkdir(parents=True, exist_ok=True)
    # Buffer first: a checkpoint counts only once its .zip exists (see _checkpoints).
    tmp = ck / f".episode_{episode:05d}_buffer.pkl.tmp"
    model.save_replay_buffer(tmp)
    os.replace(tmp, ck / f"episode_{episode:05d}_buffer.pkl")
    tmp = ck / f".episode_{episode:05d}.tmp.zip"
    model.save(tmp)
    os.replace(tmp, ck / f"episode_{episode:05d}.zip")


def _tensorboard_logger(model, folder: Path, start_episode: int):
    """SB3's logger writing TensorBoard events into ``folder`` with the episode as the x-axis
    (the paper's learning curves); the events of an interrupted attempt after the checkpoint
    ``start_episode`` are purged."""
    from stable_baselines3.common.logger import Logger, TensorBoardOutputFormat
    from torch.utils.tensorboard import SummaryWriter

    class EpisodeLogger(Logger):
        def dump(self, step: int = 0) -> None:
            super().dump(step=model.n_episodes)

    fmt = TensorBoardOutputFormat(str(folder))
    fmt.writer.close()
    fmt.writer = SummaryWriter(str(folder), purge_step=start_episode + 1)
    return EpisodeLogger(str(folder), [fmt])


def _hparams(args: Args):
    """The run's settings as a TensorBoard hparams record, with the metrics to compare."""
    from stable_baselines3.common.logger import HParam

    plain = {k: v for k, v in asdict(args).items() if isinstance(v, (int, float, str, bool))}
    return HParam(plain, {"episode/return": 0.0, "episode/gain": 0.0})


class _Recorder:
    """Per-episode bookkeeping: CSV row, TensorBoard scalars, progress bar, checkpoints."""

    def __init__(self, model, args: Args, run: Path, start_episode: int, wall0: float) -> None:
        self.model, self.args, self.run = model, args, run
        self.t0 = time.perf_counter() - wall0
        path = run / "episodes.csv"
        new = not path.exists() or start_episode == 0
        if not new:  # cut the CSV back to the checkpoint we resume from
            rows = [r for r in mrio.read_csv(path) if int(r["episode"]) <= start_episode]
            mrio.write_csv(path, rows)
        self.fh = open(path, "w" if new else "a", newline="")  # noqa: SIM115
        self.writer_csv = csv.DictWriter(self.fh, fieldnames=CSV_FIELDS, lineterminator="\n")
        if new:
            self.writer_csv.writeheader()
        # The model's SB3 logger writes the TensorBoard scalars (one source: the EpisodeRecord);
        # purge_step drops the events of an interrupted attempt after the checkpoint.
        model.set_logger(_tensorboard_logger(model, run / "tb", start_episode))
        model.logger.record("hparams", _hparams(args))
        self.bar = None
        if args.progress:
            from tqdm.auto import tqdm

            self.bar = tqdm(
                total=args.episodes,
                initial=start_episode,
                unit="ep",
                desc=args.name,
                dynamic_ncols=True,
            )

    def __call__(self, rec) -> None:
        row = rec.as_dict()
        row["wall_s"] = round(time.perf_counter() - self.t0, 3)
        self.writer_csv.writerow({k: row[k] for k in CSV_FIELDS})
        self.fh.flush()
        ep = rec.episode
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(
                ret=f"{rec.episode_return:.2f}", gain=f"{rec.gain:.1f}", eps=f"{rec.epsilon:.2f}"
            )
        k = self.args.checkpoint_every
        if k and ep % k == 0:
            _save_checkpoint(self.model, self.run, ep)

    def close(self) -> float:
        self.fh.close()
        self.model.logger.close()
        if self.bar is not None:
            self.bar.close()
        return time.perf_counter() - self.t0


def main(args: Args) -> Path:
    """Train (or resume) one run; returns its folder."""
    import torch as th

    from microrobot_env.agents import DoubleDQN

    args = resolve(args)
    th.set_num_threads(args.torch_threads)
    run = Path(args.runs_dir) / args.name
    env = make_env(args)
    kwargs = agent_kwargs(args)
    start, wall0 = 0, 0.0
    if args.resume and _checkpoints(run):
        old = json.loads((run / "config.json").read_text())["args"]
        mine = asdict(args)
        clash = {
            k: (old[k], mine[k])
            for k in old
            if k not in RESUME_FREE and mrio.jsonable(mine.get(k)) != old[k]
        }
        if clash:
            raise ValueError(f"resume: arguments differ from the interrupted run: {clash}")
        start, ckpt = _checkpoints(run)[-1]
        model = DoubleDQN.load(ckpt, env=env)
        model.load_replay_buffer(ckpt.with_name(f"episode_{start:05d}_buffer.pkl"))
        rows = mrio.read_csv(run / "episodes.csv")
        wall0 = float(next((r["wall_s"] for r in rows if int(r["episode"]) == start), 0.0))
    else:
        if (run / "model.zip").exists() and not args.resume:
            raise ValueError(
                f"run folder {run} already holds a finished run: pick another name or delete it"
            )
        run.mkdir(parents=True, exist_ok=True)
        model = DoubleDQN(env=env, seed=args.seed, **kwargs)
        core = env.unwrapped
        mrio.write_json(
            run / "config.json",
            {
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
                "git": provenance.git_commit(),
                "command": provenance.command_line(),
            },
        )
    recorder = _Recorder(model, args, run, start, wall0)
    model.episode_callback = recorder
    try:
        model.learn_episodes(args.episodes)
    finally:
        wall = recorder.close()
        model.episode_callback = None
    k = args.checkpoint_every
    if not k or args.episodes % k:
        _save_checkpoint(model, run, args.episodes)
    tmp = run / ".model.tmp.zip"
    model.save(tmp)
    os.replace(tmp, run / "model.zip")
    mrio.write_json(
        run / "summary.json",
        {
            "episodes": model.n_episodes,
            "decisions": model.num_timesteps,
            "gradient_steps": model._n_updates,
            "target_copies": model.n_target_copies,
            "wall_s": wall,
            "decisions_per_s": model.num_timesteps / max(wall, 1e-9),
        },
    )
    env.close()
    if args.test_after > 0:
        from microrobot_experiments import test_model

        test_model.main(test_model.Args(run=str(run), n_tests=args.test_after))
    return run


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
