"""RL Zoo hyperparameter files: `rl_zoo3 train --conf-file hyperparams/<algo>.yml` reads them."""

import csv
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

yaml = pytest.importorskip("yaml")
# find_spec, not importorskip: importing rl_zoo3 replaces Gymnasium's TimeLimit in this process
pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("rl_zoo3") is None, reason="rl_zoo3 is not installed"
)

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
@pytest.mark.parametrize(
    "algo, n",
    [("dqn", 2000), ("ppo", 4096), ("a2c", 2048), ("qrdqn", 2000), ("ppo_lstm", 4096)],
)
def test_rl_zoo_train_reads_the_hyperparameter_file(algo, n, tmp_path):
    conf = ROOT / "hyperparams" / f"{algo}.yml"
    want = yaml.safe_load(conf.read_text())["MicroRobotChemotaxis-v0"]
    # `rl_zoo3 train ...` runs rl_zoo3.train.train() with these arguments
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", algo]
    cmd += ["--env", "MicroRobotChemotaxis-v0", "--gym-packages", "microrobot_env"]
    cmd += ["--conf-file", str(conf), "-n", str(n), "--eval-freq", "-1", "--seed", "0"]
    cmd += ["--log-folder", str(tmp_path), "--device", "cpu"]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1"}
    out = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-3000:]
    run = tmp_path / algo / "MicroRobotChemotaxis-v0_1"
    with open(run / "MicroRobotChemotaxis-v0" / "config.yml") as f:
        used = dict(yaml.load(f, Loader=yaml.UnsafeLoader))
    assert used == want  # every entry of the file, and nothing else, reached the zoo
    assert (run / "MicroRobotChemotaxis-v0.zip").stat().st_size > 0
    # the zoo trained on the env of env_kwargs: case IV, N_T = 4 episodes of 948 decisions
    monitors = sorted(run.glob("*.monitor.csv"))
    assert len(monitors) == want.get("n_envs", 1)
    with open(monitors[0]) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    assert all(int(r["l"]) == 948 for r in rows)
    assert len(rows) >= (2 if algo in ("dqn", "qrdqn") else 0)
