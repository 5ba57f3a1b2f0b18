"""Files a command reads back: a damaged one ends in one line naming the file and what to do, and
a non-finite number where a result must be defined is refused naming the file and the key."""

from __future__ import annotations

import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from cli_asserts import one_line

from microrobot_env import io as mrio
from microrobot_env.agents import DoubleDQN
from microrobot_experiments.core import stats
from microrobot_experiments.figures import fig11_tests, plotting, runs
from microrobot_experiments.training import test_model, train


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("runs")
    args = train.Args(runs_dir=str(root), case="II", n_memory=2, smoke=True, progress=False)
    return train.main(args)


@pytest.fixture
def copy(run, tmp_path) -> Path:
    return Path(shutil.copytree(run, tmp_path / "run"))


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _garble(path: Path) -> None:
    """Overwrite the middle of the file (the compressed weights) with other bytes."""
    blob = bytearray(path.read_bytes())
    mid = len(blob) // 2
    blob[mid : mid + 64] = bytes(range(64))
    path.write_bytes(bytes(blob))


def _no_data(path: Path) -> None:
    with zipfile.ZipFile(path) as z:
        entries = {n: z.read(n) for n in z.namelist() if n != "data"}
    with zipfile.ZipFile(path, "w") as z:
        for name, blob in entries.items():
            z.writestr(name, blob)


@pytest.mark.parametrize("damage", [_truncate, _garble, _no_data])
def test_a_damaged_model_zip_is_one_line_naming_it(copy, capsys, damage):
    zpath = copy / "model.zip"
    damage(zpath)
    code = test_model.cli_main(["--run", str(copy), "--n-tests", "2"])
    one_line(capsys, code, str(zpath), "damaged or truncated", "copy it again or train")
    with pytest.raises(ValueError, match="is not a readable model file"):
        DoubleDQN.load(zpath)


@pytest.mark.parametrize(
    ("text", "why"),
    [('{"args": {"case": "II",', "not valid JSON"), ('{"args": {}}', "it has no ['env_kwargs']")],
)
def test_a_damaged_config_json_is_one_line_naming_it(copy, capsys, text, why):
    (copy / "config.json").write_text(text)
    code = test_model.cli_main(["--run", str(copy), "--n-tests", "2"])
    one_line(capsys, code, str(copy / "config.json"), why, "train the run again")


def test_a_cut_episodes_csv_is_refused_naming_file_and_line(copy):
    path = copy / "episodes.csv"
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:-1] + [lines[-1][:7]]) + "\n")
    with pytest.raises(ValueError, match=rf"{path} is damaged \(line {len(lines)} has not"):
        stats.learning_summary(copy)
    path.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ValueError, match=rf"{path} is damaged \(not a CSV table"):
        stats.learning_summary(copy)


def _fig11_outputs(out: Path, gains: dict[str, list]) -> None:
    name = "caseII_NT2_R1_seed0"
    mrio.atomic_write_text(out / "gains.json", json.dumps({"gains": {name: gains}}))
    rows = [
        {"case": "II", "n_memory": 2, "reward": "R1", "seed": 0, "strategy": s}
        | {"mean": 1.0, "sem": float("nan"), "median": 1.0, "frac_positive": 0.5}
        for s in gains
    ]
    mrio.write_csv(out / "tests.csv", rows)


def _fig11(out: Path) -> int:
    argv = ["--out", str(out), "--plot-only", "--cases", "II", "--n-memories", "2"]
    return fig11_tests.cli.run(fig11_tests.main, fig11_tests.Args, argv)


def test_fig11_plot_only_draws_finite_gains_and_refuses_nan_and_inf(tmp_path, capsys):
    good = {"drl": [1.0, 2.0], "shortsighted": [0.5, 0.1], "alternating": [0.0, -0.1]}
    _fig11_outputs(tmp_path, good)
    assert _fig11(tmp_path) == 0 and (tmp_path / "fig11.png").is_file()
    capsys.readouterr()
    for bad in (float("nan"), float("inf")):
        gains = {**good, "drl": [1.0, bad]}
        _fig11_outputs(tmp_path, gains)
        code = _fig11(tmp_path)
        one_line(capsys, code, "gains.json", "gains['caseII_NT2_R1_seed0']['drl']", "index 1")
    # the writer's own spelling of non-finite numbers (null, "inf") is refused the same way
    mrio.write_json(tmp_path / "gains.json", {"gains": {"r": {"drl": [float("nan"), np.inf]}}})
    with pytest.raises(ValueError, match=r"gains\['r'\]\['drl'\] holds 2 value"):
        runs.read_gains(tmp_path / "gains.json")
    _fig11_outputs(tmp_path, good)
    (tmp_path / "gains.json").write_text('{"gains": {')
    one_line(capsys, _fig11(tmp_path), str(tmp_path / "gains.json"), "not valid JSON")


def test_tests_csv_refuses_a_non_finite_mean_but_not_an_undefined_sem(tmp_path):
    good = {"drl": [1.0], "shortsighted": [0.5]}
    _fig11_outputs(tmp_path, good)
    assert len(runs.read_tests(tmp_path)) == 2  # sem NaN (one test) is allowed
    rows = mrio.read_csv(tmp_path / "tests.csv")
    rows[1]["mean"] = "inf"
    mrio.write_csv(tmp_path / "tests.csv", rows)
    with pytest.raises(ValueError, match=r"tests.csv: column 'mean' holds 1 value.*'inf' at"):
        runs.read_tests(tmp_path)


def test_curves_and_recorded_gains_refuse_non_finite_values(tmp_path):
    rows = [
        {"case": "II", "n_memory": 2, "seed": 0, "episode": i, "episode_return": r}
        for i, r in enumerate([1.0, float("nan")])
    ]
    mrio.write_csv(tmp_path / "curves.csv", rows)
    with pytest.raises(ValueError, match=r"curves.csv: column 'episode_return'.*'nan' at index 1"):
        plotting.plot_curves(tmp_path, ("II",), (2,), 1, "t", "c.png")
    mrio.write_npz(tmp_path / "p_drl.npz", {"gains": np.array([0.0, np.inf])})
    with pytest.raises(ValueError, match=r"p_drl.npz: gains holds 1 value"):
        plotting.load_recorded(tmp_path, "p")


RESULTS = Path(__file__).resolve().parents[1] / "results"


@pytest.mark.parametrize(
    ("module", "table", "rows_key", "key"),
    [
        ("fig14_15_noise", "fig14_15_noise.json", "rows", "mean"),
        ("fig17_21_inference", "fig17_21_inference.json", "fig21", "I_err"),
        ("fig20_tau0_sweep", "fig20_tau0_sweep.json", "settings", "delta_A_deg"),
    ],
)
def test_plot_only_tables_refuse_non_finite_values_naming_file_and_key(
    tmp_path, capsys, module, table, rows_key, key
):
    from microrobot_experiments.core import cli
    from microrobot_experiments.figures import registry

    mod = registry.module(module)
    saved = json.loads((RESULTS / table).read_text())
    path = tmp_path / table
    for bad in (float("nan"), float("inf")):
        saved[rows_key][1][key] = bad
        mrio.write_json(path, saved)
        code = cli.run(mod.main, mod.Args, ["--plot-only", "--out-dir", str(tmp_path)])
        one_line(capsys, code, str(path), f"{key} of its rows", "index 1")
    del saved[rows_key][1][key]
    mrio.write_json(path, saved)
    code = cli.run(mod.main, mod.Args, ["--plot-only", "--out-dir", str(tmp_path)])
    one_line(capsys, code, str(path), f"it has no [{key!r}]")


def test_fig10_refuses_a_delta_a_table_with_nan_or_text(tmp_path):
    from microrobot_experiments.figures import fig10_steering

    table = tmp_path / "deltaA.csv"
    mrio.write_json(tmp_path / "cases.json", {})
    args = fig10_steering.Args(out=str(tmp_path))
    for body, why in (("1,1,nan\n", "not finite"), ("1,1,x\n", "not a table of numbers")):
        table.write_text("ratio_1,ratio_2,deltaA_deg\n" + body)
        with pytest.raises(ValueError, match=why) as err:
            fig10_steering.plot(args)
        assert str(table) in str(err.value)


def test_sdpd_validate_plots_refuse_a_non_finite_profile_naming_file_and_key(tmp_path):
    from microrobot_experiments.sdpd_jobs import validate as sdpd_validate

    saved = json.loads(
        (RESULTS / "sdpd_validate" / "reverse_poiseuille_d30_melted.json").read_text()
    )
    args = sdpd_validate.Args(out=str(tmp_path), plot_only=True)
    path = tmp_path / "reverse_poiseuille.json"
    mrio.write_json(path, saved)
    sdpd_validate.plot(args)  # the committed profile draws
    assert (tmp_path / "reverse_poiseuille.png").is_file()
    saved["u"][2] = float("nan")
    mrio.write_json(path, saved)
    with pytest.raises(ValueError, match=r"u holds 1 value\(s\) that are not finite .* index 2"):
        sdpd_validate.plot(args)
