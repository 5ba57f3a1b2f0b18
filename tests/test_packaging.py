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
