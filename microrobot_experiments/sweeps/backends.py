"""Where the runs of a sweep execute: in this process, in a pool of local worker processes, or on
Ray. Every backend calls :func:`execute` for one run.

Pool workers end when the sweep's process dies, however it dies (``SIGKILL`` included): on Linux
the kernel notifies them (``prctl(PR_SET_PDEATHSIG)``, SIGUSR1) and they SIGTERM themselves,
elsewhere a watchdog thread that polls the parent's PID does. A worker in the middle of a
training then stops at the end of its episode with a checkpoint (the training's SIGTERM handling)
and exits; a watchdog ends it for good after a grace period. Orphans therefore never go on
training queued runs, and a rerun of the sweep resumes the interrupted runs.

Stopping a sweep (:class:`SweepStop`, SIGINT or SIGTERM to the sweep's process): no queued run
starts, every worker gets one SIGTERM (a training stops at the end of its episode with a
checkpoint; a worker between runs starts nothing more) and the sweep waits for them. Pool workers
run in their own process group, so a Ctrl-C at the terminal reaches only the sweep, which passes
it on once (a training that got the terminal's SIGINT and then the sweep's SIGTERM would take the
second for "stop at once").
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
import traceback
from pathlib import Path
from typing import Any

from microrobot_experiments.core.checkpoints import StopOnSignal
from microrobot_experiments.sweeps.tasks import load_task

__all__ = [
    "REPO",
    "SweepStop",
    "die_with_parent",
    "execute",
    "map_local",
    "run_inline",
    "run_local",
    "run_ray",
]

REPO = Path(__file__).resolve().parents[2]
PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _limit_threads() -> None:
    """One numba and one OpenMP thread per run, unless the user's environment says otherwise.

    Only in a pool worker, before its first task: numba refuses a new thread count once its
    thread pool has started, so the sweep's own process (and ``workers=1``, which runs there)
    keeps its environment untouched.
    """
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if "numba" in sys.modules:  # imported while unpickling the task: read the new value now
        sys.modules["numba"].config.reload_config()
    if str(REPO) not in sys.path:
        sys.path.insert(0, str(REPO))


_PARENT: list[int] = []
"""In a pool worker: the PID of the sweep's process (set by the pool's initializer)."""
_BUSY = threading.Event()
"""Set while a pool worker runs a task."""
_GONE = threading.Event()
"""Set in a pool worker once its parent is known to be dead."""


_STOPPING = threading.Event()
"""Set in a pool worker once the sweep asked it to stop: it starts no further run."""


class SweepStop(StopOnSignal):
    """``with SweepStop() as stop:`` turns the first SIGINT/SIGTERM of the sweep's process into a
    stop request (``stop.requested``, ``stop.signum``), a second into ``KeyboardInterrupt``.

    While ``stop.inline`` is set (a run in this process, before or after its training's own
    handler is installed), the first signal also raises ``KeyboardInterrupt``: that run has
    nothing to checkpoint yet. Only the main thread can install handlers; elsewhere this does
    nothing but carry the request.
    """

    def __init__(self) -> None:
        super().__init__()
        self.event = threading.Event()
        self.inline = False

    @property
    def requested(self) -> bool:
        return self.event.is_set()

    def request(self, signum: int) -> None:
        if self.signum is None:
            self.signum = signum
        self.event.set()

    def _handler(self, signum: int, frame: Any) -> None:
        again = self.requested
        self.request(signum)
        if again or self.inline:
            raise KeyboardInterrupt
        print(
            f"\n{signal.Signals(signum).name}: stopping the sweep: no queued run starts, running "
            "trainings stop at the end of their episode with a checkpoint (send it again to stop "
            "at once)",
            file=sys.stderr,
            flush=True,
        )


def _orphaned() -> bool:
    return _GONE.is_set() or (bool(_PARENT) and os.getppid() != _PARENT[0])


def execute(task_name: str, params: dict[str, Any], run_dir: str) -> dict[str, Any]:
    """Run one point in this process (the body of every backend's worker). A failure becomes a
    ``"failed"`` row; only an interruption (``KeyboardInterrupt``, a training stopped by a
    signal) propagates."""
    if _orphaned():  # the sweep died: start nothing new (the pool had queued this run)
        os._exit(1)
    if _STOPPING.is_set():  # the sweep is stopping: a run the pool had queued does not start
        return {"status": "not started"}
    t0 = time.perf_counter()
    _BUSY.set()
    try:
        task = load_task(task_name)
        out = task.run(params, Path(run_dir))
        return {"status": "ran", "elapsed_s": round(time.perf_counter() - t0, 3), **out}
    except KeyboardInterrupt:
        if _PARENT:  # a pool worker whose run was stopped: it starts nothing more
            _STOPPING.set()
        raise
    except Exception as err:  # a failed run is reported, not fatal to the sweep
        return {
            "status": "failed",
            "elapsed_s": round(time.perf_counter() - t0, 3),
            "error": f"{type(err).__name__}: {err}",
            "traceback": traceback.format_exc(limit=8),
        }
    finally:
        _BUSY.clear()


def _on_parent_death(signum: int, frame: Any) -> None:
    # The kernel's notice (SIGUSR1) can come before getppid() changes, and once per thread of
    # the dying parent (the child is handed from thread to thread): act on the first only.
    # SIGTERM this process: a training stops at its episode boundary; an idle worker ends.
    if _GONE.is_set():
        return
    _GONE.set()
    os.kill(os.getpid(), signal.SIGTERM)


def _set_pdeathsig(signum: int) -> bool:
    """Ask the Linux kernel to send ``signum`` to this process when its parent dies."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(signum), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def die_with_parent(parent_pid: int, poll_s: float = 0.5, grace_s: float = 30.0) -> None:
    """End this process when the process ``parent_pid`` (its parent) dies.

    SIGTERM first (on Linux from a handler of the kernel's parent-death signal, SIGUSR1;
    elsewhere from a watchdog thread that polls the parent's PID), so that a training in progress
    checkpoints at its next episode boundary and stops; ``os._exit(1)`` as soon as no task runs,
    and ``grace_s`` seconds later at the latest. A queued task never starts (:func:`execute`
    checks first). Call it from the main thread.
    """
    _PARENT[:] = [parent_pid]
    kernel = False
    if hasattr(signal, "SIGUSR1") and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGUSR1, _on_parent_death)
        kernel = _set_pdeathsig(signal.SIGUSR1)

    def watch() -> None:
        while os.getppid() == parent_pid and not _GONE.is_set():
            time.sleep(poll_s)
        first = not _GONE.is_set()
        _GONE.set()
        if not kernel and first:
            with contextlib.suppress(OSError):
                os.kill(os.getpid(), signal.SIGTERM)
        deadline = time.monotonic() + grace_s
        while _BUSY.is_set() and time.monotonic() < deadline:
            time.sleep(poll_s)
        os._exit(1)

    if os.getppid() != parent_pid and kernel:  # the parent died before prctl took effect
        _on_parent_death(signal.SIGUSR1, None)
    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def _on_stop(signum: int, frame: Any) -> None:
    """A pool worker's SIGTERM outside a training (which installs its own handler): start no
    further run; a run still starting up (no training yet) stops now."""
    _STOPPING.set()
    if _BUSY.is_set():
        raise KeyboardInterrupt


def _worker_init(parent_pid: int) -> None:
    """Initializer of the local pool's worker processes: a process group of its own (terminal
    signals reach only the sweep, which passes a stop on once), SIGINT ignored, SIGTERM a stop
    request (:func:`_on_stop`)."""
    _limit_threads()
    if hasattr(os, "setpgid"):
        with contextlib.suppress(OSError):
            os.setpgid(0, 0)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_stop)
    die_with_parent(parent_pid)


def _stopped(err: BaseException) -> dict[str, Any]:
    return {"status": "stopped", "error": " ".join(str(err).split())[:300]}


def run_inline(jobs, progress: Any, on_result, stop: SweepStop | None = None) -> None:
    """``workers=1``: one run after the other in this process (no start-up cost per worker);
    after a stop request no further run starts."""
    stop = stop or SweepStop()
    for job in jobs:
        if stop.requested:
            return
        stop.inline = True
        try:
            result = execute(*job[1:])
        except KeyboardInterrupt as err:  # the run's training (or the sweep) got the signal
            stop.request(int(getattr(err, "code", 130)) - 128)
            result = _stopped(err)
        finally:
            stop.inline = False
        on_result(job[0], result)


def _signal_workers(pool: Any) -> None:
    for proc in list(getattr(pool, "_processes", {}).values()):
        with contextlib.suppress(OSError):
            os.kill(proc.pid, signal.SIGTERM)


def run_local(jobs, workers: int, progress: Any, on_result, stop: SweepStop | None = None) -> None:
    """The runs on a pool of ``workers`` processes. On a stop request: the queued runs are
    cancelled, every worker gets one SIGTERM (:func:`_on_stop`; a training stops at the end of its
    episode with a checkpoint), and the runs in progress are waited for."""
    import concurrent.futures as cf

    stop = stop or SweepStop()
    pool = _spawn_pool(workers)
    futures = {pool.submit(execute, *job[1:]): job[0] for job in jobs}
    pending = set(futures)
    passed_on = False
    try:
        while pending:
            if stop.requested and not passed_on:
                passed_on = True
                for fut in pending:
                    fut.cancel()  # those not yet handed to a worker
                _signal_workers(pool)
            done, pending = cf.wait(pending, timeout=0.2, return_when=cf.FIRST_COMPLETED)
            for fut in done:
                if fut.cancelled():
                    continue
                try:
                    result = fut.result()
                except KeyboardInterrupt as err:  # a training stopped with its checkpoint
                    result = _stopped(err)
                on_result(futures[fut], result)
            progress.poll()
    except BaseException:
        # A second signal: the runs in progress stop at once (their second signal) and keep
        # their last checkpoints; the queued runs are dropped.
        if passed_on:
            _signal_workers(pool)
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    if passed_on:
        # Every run has returned (its checkpoint written and its folder unlocked): end the idle
        # workers now rather than wait seconds for their interpreters to wind down.
        for proc in list(getattr(pool, "_processes", {}).values()):
            with contextlib.suppress(OSError):
                proc.kill()
    pool.shutdown()


def _spawn_pool(workers: int):
    """The local pool: ``workers`` spawned processes (no torch/numba state is forked; each worker
    imports what its task needs), set up by :func:`_worker_init`."""
    import concurrent.futures as cf
    import multiprocessing as mp

    return cf.ProcessPoolExecutor(
        max_workers=workers,
        mp_context=mp.get_context("spawn"),
        initializer=_worker_init,
        initargs=(os.getpid(),),
    )


def map_local(fn, items, workers: int = 0) -> list[Any]:
    """``[fn(x) for x in items]`` on up to ``workers`` processes of the sweep's local pool (0: one
    per core), in order. ``fn`` must be a module-level function; one worker or one item runs in
    this process."""
    items = list(items)
    workers = min(workers or os.cpu_count() or 1, len(items))
    if workers <= 1:
        return [fn(x) for x in items]
    pool = _spawn_pool(workers)
    try:
        futures = [pool.submit(fn, x) for x in items]
        out = [f.result() for f in futures]
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    return out


def run_ray(
    jobs,
    address: str | None,
    workers: int,
    upload: bool,
    progress: Any,
    on_result,
    stop: SweepStop | None = None,
) -> None:
    try:
        import ray
    except ImportError:
        raise ValueError(
            "Ray is not installed: pip install -e '.[ray]' (or drop --ray-address/--ray-local)"
        ) from None
    env = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    runtime_env: dict[str, Any] = {"env_vars": env}
    if upload:
        runtime_env["working_dir"] = str(REPO)
        runtime_env["excludes"] = ["runs/", ".git/", "**/__pycache__/", "results/*.npz"]
    else:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")]))
    started = False
    if not ray.is_initialized():
        kw: dict[str, Any] = dict(
            runtime_env=runtime_env, log_to_driver=False, configure_logging=False
        )
        if address:
            ray.init(address=address, **kw)
        else:  # a single-node Ray instance owned by this process
            ray.init(num_cpus=workers, include_dashboard=False, **kw)
        started = True
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(execute)
        refs = {remote.remote(*job[1:]): job[0] for job in jobs}
        while refs:
            if stop is not None and stop.requested:  # Ray stops its tasks at once
                for ref in refs:
                    ray.cancel(ref)
                return
            ready, _ = ray.wait(list(refs), num_returns=1, timeout=1.0)
            for ref in ready:
                on_result(refs.pop(ref), ray.get(ref))
            progress.poll()
    finally:
        if started:
            ray.shutdown()
