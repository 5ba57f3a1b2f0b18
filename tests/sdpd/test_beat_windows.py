"""Steadiness of a swimming run (sdpd.analysis.beat_windows, microrobot-sdpd steady): an exact
helix with a steady beat repeats the same window; a growing beat shows it window by window."""

import math

import numpy as np
import pytest

from microrobot_env import io as mrio
from microrobot_experiments.sdpd_jobs import steady
from sdpd import analysis
from sdpd.swim import SwimResult

OMEGA, V, KAPPA, TAU = 1.2, 0.01, 0.4, -0.1
PERIOD = 2 * math.pi / OMEGA


def _run(beats: int, growth: float = 0.0, m: int = 11, length: float = 10.0):
    """An exact helix (v, kappa, tau) carrying a flagellum along its body x axis that beats
    with the travelling wave A(t) (s / L) sin(omega t - k s), A(t) = 1 + growth t."""
    t = np.arange(beats * 32 + 1) * PERIOD / 32
    com, rot = analysis.synthetic_helix(t, V, KAPPA, TAU)
    s = np.linspace(0.0, length, m)
    amp = (1.0 + growth * t)[:, None] * s[None, :] / length
    body = np.zeros((t.size, m, 3))
    body[:, :, 0] = s
    body[:, :, 1] = amp * np.sin(OMEGA * t[:, None] - 0.9 * s[None, :])
    points = com[:, None, :] + np.einsum("kij,kmj->kmi", rot, body)
    return t, com, rot, points, s / length


def test_a_steady_run_repeats_its_window_and_gives_the_exact_helix():
    t, com, rot, points, frac = _run(9)
    w = analysis.beat_windows(t, com, rot, points, PERIOD, 3)
    assert w["v"].size == 3 and w["amplitude"].shape == (3, frac.size)
    np.testing.assert_allclose(w["v"], V, rtol=1e-9)
    np.testing.assert_allclose(w["kappa"], KAPPA, rtol=1e-9)
    np.testing.assert_allclose(w["tau"], TAU, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(w["amplitude"], np.tile(frac, (3, 1)), atol=1e-9)
    np.testing.assert_allclose(w["t1"] - w["t0"], 3 * PERIOD)


def test_a_growing_beat_grows_window_by_window():
    t, com, rot, points, _ = _run(12, growth=0.01)
    tip = analysis.beat_windows(t, com, rot, points, PERIOD, 3)["amplitude"][:, -1]
    assert np.all(np.diff(tip) > 0)
    # the window's amplitude is the beat's near the window's middle (A is linear in t; the
    # samples end one short of the window's end)
    mid = 1.0 + 0.01 * (np.arange(4) + 0.5) * 3 * PERIOD
    np.testing.assert_allclose(tip, mid, rtol=5e-3)


def test_bad_windows_are_refused():
    t, com, rot, points, _ = _run(2)
    with pytest.raises(ValueError, match="window=0 is not allowed"):
        analysis.beat_windows(t, com, rot, points, PERIOD, 0)
    with pytest.raises(ValueError, match="fewer than window=3"):
        analysis.beat_windows(t, com, rot, points, PERIOD, 3)


def test_the_steady_job_reads_runs_and_writes_its_table(tmp_path, capsys):
    t, com, rot, points, _ = _run(6)
    run = tmp_path / "omega_1.2"
    run.mkdir()
    meta = {"omega": OMEGA, "skip_beats": 1}
    SwimResult(t, com, rot, points, np.full(t.size, np.nan), meta).save(run / "result.npz")
    out = tmp_path / "steady.csv"
    rows = steady.main(steady.Args(runs=[str(run)], window=2, out=str(out)))
    assert [r["beats"] for r in rows] == ["0-2", "2-4", "4-6"]
    assert all(r["v"] == pytest.approx(V, rel=1e-9) for r in rows)
    assert rows[0]["amp_1"] == pytest.approx(1.0, abs=1e-9)
    assert rows[0]["amp_0.5"] == pytest.approx(0.5, abs=1e-9)
    table = mrio.read_csv(out)
    assert tuple(table[0]) == steady.COLUMNS and len(table) == 3
    assert "0.01000" in capsys.readouterr().out
    with pytest.raises(FileNotFoundError, match="has no result.npz"):
        steady.main(steady.Args(runs=[str(run), str(tmp_path / "nothere")]))
    with pytest.raises(ValueError, match="window=0 is not allowed"):
        steady.main(steady.Args(runs=[str(run)], window=0))
    with pytest.raises(ValueError, match="runs=\\[\\] is not allowed"):
        steady.main(steady.Args())
