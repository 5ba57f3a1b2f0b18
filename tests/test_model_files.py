"""A model.zip records the environment it was trained in; a model from another setting, a damaged
model file and an older model without the record are each answered before any work."""

from __future__ import annotations

import json
import shutil
import warnings
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from cli_asserts import one_line

import microrobot_env  # noqa: F401  (registers the env)
from microrobot_env.agents import DoubleDQN, UncheckedSettingWarning, model_file
from microrobot_experiments.training import evaluate, test_model, train


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("runs")
    out = {}
    for case, n in (("I", 2), ("II", 2), ("IV", 4)):
        args = train.Args(runs_dir=str(root), case=case, n_memory=n, smoke=True, progress=False)
        out[f"{case}{n}"] = train.main(args)
    return out


def _copy_run(run: Path, dest: Path, model_from: Path | None = None) -> Path:
    shutil.copytree(run, dest)
    if model_from is not None:
        shutil.copy(model_from / "model.zip", dest / "model.zip")
    return dest


def _strip_record(path: Path) -> None:
    """Rewrite ``path`` as a model saved before the record existed."""
    with zipfile.ZipFile(path) as z:
        entries = {name: z.read(name) for name in z.namelist()}
    data = json.loads(entries["data"])
    del data[model_file.RECORD_KEY]
    entries["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(path, "w") as z:
        for name, blob in entries.items():
            z.writestr(name, blob)


def test_the_model_zip_records_its_environment(runs):
    for run in runs.values():
        kw = test_model.run_env_kwargs(run)
        saved = model_file.read_record(run / "model.zip")
        assert saved == model_file.kwargs_record(kw)
        assert saved["observation_shape"] == [2 * kw.get("n_memory", 4)]
    assert model_file.read_record(runs["I2"] / "model.zip")["env_kwargs"]["case"] == "I"


def test_test_refuses_a_model_with_more_inputs_naming_both_settings(runs, tmp_path, capsys):
    run = _copy_run(runs["I2"], tmp_path / "x", model_from=runs["IV4"])
    code = test_model.cli_main(["--run", str(run), "--n-tests", "2"])
    err = one_line(capsys, code, "trained in another setting", "case='I'", "n_memory=4", "(8,)")
    assert "(4,)" in err and not (run / "test_seed1000.json").exists()


def test_test_refuses_a_model_of_another_case_with_the_same_inputs(runs, tmp_path, capsys):
    run = _copy_run(runs["I2"], tmp_path / "x", model_from=runs["II2"])
    code = test_model.cli_main(["--run", str(run), "--n-tests", "2"])
    one_line(capsys, code, "case='II'", "case='I'")


def test_evaluate_refuses_a_foreign_model(runs, tmp_path, capsys):
    run = _copy_run(runs["I2"], tmp_path / "x", model_from=runs["II2"])
    code = evaluate.cli_main(["--model", str(run / "model.zip"), "--n-tests", "2"])
    one_line(capsys, code, "case='II'", "case='I'")


def test_load_with_an_env_of_another_setting_is_refused(runs):
    zpath = runs["IV4"] / "model.zip"
    with pytest.raises(ValueError, match=r"another setting.*n_memory=4.*case='I'"):
        DoubleDQN.load(zpath, env=gym.make("MicroRobotChemotaxis-v0", case="I", n_memory=4))
    with pytest.raises(ValueError, match=r"another setting.*case='II'"):
        DoubleDQN.load(
            runs["II2"] / "model.zip",
            env=gym.make("MicroRobotChemotaxis-v0", case="I", n_memory=2, t_life=2.0),
        )
    kw = test_model.run_env_kwargs(runs["IV4"])
    model = DoubleDQN.load(zpath, env=gym.make("MicroRobotChemotaxis-v0", **kw))
    assert model.env_record == model_file.read_record(zpath)


def test_the_compiled_forward_refuses_an_observation_of_another_length(runs):
    policy = DoubleDQN.load(runs["IV4"] / "model.zip").greedy_policy()
    assert policy.q_values(np.zeros(8)).shape == (2,)
    for obs in (np.zeros(4), np.zeros((3, 4))):
        with pytest.raises(ValueError, match="observation of length 4: this network takes 8"):
            policy.predict(obs)


def test_the_episode_kernels_forward_refuses_an_observation_of_another_length(runs):
    from microrobot_env.agents.greedy import pack_mlp
    from microrobot_env.mlp import greedy_gait, kernel_mlp

    model = DoubleDQN.load(runs["IV4"] / "model.zip")
    net = kernel_mlp(*pack_mlp(model.q_net))
    assert greedy_gait(np.zeros(8), *net) in (0, 1)
    with pytest.raises(ValueError, match="observation of length 4: this network takes 8"):
        greedy_gait(np.zeros(4), *net)


def test_an_older_model_without_the_record_loads_withone_line(runs, tmp_path, capsys):
    run = _copy_run(runs["I2"], tmp_path / "x")
    _strip_record(run / "model.zip")
    assert model_file.read_record(run / "model.zip") is None
    assert test_model.cli_main(["--run", str(run), "--n-tests", "2"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "its setting cannot be checked" in err[0], err
    kw = test_model.run_env_kwargs(run)
    with pytest.warns(UncheckedSettingWarning, match="cannot be checked"):
        DoubleDQN.load(run / "model.zip", env=gym.make("MicroRobotChemotaxis-v0", **kw))
    with warnings.catch_warnings():
        warnings.simplefilter("error", UncheckedSettingWarning)
        DoubleDQN.load(run / "model.zip")  # no env: nothing to check, nothing said
