"""An exclusive lock on a run folder, held for the whole of a run.

Two processes that train into the same ``runs/<name>/`` would interleave their rows of
``episodes.csv`` and overwrite each other's checkpoints. :class:`RunLock` takes an exclusive
``flock`` on ``<run>/.lock`` (the file holds the PID and host of the holder, for the message a
second process gets) and keeps it until the run ends. The operating system drops the lock when its
process dies, however it dies (``SIGKILL`` included), so a stale lock file never blocks a later
run: only a living holder does.

``flock`` locks are advisory and, on network file systems, only as good as the file system's
support (NFSv4 and Lustre emulate them; some older mounts do not). Where ``fcntl`` is missing
(Windows), ``msvcrt.locking`` on the file's first byte plays the same role.
"""

from __future__ import annotations

import contextlib
import os
import socket
import time
from pathlib import Path
from types import TracebackType

__all__ = ["LOCK_NAME", "RunLock", "RunLockedError", "lock_holder"]

LOCK_NAME = ".lock"


class RunLockedError(FileExistsError):
    """Another living process holds the run folder (a user error: one line, exit status 2)."""


def lock_holder(folder: str | os.PathLike) -> str:
    """What the lock file of ``folder`` says about its holder ("PID 123 on host h since ...")."""
    try:
        text = (Path(folder) / LOCK_NAME).read_text().strip()
    except OSError:
        return "an unknown process"
    fields = dict(part.split("=", 1) for part in text.split() if "=" in part)
    if "pid" not in fields:
        return "an unknown process"
    since = fields.get("since", "?").replace("T", " ")
    return f"PID {fields['pid']} on host {fields.get('host', '?')} (since {since} UTC)"


def _try_lock(fd: int) -> bool:
    try:
        import fcntl
    except ImportError:  # Windows
        import msvcrt

        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)  # type: ignore[attr-defined]
        except OSError:
            return False
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except (BlockingIOError, PermissionError):
        return False
    return True


def _unlock(fd: int) -> None:
    try:
        import fcntl
    except ImportError:
        import msvcrt

        os.lseek(fd, 0, os.SEEK_SET)
        with contextlib.suppress(OSError):
            msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)  # type: ignore[attr-defined]
        return
    fcntl.flock(fd, fcntl.LOCK_UN)


class RunLock:
    """``with RunLock(run_folder): ...`` holds the folder exclusively (creating it if needed).

    A second process (or a second ``RunLock`` on the same folder in this process) raises
    :class:`RunLockedError` at once, naming the holder; nothing waits.
    """

    def __init__(self, folder: str | os.PathLike, what: str = "run folder") -> None:
        self.folder = Path(folder)
        self.what = what
        self.fd: int | None = None

    def acquire(self) -> RunLock:
        if self.fd is not None:
            raise RuntimeError(f"{self.folder}: lock already held by this object")
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.folder / LOCK_NAME
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        if not _try_lock(fd):
            os.close(fd)
            raise RunLockedError(
                f"{self.what} {self.folder} is in use by {lock_holder(self.folder)}: wait for "
                f"it to finish or stop it (a lock left by a dead process frees itself)"
            )
        stamp = time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime())
        text = f"pid={os.getpid()} host={socket.gethostname()} since={stamp}\n"
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        os.write(fd, text.encode())
        os.fsync(fd)
        self.fd = fd
        return self

    def release(self) -> None:
        if self.fd is None:
            return
        fd, self.fd = self.fd, None
        try:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, 0)  # the file stays (removing it would race a new holder)
            _unlock(fd)
        finally:
            os.close(fd)

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.release()
