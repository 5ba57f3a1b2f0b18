"""The per-episode record of a training run: ``episodes.csv``, TensorBoard scalars, the progress
bar, the periodic checkpoints, and the stop at an episode boundary that a signal requested.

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
from microrobot_experiments import checkpoints as ckpt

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
        from torch.utils.tensorboard import SummaryWriter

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
        # purge_step drops events of episodes after the checkpoint from an interrupted attempt.
        self.tb = SummaryWriter(str(run / "tb"), purge_step=start_episode + 1)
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
        for key, tag in (
            ("episode_return", "episode/return"),
            ("gain", "episode/gain"),
            ("theta_h", "episode/theta_h_final"),
            ("epsilon", "train/epsilon"),
            ("learning_rate", "train/learning_rate"),
            ("loss", "train/loss"),
            ("length", "episode/length"),
        ):
            self.tb.add_scalar(tag, row[key], ep)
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
        self.tb.close()
        if self.bar is not None:
            self.bar.close()
        return time.perf_counter() - self.t0
