"""The sweep runner: grid expansion and validation, local and Ray execution, skip and resume."""

import json
import os
from pathlib import Path

import pytest

from microrobot_env.io import read_csv
from microrobot_experiments.sweeps import sweep

TINY = {
    "name": "tiny",
    "base": {"smoke": True, "case": "IV", "reward": "R2"},
    "grid": {"n_memory": [2], "seed": [0, 1]},
    "run_name": "tiny_NT{n_memory}_seed{seed}",
}
RUN_FILES = {"config.json", "episodes.csv", "model.zip", "summary.json", "tb", "checkpoints"}


def test_grid_expands_to_the_cartesian_product_with_names():
    s = sweep.parse_grid(
        {
            "name": "g",
            "base": {"reward": "R2"},
            "grid": [{"case": ["II", "IV"], "n_memory": [2, 4]}, {"case": ["I"], "n_memory": [2]}],
        }
    )
    names = [r.name for r in s.runs]
    assert names == [
        "g_caseII_n_memory2",
        "g_caseII_n_memory4",
        "g_caseIV_n_memory2",
        "g_caseIV_n_memory4",
        "g_caseI_n_memory2",
    ]
    assert s.runs[1].params == {"reward": "R2", "case": "II", "n_memory": 4}
    assert s.runs[1].point == {"case": "II", "n_memory": 4}
    assert s.task == "train"


def test_grid_from_json_text_and_file(tmp_path):
    f = tmp_path / "g.json"
    f.write_text(json.dumps(TINY))
    a, b = sweep.parse_grid(f), sweep.parse_grid(json.dumps(TINY))
    assert (
        [r.name for r in a.runs] == [r.name for r in b.runs] == ["tiny_NT2_seed0", "tiny_NT2_seed1"]
    )


@pytest.mark.parametrize(
    "grid, match",
    [
        ([1, 2], "expected a dict"),
        ("{not json", "not valid JSON"),
        ("no/such/file.json", "neither a JSON object nor an existing file"),
        ({"grid": {"seed": [0]}}, "give the sweep a name"),
        ({"name": "x", "grid": {"seed": [0]}, "bases": {}}, r"unknown keys \['bases'\]"),
        ({"name": "x"}, "grid must be a non-empty dict"),
        ({"name": "x", "grid": {}}, r"grid\[0\] is empty"),
        ({"name": "x", "grid": {"seed": []}}, "must be a non-empty list"),
        ({"name": "x", "grid": {"seed": 3}}, "must be a non-empty list"),
        ({"name": "x", "grid": {"sed": [0]}}, "unknown argument 'sed'"),
        ({"name": "x", "base": {"episods": 3}, "grid": {"seed": [0]}}, "argument 'episods'"),
        ({"name": "x", "grid": {"seed": [0, "1"]}}, "grid.seed='1' has the wrong type"),
        ({"name": "x", "grid": {"episodes": [2.5]}}, "grid.episodes=2.5 has the wrong type"),
        ({"name": "x", "base": {"seed": 0}, "grid": {"seed": [1]}}, "both in base and in grid"),
        ({"name": "x", "grid": {"seed": [0, 1]}, "run_name": "x_fixed"}, "both named 'x_fixed'"),
        ({"name": "x", "grid": {"seed": [0]}, "run_name": "x_{sead}"}, r"uses \['sead'\]"),
        ({"name": "x", "grid": {"case": ["a b"]}}, "bad characters"),
        ({"name": "x", "task": "nomodule", "grid": {"seed": [0]}}, "task='nomodule'"),
        ({"name": "x", "task": "json:nothing", "grid": {"seed": [0]}}, "is not allowed"),
    ],
)
def test_malformed_grid_is_refused_with_a_clear_error(grid, match):
    with pytest.raises(ValueError, match=match):
        sweep.parse_grid(grid)


def test_malformed_grid_is_refused_before_any_work(tmp_path):
    with pytest.raises(ValueError, match="malformed sweep grid"):
        sweep.run_sweep({"name": "x", "grid": {"seed": [0, 0.5]}}, tmp_path, progress=False)
    assert list(tmp_path.iterdir()) == []


def _by_run(rows):
    return {r["run"]: r for r in rows}


def test_local_sweep_runs_skips_and_resumes_after_a_run_is_deleted(tmp_path):
    runs = tmp_path / "runs"
    threads = {k: os.environ.get(k) for k in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS")}
    rows = sweep.run_sweep(TINY, runs, workers=2, progress=False)
    assert [r["status"] for r in rows] == ["ran", "ran"]
    for r in rows:  # each run folder is exactly what a single training writes
        assert RUN_FILES <= {p.name for p in (runs / r["run"]).iterdir()}
        assert r["episodes"] == 3 and r["n_memory"] == 2
    table = read_csv(runs / "tiny_sweep.csv")
    assert [t["run"] for t in table] == ["tiny_NT2_seed0", "tiny_NT2_seed1"]
    meta = json.loads((runs / "tiny_sweep.json").read_text())
    assert meta["ran"] == 2 and meta["n_runs"] == 2
    # everything complete: nothing runs again
    again = sweep.run_sweep(TINY, runs, workers=1, progress=False)
    assert [r["status"] for r in again] == ["skipped", "skipped"]
    # a deleted run is redone, the other skipped; same seed -> same learning curve
    import shutil

    shutil.rmtree(runs / "tiny_NT2_seed1")
    third = _by_run(sweep.run_sweep(TINY, runs, workers=1, progress=False))  # in-process
    assert third["tiny_NT2_seed0"]["status"] == "skipped"
    assert third["tiny_NT2_seed1"]["status"] == "ran"
    first = _by_run(rows)
    for key in ("return_first", "return_last", "gain_last"):
        assert third["tiny_NT2_seed1"][key] == first["tiny_NT2_seed1"][key]
    # the caller's process keeps its environment: numba refuses a thread count changed after
    # its pool started, which broke the next parallel kernel compiled in this process
    assert {k: os.environ.get(k) for k in threads} == threads


def test_interrupted_run_resumes_from_its_checkpoint(tmp_path):
    runs = tmp_path / "runs"
    grid = {**TINY, "grid": {"n_memory": [2], "seed": [0]}}
    sweep.run_sweep(grid, runs, workers=1, progress=False)
    run = runs / "tiny_NT2_seed0"
    ref = (run / "episodes.csv").read_text().splitlines()
    # simulate an interruption after episode 2: no final model, checkpoints up to 2
    (run / "model.zip").unlink()
    (run / "summary.json").unlink()
    for p in (run / "checkpoints").glob("episode_00003*"):
        p.unlink()
    rows = sweep.run_sweep(grid, runs, workers=1, progress=False)
    assert rows[0]["status"] == "ran"
    new = (run / "episodes.csv").read_text().splitlines()
    assert len(new) == len(ref) == 4

    def strip(line):  # wall_s differs
        return line.rsplit(",", 1)[0]

    assert [strip(x) for x in new] == [strip(x) for x in ref]


def test_a_failing_run_is_reported_and_the_others_complete(tmp_path, capsys):
    grid = {
        "name": "bad",
        "base": {"smoke": True, "reward": "R1"},
        "grid": {"case": ["IV", "V"]},
        "run_name": "bad_{case}",
    }
    rows = _by_run(sweep.run_sweep(grid, tmp_path, workers=1, progress=False))
    assert rows["bad_IV"]["status"] == "ran"
    assert rows["bad_V"]["status"] == "failed"
    assert "case='V' is not allowed" in rows["bad_V"]["error"]
    assert "FAILED bad_V" in capsys.readouterr().err
    code = sweep.main(sweep.Args(grid=json.dumps(grid), runs_dir=str(tmp_path), progress=False))
    assert code == 1


def test_dry_run_lists_without_running(tmp_path, capsys):
    rows = sweep.run_sweep(TINY, tmp_path, dry_run=True, progress=False)
    assert [r["status"] for r in rows] == ["pending", "pending"]
    assert "to run" in capsys.readouterr().out
    assert not any(Path(tmp_path).iterdir())


def test_bad_runner_options():
    with pytest.raises(ValueError, match="workers=-1"):
        sweep.run_sweep(TINY, "runs", workers=-1)
    with pytest.raises(ValueError, match="not both"):
        sweep.run_sweep(TINY, "runs", ray_address="auto", ray_local=True)


def test_ray_local_sweep(tmp_path):
    pytest.importorskip("ray")
    runs = tmp_path / "runs"
    grid = {**TINY, "grid": {"n_memory": [2], "seed": [1]}}
    rows = sweep.run_sweep(grid, runs, workers=1, ray_local=True, progress=False)
    assert [r["status"] for r in rows] == ["ran"]
    assert RUN_FILES <= {p.name for p in (runs / rows[0]["run"]).iterdir()}
    # the same seed run in this process gives the same curve
    local = sweep.run_sweep(grid, tmp_path / "local", workers=1, progress=False)
    for key in ("return_first", "return_last", "gain_last"):
        assert rows[0][key] == local[0][key]
    # complete runs are skipped before Ray is even started
    again = sweep.run_sweep(grid, runs, workers=1, ray_local=True, progress=False)
    assert [r["status"] for r in again] == ["skipped"]


def test_fig20_sweep_smoke(tmp_path):
    from microrobot_experiments.figures import fig20_tau0_sweep as fig

    args = fig.Args(
        smoke=True,
        workers=1,
        runs_dir=str(tmp_path / "runs"),
        out_dir=str(tmp_path / "res"),
        fig_dir=str(tmp_path / "fig"),
        n_tests=3,
        progress=False,
    )
    settings = fig.main(args)
    assert len(settings) == 1 and settings[0]["tau0"] == 6.7 and settings[0]["n_memory"] == 4
    assert settings[0]["delta_A_deg"] == pytest.approx(17.23, abs=0.01)  # case IV
    cfg = json.loads(
        (tmp_path / "runs" / "fig20smoke_tau06.7_NT4_seed0" / "config.json").read_text()
    )
    assert cfg["args"]["epsilon_decay"] == 0.992 and cfg["args"]["target_update_episodes"] == 15
    gaits = [(g["v"], g["kappa"], g["tau"]) for g in cfg["env_config"]["gaits"]]
    assert gaits == [(2.1, 5.5, pytest.approx(7.7)), (1.9, 7.5, pytest.approx(5.7))]
    assert (tmp_path / "fig" / "fig20smoke_tau0_sweep.png").is_file()


# ---- tasks only from the registry; workers die with the sweep (issue 20) -----------------------
def test_grid_tasks_come_only_from_the_registry(monkeypatch):
    import os

    calls = []
    monkeypatch.setattr(os, "system", lambda *a: calls.append(a) or 0)
    for spec in ("os:system", "subprocess:Popen", "microrobot_experiments.sweeps.tasks:TrainTask2"):
        with pytest.raises(
            ValueError, match="registered tasks: 'train', 'fig20_tau0_train', 'fig17_inference'"
        ):
            sweep.parse_grid({"name": "x", "task": spec, "grid": {"seed": [0]}})
    assert calls == []  # nothing named by a grid was called
    from microrobot_experiments.figures.fig17_21_inference import InferenceTask
    from microrobot_experiments.figures.fig20_tau0_sweep import Tau0TrainTask

    assert isinstance(sweep.load_task("fig20_tau0_train"), Tau0TrainTask)
    assert isinstance(sweep.load_task("fig17_inference"), InferenceTask)
    assert type(sweep.load_task("train")) is sweep.TrainTask
    # the spelling of earlier grids still names the same registered task
    for spelling in (
        "microrobot_experiments.figures.fig20_tau0_sweep:Tau0TrainTask",
        "microrobot_experiments.fig20_tau0_sweep:Tau0TrainTask",  # before the subpackages
    ):
        assert isinstance(sweep.load_task(spelling), Tau0TrainTask)


def test_sweep_modules_keep_the_public_names():
    from microrobot_experiments.sweeps import backends as sweep_backends
    from microrobot_experiments.sweeps import grid as sweep_grid
    from microrobot_experiments.sweeps import tasks as sweep_tasks

    assert sweep.parse_grid is sweep_grid.parse_grid and sweep.RunSpec is sweep_grid.RunSpec
    assert sweep.TrainTask is sweep_tasks.TrainTask and sweep.execute is sweep_backends.execute
    for name in (
        "Sweep",
        "Task",
        "TASKS",
        "load_task",
        "summarise_training",
        "run_sweep",
        "FigureSweepArgs",
        "Args",
        "main",
        "cli_main",
        "GRID_KEYS",
        "NAME_RE",
        "REPO",
    ):
        assert hasattr(sweep, name), name


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has exited
    except FileNotFoundError:
        return False


def _children(pid):
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads /proc")
@pytest.mark.parametrize("how", ["kernel", "watchdog"])
def test_die_with_parent_ends_an_orphan(tmp_path, how):
    import os
    import signal
    import subprocess
    import sys
    import time

    repo = Path(__file__).resolve().parents[1]
    child = (
        "import os, time\n"
        "from microrobot_experiments.sweeps import backends as b\n"
        + ("b._set_pdeathsig = lambda signum: False\n" if how == "watchdog" else "")
        + "b.die_with_parent(os.getppid(), poll_s=0.1, grace_s=0.5)\n"
        "print(os.getpid(), flush=True)\n"
        "time.sleep(60)\n"
    )
    parent = (
        "import subprocess, sys, time\n"
        f"p = subprocess.Popen([sys.executable, '-c', {child!r}], stdout=sys.stdout)\n"
        "time.sleep(60)\n"
    )
    env = dict(os.environ, PYTHONPATH=str(repo))
    mid = subprocess.Popen(
        [sys.executable, "-c", parent], env=env, stdout=subprocess.PIPE, text=True
    )
    orphan = int(mid.stdout.readline())
    assert _alive(orphan)
    os.kill(mid.pid, signal.SIGKILL)
    mid.wait()
    t0 = time.monotonic()
    while _alive(orphan) and time.monotonic() - t0 < 10:
        time.sleep(0.05)
    assert not _alive(orphan), "the orphan outlived its parent"


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads /proc")
def test_sigkilled_sweep_leaves_no_worker_training_and_reruns_cleanly(tmp_path):
    import os
    import subprocess
    import sys
    import time

    repo = Path(__file__).resolve().parents[1]
    runs = tmp_path / "runs"
    grid = {
        "name": "orph",
        "base": {"t_life": 2.0, "episodes": 400, "checkpoint_every": 20},
        "grid": {"seed": [0, 1, 2, 3]},
        "run_name": "orph_seed{seed}",
    }
    env = dict(os.environ, NUMBA_NUM_THREADS="1", PYTHONPATH=str(repo))
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "microrobot_experiments.sweeps.sweep",
            "--grid",
            json.dumps(grid),
            "--runs-dir",
            str(runs),
            "--workers",
            "2",
            "--no-progress",
        ],
        env=env,
        cwd=repo,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    t0 = time.monotonic()
    while time.monotonic() - t0 < 180 and proc.poll() is None:
        if len(list(runs.glob("orph_seed*/episodes.csv"))) >= 2:  # both workers are training
            break
        time.sleep(0.05)
    time.sleep(1.0)
    started = sorted(p.parent.name for p in runs.glob("orph_seed*/episodes.csv"))
    assert len(started) == 2, proc.communicate()
    children = _children(proc.pid)  # the pool's workers (and multiprocessing's helper)
    assert len(children) >= 2
    proc.kill()  # SIGKILL: no cleanup of its own
    proc.wait()
    t0 = time.monotonic()
    while any(_alive(p) for p in children) and time.monotonic() - t0 < 45:
        time.sleep(0.1)
    assert not any(_alive(p) for p in children), "pool workers outlived the sweep"
    # the queued runs were never started by an orphan
    assert sorted(p.name for p in runs.iterdir()) == started
    rows = {r["run"]: r for r in sweep.run_sweep(grid, runs, workers=1, progress=False)}
    assert {r["status"] for r in rows.values()} == {"ran"}
    for name in started:  # the interrupted runs resumed from their checkpoints, rows complete
        episodes = [int(r["episode"]) for r in read_csv(runs / name / "episodes.csv")]
        assert episodes == list(range(1, 401))


def test_map_local_keeps_the_order_and_raises_the_workers_errors():
    import math

    from microrobot_experiments.sweeps.backends import map_local

    assert map_local(math.factorial, [3, 5, 4], 2) == [6, 120, 24]
    assert map_local(math.factorial, [3], 2) == [6]  # one item: in this process
    with pytest.raises(ValueError, match="factorial"):
        map_local(math.factorial, [3, -1], 2)
