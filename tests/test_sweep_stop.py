"""Stopping a sweep with a real SIGINT or SIGTERM: no queued run starts, the running trainings
stop at the end of their episode with a checkpoint, the sweep ends within seconds with a correct
count and the table of what finished, and a rerun resumes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from microrobot_env.io import read_csv, read_json
from microrobot_experiments.sweeps import sweep

REPO = Path(__file__).resolve().parents[1]
BASE = {"t_life": 2.0, "episodes": 3000, "checkpoint_every": 0}


def _grid(episodes: int = 3000, seeds=(0, 1, 2, 3)) -> dict:
    return {
        "name": "stop",
        "base": {**BASE, "episodes": episodes},
        "grid": {"seed": list(seeds)},
        "run_name": "stop_seed{seed}",
    }


def _start(runs: Path, workers: int) -> subprocess.Popen:
    env = dict(os.environ, NUMBA_NUM_THREADS="1", PYTHONPATH=str(REPO))
    argv = ["--grid", json.dumps(_grid()), "--runs-dir", str(runs), "--workers", str(workers)]
    return subprocess.Popen(
        [sys.executable, "-m", "microrobot_experiments.sweeps.sweep", *argv, "--no-progress"],
        env=env,
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _episodes(run: Path) -> int:
    try:
        return len((run / "episodes.csv").read_text().splitlines()) - 1
    except FileNotFoundError:
        return 0


def _stop(proc: subprocess.Popen, runs: Path, until, signum: int) -> tuple[float, str, str]:
    """Send ``signum`` to the sweep once ``until()`` holds (its trainings are under way); the
    seconds from the signal to the sweep's exit, its stdout and stderr."""
    t0 = time.monotonic()
    while not until() and proc.poll() is None and time.monotonic() - t0 < 240:
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()
    t_signal = time.monotonic()
    os.kill(proc.pid, signum)
    out, err = proc.communicate(timeout=60)
    return time.monotonic() - t_signal, out, err


def _checkpoints(run: Path) -> list[str]:
    return sorted(p.name for p in (run / "checkpoints").glob("episode_*.zip"))


def _check_stopped(runs: Path, proc, wall, err, signum, done: int, stopped: list[str]):
    assert proc.returncode == 128 + signum, err
    assert wall < 10.0, f"the sweep took {wall:.1f} s to stop"
    last = err.strip().splitlines()[-1]
    n_left = 4 - done - len(stopped)
    assert (
        f"sweep stop stopped: {done} of 4 runs done, {len(stopped)} stopped with a checkpoint, "
        f"{n_left} not started"
    ) in last, err
    assert "Traceback" not in err
    assert sorted(p.name for p in runs.glob("stop_seed*")) == sorted(
        [f"stop_seed{i}" for i in range(done)] + stopped
    )  # no queued run was started
    for name in stopped:
        assert _checkpoints(runs / name), name  # the checkpoint of the stop
        assert not (runs / name / "model.zip").exists()
    table = read_json(runs / "stop_sweep.json")
    assert [r["run"] for r in table["rows"]] == [f"stop_seed{i}" for i in range(done)]
    assert len(read_csv(runs / "stop_sweep.csv")) == done


POSIX = pytest.mark.skipif(os.name != "posix", reason="POSIX signals")


@POSIX
@pytest.mark.parametrize(
    ("workers", "signum"),
    [
        (1, signal.SIGTERM),
        pytest.param(1, signal.SIGINT, marks=pytest.mark.slow),
        pytest.param(2, signal.SIGINT, marks=pytest.mark.slow),
        pytest.param(2, signal.SIGTERM, marks=pytest.mark.slow),
    ],
    ids=["inline-SIGTERM", "inline-SIGINT", "pool-SIGINT", "pool-SIGTERM"],
)
def test_a_signal_stops_a_sweep_within_seconds_and_a_rerun_resumes(tmp_path, workers, signum):
    runs = tmp_path / "runs"
    sweep.run_sweep(_grid(episodes=2, seeds=(0,)), runs, workers=1, progress=False)  # done
    proc = _start(runs, workers)
    running = [f"stop_seed{i}" for i in range(1, 1 + workers)]
    wall, _, err = _stop(proc, runs, lambda: all(_episodes(runs / r) > 3 for r in running), signum)
    _check_stopped(runs, proc, wall, err, signum, 1, running)
    if workers == 1 and signum == signal.SIGTERM:
        return  # the CI case; the slow ones also rerun
    # a rerun (one worker) resumes the first stopped run from its checkpoint
    first = runs / "stop_seed1"
    episode = int(_checkpoints(first)[0][len("episode_") : -len(".zip")])
    proc = _start(runs, workers=1)
    wall, out, err = _stop(proc, runs, lambda: _episodes(first) > episode + 3, signal.SIGINT)
    assert f"resuming {first} from episode {episode}" in out, out
    _check_stopped(runs, proc, wall, err, signal.SIGINT, 1, running)
    assert _checkpoints(first)[-1] > f"episode_{episode:05d}.zip"  # stopped again, further on
