"""Packaging: the extras hold what their features import."""

from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def extra(name):
    return {
        r.split(">")[0].split("=")[0].split("[")[0].strip()
        for r in PYPROJECT["project"]["optional-dependencies"][name]
    }


def test_train_extra_holds_what_sb3_progress_bar_needs():
    # stable_baselines3.common.callbacks.ProgressBarCallback imports tqdm.rich
    assert {"torch", "stable-baselines3", "tensorboard", "tqdm", "rich"} <= extra("train")


def test_all_holds_the_video_extra():
    (everything,) = PYPROJECT["project"]["optional-dependencies"]["all"]
    assert "video" in everything.split("[")[1].rstrip("]").split(",")


def test_ddqn_zoo_file_is_shipped_and_is_the_paper_protocol():
    """The package's RL Zoo file of ``ddqn`` (package data, microrobot-zoo's default) builds the
    DoubleDQN of ``paper_protocol`` (Table III)."""
    import importlib.resources

    yaml = pytest.importorskip("yaml")
    pytest.importorskip("torch")
    import gymnasium as gym
    from torch import nn

    import microrobot_env  # noqa: F401
    from microrobot_env.agents import DoubleDQN, paper_protocol
    from microrobot_experiments.training.zoo import HYPERPARAMS, zoo_argv

    assert (
        "hyperparams/*.yml"
        in PYPROJECT["tool"]["setuptools"]["package-data"]["microrobot_experiments"]
    )
    shipped = importlib.resources.files("microrobot_experiments") / "hyperparams" / "ddqn.yml"
    assert shipped.is_file() and HYPERPARAMS / "ddqn.yml" == Path(str(shipped))
    entry = yaml.safe_load(shipped.read_text())["MicroRobotChemotaxis-v0"]
    env = gym.make("MicroRobotChemotaxis-v0", **entry.pop("env_kwargs"))
    for key in ("n_timesteps", "policy"):
        entry.pop(key)
    entry["policy_kwargs"] = eval(entry["policy_kwargs"], {"nn": nn})  # as the zoo reads it
    zoo = DoubleDQN("MlpPolicy", env, seed=0, device="cpu", **entry)
    paper = DoubleDQN(env=env, seed=0, device="cpu", **paper_protocol())
    for name in (
        "loss",
        "target_update_episodes",
        "init",
        "gamma",
        "batch_size",
        "buffer_size",
        "sample_without_replacement",
        "timeout_as_terminal",
        "policy_kwargs",
    ):
        assert getattr(zoo, name) == getattr(paper, name), name
    assert vars(zoo.lr_schedule_steps) == vars(paper.lr_schedule_steps)
    assert vars(zoo.epsilon_schedule) == vars(paper.epsilon_schedule)
    for p, q in zip(zoo.policy.parameters(), paper.policy.parameters(), strict=True):
        assert (p == q).all()  # the same Keras start from the same seed
    argv = zoo_argv("train", ["--algo", "ddqn"])
    assert argv[argv.index("--conf-file") + 1] == str(HYPERPARAMS / "ddqn.yml")
    assert zoo_argv("train", ["--algo", "a2c", "--conf-file", "x.yml"]).count("--conf-file") == 1
    assert zoo_argv("enjoy", ["--algo", "ddqn"])[-2:] == ["--folder", "logs"]


def test_the_version_is_pyprojects_as_installed_and_citation_repeats_it():
    import importlib.metadata
    import re

    import microrobot_env

    version = PYPROJECT["project"]["version"]
    assert re.fullmatch(r"\d+\.\d+\.\d+", version)
    assert microrobot_env.__version__ == importlib.metadata.version("microrobot-chemotaxis")
    cff = (ROOT / "CITATION.cff").read_text()
    assert re.search(r"^version: (\S+)$", cff, re.M).group(1) == version
    assert f"## [{version}]" in (ROOT / "CHANGELOG.md").read_text()
    assert PYPROJECT["project"]["license"] == "MIT"  # an SPDX expression, not a table
    assert not any(c.startswith("License ::") for c in PYPROJECT["project"]["classifiers"])
