"""The env-side experiment scripts run end to end at --smoke size and write their files."""

import json

import numpy as np

from microrobot_experiments.figures import fig10_steering, quickstart, reference_strategies


def test_fig10_smoke(tmp_path):
    png = fig10_steering.main(fig10_steering.Args(out=str(tmp_path), smoke=True))
    assert png.exists() and png.stat().st_size > 10_000
    cases = json.loads((tmp_path / "cases.json").read_text())
    assert abs(cases["IV"]["deltaA_deg"] - 17.23) < 0.02
    grid = np.loadtxt(tmp_path / "deltaA.csv", delimiter=",", skiprows=1)
    assert grid.shape == (21 * 21, 3) and grid[:, 2].min() >= 0 and grid[:, 2].max() <= 180
    # redraw without recomputing
    assert fig10_steering.main(fig10_steering.Args(out=str(tmp_path), plot_only=True)).exists()


def test_reference_strategies_smoke(tmp_path):
    pngs = reference_strategies.main(reference_strategies.Args(out=str(tmp_path), smoke=True))
    assert all(p.exists() for p in pngs) and len(pngs) == 3
    rows = (tmp_path / "summary.csv").read_text().splitlines()
    assert rows[0].startswith("case,n_memory,omega_convention,strategy,n_tests,mean,sem")
    assert len(rows) == 1 + 2 * 2
    data = np.load(tmp_path / "caseI_NT2_midpoint.npz")
    assert np.array_equal(data["shortsighted/gains"], data["shortsighted/gain"][:, -1])


def test_quickstart_smoke(tmp_path, capsys):
    summary = quickstart.main(quickstart.Args(runs_dir=str(tmp_path), smoke=True))
    assert set(summary) == {"drl", "shortsighted", "alternating"}
    assert "final gain on 3 paired starts" in capsys.readouterr().out
    assert (tmp_path / "quickstart_I_NT4_R1" / "model.zip").exists()
