"""Every training/figure script runs end to end at --smoke size and can redraw from its data.

The scripts share one smoke run folder per session so each tiny training happens once.
"""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from microrobot_env import io as mrio
from microrobot_experiments.core import cli
from microrobot_experiments.figures import (
    fig05_r1_learning,
    fig06_09_case1,
    fig11_tests,
    fig12_13_single,
    fig16_r2_learning,
    fig18_19_r2_tests,
)
from microrobot_experiments.training import train


@pytest.fixture(scope="module")
def smoke_runs(tmp_path_factory):
    return tmp_path_factory.mktemp("smoke_runs")


def _smoke(module, out, runs, **kw):
    args = replace(module.Args(out=str(out), smoke=True), **kw)
    args = cli.smoke(args, **module.SMOKE)
    return replace(args, runs_dir=str(runs))


def test_train_smoke_cli(tmp_path):
    args = cli.parse_args(
        train.Args,
        [
            "--smoke",
            "--runs-dir",
            str(tmp_path),
            "--no-progress",
            "--case",
            "II",
            "--n-memory",
            "2",
            "--test-after",
            "3",
        ],
    )
    run = train.main(args)
    assert run.name == "caseII_NT2_R1_seed0"
    assert len(mrio.read_csv(run / "episodes.csv")) == 3
    assert len(json.loads((run / "test_seed1000.json").read_text())["gains"]["drl"]) == 3


def test_fig05_and_fig16_smoke(tmp_path, smoke_runs):
    args = _smoke(fig05_r1_learning, tmp_path / "f5", smoke_runs, cases=("I", "IV"))
    png = fig05_r1_learning.main(args)
    assert png.exists() and png.stat().st_size > 10_000
    rows = mrio.read_csv(tmp_path / "f5" / "tests.csv")
    assert {r["strategy"] for r in rows} == {"drl", "shortsighted", "alternating"}
    assert len(rows) == 2 * 2 * 3  # cases x N_T x strategies
    png.unlink()
    fig05_r1_learning.main(replace(args, plot_only=True))  # redraw without computing
    assert png.exists()
    png16 = fig16_r2_learning.main(
        _smoke(fig16_r2_learning, tmp_path / "f16", smoke_runs, cases=("IV",), n_memories=(4,))
    )
    assert png16.exists()


def test_fig06_09_smoke(tmp_path, smoke_runs):
    paths = fig06_09_case1.main(
        _smoke(fig06_09_case1, tmp_path / "f6", smoke_runs, n_memories=(2,))
    )
    assert [p.name for p in paths] == ["fig06.png", "fig07.png"]
    assert all(p.exists() for p in paths)


def test_fig11_fig12_13_fig18_19_smoke(tmp_path, smoke_runs):
    p11 = fig11_tests.main(
        _smoke(fig11_tests, tmp_path / "f11", smoke_runs, cases=("IV",), n_memories=(4,))
    )
    assert p11.exists()
    p12 = fig12_13_single.main(_smoke(fig12_13_single, tmp_path / "f12", smoke_runs, cases=("IV",)))
    assert [p.name for p in p12] == ["fig13.png"]
    p18 = fig18_19_r2_tests.main(_smoke(fig18_19_r2_tests, tmp_path / "f18", smoke_runs))
    assert [p.name for p in p18] == ["fig18.png", "fig19.png"]
    summary = json.loads((tmp_path / "f18" / "theta_summary.json").read_text())
    assert summary[0]["n"] == 3


def test_fig14_15_noise_smoke(tmp_path):
    from microrobot_experiments.figures import fig14_15_noise as fig

    args = fig.Args(
        smoke=True,
        workers=1,
        runs_dir=str(tmp_path / "runs"),
        out_dir=str(tmp_path / "out"),
        fig_dir=str(tmp_path / "fig"),
        traj_dir=str(tmp_path / "traj"),
    )
    fig.main(args)
    rows = json.loads((tmp_path / "out" / "fig14_15_noise_smoke.json").read_text())["rows"]
    # one case (IV), one N_T (4), three noises at two levels, DRL and shortsighted
    assert {(r["case"], r["n_memory"]) for r in rows} == {("IV", 4)}
    assert {r["noise"] for r in rows} == {"epsilon", "xi", "sigma"}
    assert (tmp_path / "fig" / "fig15_noise_caseIV_smoke.png").stat().st_size > 0


def test_fig14_15_bars_on_two_workers_equal_the_bars_in_one_process(tmp_path):
    # The (case, N_T) groups are spread over a spawned pool; every bar must come out the same,
    # in the same order, as computed one after the other here.
    from microrobot_experiments.figures import fig14_15_noise as fig

    sizes = dict(fig.SMOKE, cases=("IV", "II"), n_memories=(2,))
    args = fig.Args(
        smoke=True,
        workers=2,
        runs_dir=str(tmp_path / "runs"),
        traj_dir=str(tmp_path / "traj"),
        **sizes,
    )
    pooled, _ = fig.compute(args)
    alone, _ = fig.compute(replace(args, workers=1))
    assert pooled == alone
    assert [(r["case"], r["n_memory"]) for r in pooled][:: len(pooled) // 2] == [
        ("IV", 2),
        ("II", 2),
    ]
