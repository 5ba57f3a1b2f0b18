"""The full-reproduction command at smoke size: it runs its steps, writes the claims table, and a
second call skips what is done."""

from __future__ import annotations

import json

import pytest

from microrobot_experiments.core import stats
from microrobot_experiments.figures import reproduce


def test_paired_summary_counts_ties_apart():
    drl = [[1.0, 2.0, 3.0, 4.0], [0.0, 0.0, 1.0, 1.0]]
    ref = [[1.0, 1.0, 3.0, 5.0], [1.0, 0.0, 1.0, 1.0]]
    s = stats.paired_summary(drl, ref)
    # differences: [0, 1, 0, -1] and [-1, 0, 0, 0]
    assert (s["frac_better"], s["frac_identical"], s["frac_worse"]) == (1 / 8, 5 / 8, 2 / 8)
    assert s["frac_seeds_positive"] == 0.0 and s["frac_seeds_at_or_above"] == 0.5
    assert s["mean_diff"] == pytest.approx(-1 / 8)


def test_reproduce_smoke_runs_skips_and_refuses_unknown_steps(tmp_path, capsys):
    args = reproduce.Args(only=("fig10", "claims"), out=str(tmp_path / "rep"), smoke=True)
    times = reproduce.main(args)
    assert set(times) == {"fig10_steering", "claims"}
    rows = json.loads((tmp_path / "rep" / "claims.json").read_text())["rows"]
    assert [(r["case"], r["n_memory"], r["reward"], r["init"]) for r in rows] == [
        ("IV", 2, "R2", "keras"),
        ("IV", 2, "R2", "torch"),
    ]
    assert all(r["n_tests"] == 3 and r["seeds"] == 1 for r in rows)
    assert all(
        r["frac_better"] + r["frac_identical"] + r["frac_worse"] == pytest.approx(1.0) for r in rows
    )
    runs = sorted(p.name for p in (tmp_path / "rep" / "runs").iterdir() if p.is_dir())
    assert runs == ["caseIV_NT2_R2_inittorch_seed0", "caseIV_NT2_R2_seed0"]
    # the missing runs were trained first, on the sweep runner, into the same folders
    trained = json.loads((tmp_path / "rep" / "runs" / "claims_train_sweep.json").read_text())
    assert sorted(r["run"] for r in trained["rows"]) == runs
    assert {r["status"] for r in trained["rows"]} == {"ran"}
    capsys.readouterr()
    again = reproduce.main(args)  # everything is marked done: nothing recomputed
    captured = capsys.readouterr()
    assert "fig10_steering: done before" in captured.out + captured.err
    assert again == times
    with pytest.raises(ValueError, match=r"only='fig99' is not allowed"):
        reproduce.main(reproduce.Args(only=("fig99",), out=str(tmp_path / "x"), smoke=True))
