"""Gait-table writer (sdpd.gait_table): round trip, provenance, atomic output, validation."""

import json
import math

import pytest

from sdpd.gait_table import FORMAT, GaitRow, GaitTable, read_gait_table, write_gait_table


def _table():
    rows = [
        GaitRow(1.2, 0.02, 0.1, 0.05, 1e-3, 2e-3, 3e-3, n_beats=4, t_start=10, t_end=40),
        GaitRow(0.6, 0.01, 0.2, -0.05, 1e-3, math.nan, 3e-3, extra={"fit_kappa": 0.19}),
    ]
    return GaitTable(rows, environment="bulk", meta={"preset": "tiny", "resolution": {"d0": 30}})


def test_round_trip_and_provenance(tmp_path):
    path = write_gait_table(tmp_path / "g.json", _table())
    d = json.loads(path.read_text())
    assert d["format"] == FORMAT and d["preset"] == "tiny"
    assert d["commit"] and d["created"] and "length" in d["units"]
    assert [r["omega"] for r in d["rows"]] == [0.6, 1.2]  # sorted by frequency
    assert d["rows"][0]["kappa_err"] is None  # nan -> null
    back = read_gait_table(path)
    assert back.environment == "bulk" and back.meta["resolution"] == {"d0": 30}
    r = {row.omega: row for row in back.rows}
    assert r[1.2].tau == 0.05 and r[0.6].extra == {"fit_kappa": 0.19}
    assert math.isnan(r[0.6].kappa_err)
    csv = (tmp_path / "g.csv").read_text().splitlines()
    assert csv[0].startswith("omega,v,v_err") and len(csv) == 3


def test_atomic_write_leaves_no_temp_files(tmp_path):
    write_gait_table(tmp_path / "g.json", _table())
    write_gait_table(tmp_path / "g.json", _table())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.csv", "g.json"]


def test_bad_rows_rejected(tmp_path):
    with pytest.raises(ValueError, match="speed must be > 0"):
        GaitRow(1.0, 0.0, 0.1, 0.0, 0, 0, 0)
    with pytest.raises(ValueError, match="curvature must be >= 0"):
        GaitRow(1.0, 0.1, -0.1, 0.0, 0, 0, 0)
    with pytest.raises(ValueError, match="no rows"):
        write_gait_table(tmp_path / "x.json", GaitTable([]))
    with pytest.raises(ValueError, match="environment"):
        GaitTable([], environment="pipe")
    (tmp_path / "bad.json").write_text('{"format": "other"}')
    with pytest.raises(ValueError, match="format"):
        read_gait_table(tmp_path / "bad.json")
