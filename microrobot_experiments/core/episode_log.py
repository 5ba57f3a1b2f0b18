"""The per-episode record of a training run: ``episodes.csv``, the TensorBoard scalars (through the
model's SB3 logger), the progress bar, the periodic checkpoints, and the stop at an episode
boundary that a signal requested.

``episodes.csv`` is appended row by row (flushed after each) and fsynced before every
checkpoint, so that every checkpoint on disk has its rows on disk.
"""

from __future__ import annotations

import csv
import os
import time
from pathlib import Path
from typing import Any

from microrobot_env import io as mrio
from microrobot_experiments.core import checkpoints as ckpt

__all__ = ["CSV_FIELDS", "EpisodeLog"]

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


def tensorboard_logger(model, folder: Path, start_episode: int):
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


def hparams(args: Any):
    """The run's settings as a TensorBoard hparams record, with the metrics to compare."""
    from dataclasses import asdict

    from stable_baselines3.common.logger import HParam

    plain = {k: v for k, v in asdict(args).items() if isinstance(v, (int, float, str, bool))}
    return HParam(plain, {"episode/return": 0.0, "episode/gain": 0.0})


class EpisodeLog:
    """Per-episode bookkeeping: CSV row, TensorBoard scalars, progress bar, checkpoints, and the
    stop at an episode boundary that a signal requested."""

    def __init__(
        self,
        model,
        args: Any,
        run: Path,
        start_episode: int,
        wall0: float,
        csv_lines: list[str] | None,
        stop: ckpt.StopOnSignal,
    ) -> None:
        self.model, self.args, self.run, self.stop = model, args, run, stop
        self.t0 = time.perf_counter() - wall0
        self.last_checkpoint = start_episode
        self.stopped_at: int | None = None
        path = run / "episodes.csv"
        if csv_lines is None:
            self.fh = open(path, "w", newline="")  # noqa: SIM115
            self.fh.write(",".join(CSV_FIELDS) + "\n")
        else:  # cut the CSV back to the checkpoint we resume from (checked by the caller)
            mrio.atomic_write_text(path, "\n".join(csv_lines) + "\n")
            self.fh = open(path, "a", newline="")  # noqa: SIM115
        self.writer_csv = csv.DictWriter(self.fh, fieldnames=CSV_FIELDS, lineterminator="\n")
        # The model's SB3 logger writes the TensorBoard scalars (one source: the EpisodeRecord);
        # purge_step drops the events of an interrupted attempt after the checkpoint.
        model.set_logger(tensorboard_logger(model, run / "tb", start_episode))
        model.logger.record("hparams", hparams(args))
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

    def checkpoint(self, episode: int) -> None:
        """fsync the CSV rows so far, then write the checkpoint (rows on disk before it)."""
        self.fh.flush()
        os.fsync(self.fh.fileno())
        ckpt.save_checkpoint(self.model, self.run, episode)
        self.last_checkpoint = episode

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
        if (k and ep % k == 0) or (self.stop.requested and ep < self.args.episodes):
            self.checkpoint(ep)
        if self.stop.requested and ep < self.args.episodes:
            self.stopped_at = ep
            self.model._max_episodes = ep  # learn_episodes returns before the next episode

    def close(self) -> float:
        self.fh.flush()
        os.fsync(self.fh.fileno())
        self.fh.close()
        self.model.logger.close()
        if self.bar is not None:
            self.bar.close()
        return time.perf_counter() - self.t0
