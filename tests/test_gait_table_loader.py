"""Loading SDPD gait tables into the environment (microrobot_env.gait_table)."""

import json
import math

import numpy as np
import pytest

from microrobot_env.gait_table import (
    Scale,
    gaits_from_table,
    load_gait_table,
    shipped_table_path,
)

ROWS = [
    {"omega": 0.6, "v": 0.010, "kappa": 0.30, "tau": -0.05},
    {"omega": 0.8, "v": 0.015, "kappa": 0.25, "tau": 0.00},
    {"omega": 1.2, "v": 0.030, "kappa": 0.20, "tau": 0.08},
]


@pytest.fixture
def table_path(tmp_path):
    p = tmp_path / "t.json"
    p.write_text(
        json.dumps(
            {
                "format": "microrobot-gait-table/1",
                "environment": "bulk",
                "preset": "test",
                "rows": ROWS,
            }
        )
    )
    return p


def test_match_scale_gives_table_ii_means_and_keeps_shape(table_path):
    g = gaits_from_table(table_path, omegas=(0.6, 1.2))
    assert np.mean([x[1] for x in g]) == pytest.approx(6.5)
    assert np.mean([x[0] for x in g]) == pytest.approx(2.0)
    for (_v, k, t), row in zip(g, (ROWS[0], ROWS[2]), strict=True):
        assert t / k == pytest.approx(row["tau"] / row["kappa"])  # helix shape is scale-free
    # Ratios between the rows are the measured ones.
    assert g[1][0] / g[0][0] == pytest.approx(3.0)
    assert g[1][1] / g[0][1] == pytest.approx(0.2 / 0.3)


def test_explicit_and_physical_scales(table_path):
    s = Scale(length=0.05, time=0.01)
    (v, k, t), _ = gaits_from_table(table_path, omegas=(0.6, 0.8), scale=s)
    assert (v, k, t) == pytest.approx((0.010 * 0.05 / 0.01, 0.30 / 0.05, -0.05 / 0.05))
    p = Scale.physical(length_um=5.0, beat_hz=20.0)
    assert p.length == pytest.approx(0.05)  # 5 um in units of 100 um
    assert p.time == pytest.approx(1 / (40 * math.pi))
    assert p.convert(1.0, 1.0, 1.0) == pytest.approx((0.05 / p.time, 20.0, 20.0))


def test_as_gait_and_errors(table_path):
    gaits = gaits_from_table(table_path, omegas=(0.6, 0.8, 1.2), as_gait=True)
    assert len(gaits) == 3 and gaits[2].tau > 0
    with pytest.raises(ValueError, match="omega=1.0 is not in the gait table"):
        gaits_from_table(table_path, omegas=(0.6, 1.0))
    with pytest.raises(ValueError, match="at least two"):
        gaits_from_table(table_path, omegas=(0.6,))
    with pytest.raises(ValueError, match="scale="):
        gaits_from_table(table_path, scale="inches")
    with pytest.raises(ValueError, match="does not exist"):
        load_gait_table(table_path.parent / "missing.json")


@pytest.mark.parametrize("env", ["bulk", "wall"])
def test_shipped_tables_drive_the_env(env):
    table = load_gait_table(shipped_table_path(env))  # both tables ship with the package
    assert table.meta["commit"] and table.meta["preset"]
    assert len(table.rows) >= 2
    import gymnasium as gym

    import microrobot_env  # noqa: F401  (registers the env)

    gaits = gaits_from_table(table, omegas=table.omegas[:1] + table.omegas[-1:])
    env = gym.make("MicroRobotChemotaxis-v0", gaits=gaits)
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step(0)
    assert np.all(np.isfinite(obs))
    env.close()


# ---- malformed files: ValueError naming the file and the row ------------------------------------
def _write(tmp_path, payload, raw=None):
    p = tmp_path / "bad_table.json"
    p.write_text(raw if raw is not None else json.dumps(payload))
    return p


def _table(**row_changes):
    rows = [dict(r) for r in ROWS]
    rows[1].update(row_changes)
    return {"format": "microrobot-gait-table/1", "environment": "bulk", "rows": rows}


@pytest.mark.parametrize(
    "payload, raw, match",
    [
        (
            None,
            '{"format": "microrobot-gait-table/1", "rows": [{"omega": 0.6, "v"',
            "not valid JSON",
        ),
        ([ROWS], None, "expected a JSON object, got list"),
        ({"format": "microrobot-gait-table/1", "rows": {"omega": 1}}, None, "has no rows"),
        (
            {"format": "microrobot-gait-table/1", "rows": ROWS, "environment": 3},
            None,
            "environment=3",
        ),
        (_table(v=-0.015), None, r"row 1 has v=-0.015: must be a finite number > 0"),
        (_table(v=0), None, r"row 1 has v=0: must be a finite number > 0"),
        (_table(kappa=-0.25), None, r"row 1 has kappa=-0.25: must be a finite number >= 0"),
        (_table(v=True), None, r"row 1 has v=True"),
        (_table(tau=False), None, r"row 1 has tau=False"),
        (_table(omega=None), None, r"row 1 has omega=None"),
        (_table(kappa=float("nan")), None, r"row 1 has kappa=nan"),
        (_table(v=float("inf")), None, r"row 1 has v=inf"),
        (_table(v=10**400), None, r"row 1 has v=1000"),
        (_table(omega=0.6), None, r"row 1 repeats omega=0.6 of row 0"),
        (_table(omega=1.2 + 1e-12), None, r"row 2 repeats omega=1.2 of row 1"),
        (
            {"format": "microrobot-gait-table/1", "rows": [*ROWS, [0.9, 1, 1, 0]]},
            None,
            r"row 3 must be an object",
        ),
    ],
)
def test_malformed_table_is_refused_naming_file_and_row(tmp_path, payload, raw, match):
    path = _write(tmp_path, payload, raw)
    with pytest.raises(ValueError, match=match) as err:
        load_gait_table(path)
    assert str(path) in str(err.value)


def test_negative_speed_never_reaches_the_match_scale(tmp_path):
    # Before validation, a negative v made Scale.match rescale the other row to v = 84.
    path = _write(tmp_path, _table(v=-0.0095))
    with pytest.raises(ValueError, match="row 1 has v=-0.0095"):
        gaits_from_table(path, omegas=(0.6, 0.8))


# ---- fuzz: every outcome is a valid table or a ValueError naming the file -----------------------
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**3), max_value=10**3),
    st.integers(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-2.0, max_value=2.0),
    st.text(max_size=4),
)
_json = st.recursive(
    _scalars,
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=3), inner, max_size=3)
    ),
    max_leaves=8,
)


def _mostly(good, bad, n_good=6):
    """``good`` in ``n_good`` of ``n_good + 1`` draws, else ``bad``."""
    return st.integers(0, n_good).flatmap(lambda k: good if k < n_good else bad)


_good = st.floats(min_value=0.001, max_value=2.0)
_bad = st.one_of(
    st.floats(min_value=-1.0, max_value=0.0),
    st.sampled_from([0, 0.0, -0.0, True, False, float("nan"), float("inf"), 10**400]),
    _json,
)
_number = _mostly(_good, _bad)  # mostly valid values, so that tables also load
_valid_row = st.fixed_dictionaries(
    {
        "omega": st.sampled_from([0.2, 0.6, 0.8, 1.2, 1.6]),
        "v": _number,
        "kappa": _number,
        "tau": st.one_of(st.floats(-2.0, 2.0), _number),
    },
    optional={"v_err": _number, "note": st.text(max_size=3)},
)
_row = _mostly(
    _valid_row,
    st.fixed_dictionaries({"omega": _number, "v": _number, "kappa": _number, "tau": _number})
    | _json,
)
_valid_table = st.fixed_dictionaries(
    {
        "format": st.just("microrobot-gait-table/1"),
        "rows": _mostly(st.lists(_row, min_size=1, max_size=5), _json),
    },
    optional={
        "environment": _mostly(st.sampled_from(["bulk", "wall"]), _json),
        "preset": _json,
    },
)
_table_st = _mostly(
    _valid_table,
    st.fixed_dictionaries({"format": _json, "rows": st.lists(_row, max_size=3)}) | _json,
    n_good=3,
)


@settings(
    max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(table=_table_st, cut=_mostly(st.none(), st.integers(min_value=0, max_value=400), n_good=3))
def test_fuzzed_tables_load_or_raise_a_value_error_naming_the_file(tmp_path, table, cut):
    text = json.dumps(table)
    if cut is not None:
        text = text[:cut]
    path = tmp_path / "fuzz.json"
    path.write_text(text)
    try:
        t = load_gait_table(path)
    except ValueError as err:
        assert str(path) in str(err)
        return
    assert t.rows and t.path == str(path) and isinstance(t.environment, str)
    omegas = t.omegas
    assert list(omegas) == sorted(omegas) and len(set(omegas)) == len(omegas)
    for r in t.rows:
        for k in ("omega", "v", "kappa", "tau"):
            assert type(r[k]) in (int, float) and math.isfinite(r[k])
        assert r["v"] > 0 and r["kappa"] >= 0
