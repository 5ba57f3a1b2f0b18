"""RL Zoo: `rl_zoo3 train --conf-file microrobot_experiments/hyperparams/<algo>.yml` reads the
files, and `microrobot-zoo` trains and replays the package's DoubleDQN (`ddqn`)."""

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
    conf = ROOT / "microrobot_experiments" / "hyperparams" / f"{algo}.yml"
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


@pytest.mark.slow
def test_microrobot_zoo_trains_ddqn_and_enjoy_replays_it(tmp_path):
    """``microrobot-zoo train --algo ddqn`` reads the package's ddqn.yml by default, trains the
    package's DoubleDQN and saves it; ``enjoy`` loads and replays it."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1"}
    zoo = [sys.executable, "-m", "microrobot_experiments.training.zoo"]
    common = ["--algo", "ddqn", "--env", "MicroRobotChemotaxis-v0", "--device", "cpu"]
    out = subprocess.run(
        [*zoo, "train", *common, "-n", "3000", "--eval-freq", "-1", "--seed", "0"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    run = tmp_path / "logs" / "ddqn" / "MicroRobotChemotaxis-v0_1"
    conf = ROOT / "microrobot_experiments" / "hyperparams" / "ddqn.yml"
    with open(run / "MicroRobotChemotaxis-v0" / "config.yml") as f:
        used = dict(yaml.load(f, Loader=yaml.UnsafeLoader))
    assert used == yaml.safe_load(conf.read_text())["MicroRobotChemotaxis-v0"]
    from microrobot_env.agents import DoubleDQN

    model = DoubleDQN.load(run / "MicroRobotChemotaxis-v0.zip", device="cpu")
    assert model.n_episodes >= 3 and model.init == "keras"  # 3000 steps: whole 948-step episodes
    out = subprocess.run(
        [*zoo, "enjoy", *common, "--no-render", "-n", "948"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert "Episode Length 948" in out.stdout
