"""Checkpoints of a training run, resumption that survives damaged files, and clean interruption.

A checkpoint after episode ``k`` is ``checkpoints/episode_<k>.zip`` (the model with its
schedules, counters and random generator) and ``checkpoints/episode_<k>_buffer.pkl`` (the replay
buffer). Both are written to unique temporary names in the same folder, fsynced, renamed into
place and the folder fsynced; the buffer first, so that a ``.zip`` whose buffer is missing is never
taken for a checkpoint. ``episodes.csv`` is fsynced before every checkpoint, so a checkpoint on
disk implies its rows on disk. Every checkpoint is kept (at least the last two are needed: the
newest can be the one a crash damaged).

:func:`load_newest` tries the checkpoints from the newest to the oldest, names every file it
rejects and why, and returns the newest intact one; :func:`csv_lines_through` checks that
``episodes.csv`` holds every episode up to that checkpoint before it is cut back.

:class:`StopOnSignal` turns the first SIGINT (Ctrl-C) or SIGTERM into a request to stop at the
next episode boundary, where the training saves a checkpoint and raises
:class:`TrainingInterrupted` with the command that resumes it; a second signal stops at once.

The model zips and buffer pickles are Python pickles: loading one runs code from the file. Load
only checkpoints you made yourself.
"""

from __future__ import annotations

import dataclasses
import io
import re
import shlex
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from microrobot_env import io as mrio

__all__ = [
    "StopOnSignal",
    "TrainingInterrupted",
    "check_resumable",
    "checkpoint_paths",
    "clean_temporaries",
    "csv_lines_through",
    "has_checkpoint",
    "load_newest",
    "resume_command",
    "save_checkpoint",
]

_ZIP_RE = re.compile(r"episode_(\d+)\.zip")


class TrainingInterrupted(KeyboardInterrupt):
    """A training stopped by a signal; ``str()`` says where and how to resume, ``code`` is the
    exit status (130 for SIGINT, 143 for SIGTERM)."""

    def __init__(self, message: str, code: int = 130) -> None:
        super().__init__(message)
        self.code = code


def checkpoint_paths(run: Path) -> list[tuple[int, Path]]:
    """``(episode, zip path)`` of every checkpoint whose buffer file exists, oldest first."""
    out = []
    for p in (run / "checkpoints").glob("episode_*.zip"):
        m = _ZIP_RE.fullmatch(p.name)
        if m and buffer_path(p).exists():
            out.append((int(m.group(1)), p))
    return sorted(out)


def buffer_path(zip_path: Path) -> Path:
    return zip_path.with_name(zip_path.name[: -len(".zip")] + "_buffer.pkl")


def has_checkpoint(run: str | Path) -> bool:
    """True when ``run`` holds at least one checkpoint (``--resume`` then has something to try)."""
    return bool(checkpoint_paths(Path(run)))


def check_resumable(run: Path, args: dict[str, Any], free: Sequence[str] = ()) -> None:
    """Refuse a ``--resume`` of ``run`` with nothing to resume, or whose arguments ``args`` (a
    dict) differ from those in its ``config.json`` (other than the names in ``free``)."""
    if not (run / "config.json").is_file():
        raise FileNotFoundError(
            f"nothing to resume: {run} holds no run (no config.json); start it without --resume"
        )
    if not has_checkpoint(run):
        raise FileNotFoundError(
            f"nothing to resume: {run} holds no checkpoint yet (the run stopped before its first"
            f" one); start it again without --resume"
        )
    old = mrio.read_json(run / "config.json")["args"]
    clash = {
        k: (old[k], args.get(k))
        for k in old
        if k not in free and mrio.jsonable(args.get(k)) != old[k]
    }
    if clash:
        raise ValueError(f"resume: arguments differ from the interrupted run: {clash}")


def clean_temporaries(run: Path) -> None:
    """Remove temporary files that a killed writer left in ``run`` (call with the run locked)."""
    for folder in (run, run / "checkpoints"):
        for p in folder.glob(".*.tmp"):
            p.unlink(missing_ok=True)


def save_checkpoint(model: Any, run: Path, episode: int) -> None:
    """Write the checkpoint of ``model`` after ``episode`` atomically and durably."""
    ck = run / "checkpoints"
    stem = f"episode_{episode:05d}"
    buf = io.BytesIO()
    model.save_replay_buffer(buf)
    mrio.atomic_write_bytes(ck / f"{stem}_buffer.pkl", buf.getvalue())
    buf = io.BytesIO()
    model.save(buf)
    mrio.atomic_write_bytes(ck / f"{stem}.zip", buf.getvalue())


def load_newest(run: Path, load: Any, warn: Any = None) -> tuple[int, Any, list[str]]:
    """The newest checkpoint of ``run`` that loads: ``(episode, model, rejections)``.

    ``load(zip_path, buffer_path)`` returns the model or raises; a checkpoint is also rejected
    when the model's episode count or buffer size disagrees with its file name. ``warn`` (default:
    print to stderr) gets one line per rejected checkpoint. Raises ``FileNotFoundError`` (listing
    the rejections) when none loads.
    """
    warn = warn or (lambda msg: print(msg, file=sys.stderr, flush=True))
    rejected: list[str] = []
    for episode, zpath in reversed(checkpoint_paths(run)):
        try:
            model = load(zpath, buffer_path(zpath))
            if model.n_episodes != episode:
                raise ValueError(f"it holds {model.n_episodes} episodes, its name says {episode}")
            size, expect = model.replay_buffer.size(), min(model.num_timesteps, model.buffer_size)
            if size != expect:
                raise ValueError(f"its buffer holds {size} transitions, the model {expect}")
        except Exception as err:  # any damage: say which file and why, try the previous one
            why = " ".join(f"{type(err).__name__}: {err}".split())[:300]
            line = f"resume: rejected checkpoint {zpath} (+ {buffer_path(zpath).name}): {why}"
            rejected.append(line)
            warn(line)
            continue
        return episode, model, rejected
    found = "no checkpoint" if not rejected else "no intact checkpoint"
    raise FileNotFoundError(
        f"nothing to resume: {run}/checkpoints holds {found}"
        + ("" if not rejected else f" ({len(rejected)} rejected, listed above)")
        + "; start the run again without --resume (after deleting the folder)"
    )


def csv_lines_through(path: Path, header: Sequence[str], episode: int) -> list[str]:
    """The lines of ``episodes.csv`` (header included) for episodes 1..``episode``.

    Rows after ``episode`` (written after the checkpoint by the interrupted attempt, the last
    possibly cut mid-line) are dropped. ``ValueError`` if the file lacks a complete, well-formed
    row for any episode up to ``episode``: such a file was damaged, and resuming would lose rows.
    """
    head = ",".join(header)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise FileNotFoundError(
            f"resume: {path} is missing but the checkpoint is at episode {episode}"
        ) from None
    lines = text.split("\n")
    if not lines or lines[0] != head:
        raise ValueError(f"resume: {path} does not start with the header {head!r}")
    good = [lines[0]]
    # The last element follows the final newline: empty, or a line cut mid-way (never trusted).
    for line in lines[1:-1]:
        if len(good) > episode or not _row_ok(line, len(header), len(good)):
            break
        good.append(line)
    if len(good) - 1 < episode:
        raise ValueError(
            f"resume: {path} holds complete rows for episodes 1..{len(good) - 1} only, but the "
            f"checkpoint is at episode {episode} (row {len(good)} is missing or damaged); "
            "resuming would lose those rows: repair or delete the file's damaged part, or "
            "delete the checkpoints newer than its last complete row"
        )
    return good


def _row_ok(line: str, n_fields: int, episode: int) -> bool:
    cells = line.split(",")
    if len(cells) != n_fields or cells[0] != str(episode):
        return False
    try:
        [float(c) for c in cells]
    except ValueError:
        return False
    return True


def resume_command(args: Any, program: str = "microrobot-train", resume: bool = True) -> str:
    """The command line that continues the run of ``args`` (a resolved ``train.Args``): every
    option that differs from its default, then ``--resume`` (unless ``resume`` is false: the
    command that starts the run again)."""
    parts = [program]
    for f in dataclasses.fields(args):
        if f.name == "resume":
            continue
        value = getattr(args, f.name)
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
        if value == default:
            continue
        flag = "--" + f.name.replace("_", "-")
        if isinstance(value, bool):
            parts.append(flag if value else "--no-" + f.name.replace("_", "-"))
        elif value is None:
            parts += [flag, "none"]
        elif isinstance(value, (tuple, list)):
            parts += [flag, *(shlex.quote(str(v)) for v in value)]
        else:
            parts += [flag, shlex.quote(str(value))]
    return " ".join([*parts, "--resume"] if resume else parts)


class StopOnSignal:
    """``with StopOnSignal() as stop:``: the first SIGINT/SIGTERM sets ``stop.signum`` (the loop
    checks it at its next episode boundary); a second one raises ``KeyboardInterrupt`` at once.

    Only the main thread can install signal handlers; elsewhere this does nothing.
    """

    SIGNALS = tuple(
        s for s in (getattr(signal, "SIGINT", None), getattr(signal, "SIGTERM", None)) if s
    )

    def __init__(self, notice: str = "stopping at the end of this episode") -> None:
        self.signum: int | None = None
        self.notice = notice
        self._old: dict[int, Any] = {}

    @property
    def requested(self) -> bool:
        return self.signum is not None

    @property
    def code(self) -> int:
        return 128 + int(self.signum or signal.SIGINT)

    def _handler(self, signum: int, frame: Any) -> None:
        if self.signum is not None:
            raise KeyboardInterrupt
        self.signum = signum
        name = signal.Signals(signum).name
        print(
            f"\n{name}: {self.notice} (send it again to stop at once)", file=sys.stderr, flush=True
        )

    def __enter__(self) -> StopOnSignal:
        if threading.current_thread() is threading.main_thread():
            for s in self.SIGNALS:
                self._old[s] = signal.getsignal(s)
                signal.signal(s, self._handler)
        return self

    def __exit__(self, *exc: Any) -> None:
        for s, old in self._old.items():
            signal.signal(s, old if old is not None else signal.SIG_DFL)
        self._old.clear()
