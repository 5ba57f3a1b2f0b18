"""microrobot-sdpd resolution: Roache's observed order and GCI on exact power laws, the
verdicts where the changes oscillate or drown in the errors, and bad input refused."""

from __future__ import annotations

import math

import pytest

from microrobot_env import io as mrio
from microrobot_experiments.core import cli
from microrobot_experiments.sdpd_jobs import resolution as res
from sdpd.gait_table import GaitRow, GaitTable, write_gait_table

D0S = (12.0, 24.0, 36.0)


def _h(d0: float) -> float:
    return d0 ** (-1.0 / 3.0)


@pytest.mark.parametrize("p", [0.7, 1.0, 2.0, 3.5])
def test_the_observed_order_of_an_exact_power_law_on_uneven_refinements(p):
    """f = a + c h^p at h = d0^(-1/3), d0 = 36, 24, 12 (refinement ratios 1.145 and 1.26):
    the order is p and the extrapolation a, whichever the sign of c."""
    h = tuple(_h(d) for d in sorted(D0S, reverse=True))
    for c in (2.0, -0.5):
        f = tuple(1.5 + c * x**p for x in h)
        assert res.observed_order(f, h) == pytest.approx(p, rel=1e-9)
    assert math.isnan(res.observed_order((1.0, 2.0, 1.5), h))  # oscillating
    assert math.isnan(res.observed_order((1.0, 1.0, 1.5), h))  # no change


def _table(path, d0: float, rows: list[GaitRow], **preset) -> str:
    meta = {
        "preset": "cpu",
        "resolution": {"d0": d0},
        "preset_params": {"box": [17.0, 12.0, 10.0], "d0": d0, "melt_steps": 5000, **preset},
    }
    write_gait_table(path, GaitTable(rows=rows, environment="bulk", meta=meta))  # fmt: skip
    return str(path)


def _row(omega: float, h: float, err: float = 1e-6) -> GaitRow:
    # v converges as h^2 to 0.02; kappa changes by less than its (large) error; tau oscillates
    v = 0.02 - 0.03 * h**2
    kappa = 0.4 + 1e-3 * h
    tau = -0.03 + (0.01 if round(h**-3) == 24 else 0.0)
    return GaitRow(omega=omega, v=v, kappa=kappa, tau=tau, v_err=err, kappa_err=0.05,
                   tau_err=1e-4, n_beats=5)  # fmt: skip


def test_three_tables_give_the_order_extrapolation_gci_and_verdicts(tmp_path):
    paths = [_table(tmp_path / f"d{d:g}.json", d, [_row(0.6, _h(d)), _row(1.2, _h(d))])
             for d in D0S]  # fmt: skip
    paths.append(_table(tmp_path / "d48.json", 48.0, [_row(0.8, _h(48.0))]))  # shares no omega
    out = tmp_path / "out" / "resolution.csv"
    rows, orders = res.main(res.Args(tables=paths, out=str(out)))
    assert [(r["omega"], r["d0"]) for r in rows] == [
        (w, d) for w in (0.6, 1.2) for d in (36, 24, 12)
    ]
    by = {(o["omega"], o["quantity"]): o for o in orders}
    v = by[(1.2, "v")]
    assert v["verdict"] == "converging" and v["p"] == pytest.approx(2.0, rel=1e-6)
    assert v["f_ext"] == pytest.approx(0.02, rel=1e-9)
    r21p = (_h(24) / _h(36)) ** v["p"]
    assert v["gci21"] == pytest.approx(1.25 * abs((v["f2"] - v["f1"]) / v["f1"]) / (r21p - 1))
    assert by[(0.6, "kappa")]["verdict"] == "change within the errors (fine and coarse pair)"
    assert by[(0.6, "tau")]["verdict"] == "oscillating" and by[(0.6, "tau")]["p"] == ""
    # the change to the next finer fluid, also in standard errors
    d24 = next(r for r in rows if r["omega"] == 0.6 and r["d0"] == 24)
    assert d24["d_v"] == pytest.approx(-0.03 * (_h(24) ** 2 - _h(36) ** 2))
    assert d24["d_v_se"] == pytest.approx(d24["d_v"] / math.hypot(1e-6, 1e-6))
    assert mrio.read_csv(out)[0]["table"] == paths[2]
    assert len(mrio.read_csv(out.with_name("resolution_order.csv"))) == 6
    assert out.with_suffix(".png").stat().st_size > 10_000


def test_bad_tables_are_refused_before_any_work(tmp_path, capsys):
    a = _table(tmp_path / "a.json", 12.0, [_row(0.6, _h(12))])
    b = _table(tmp_path / "b.json", 24.0, [_row(0.6, _h(24))], box=[25.5, 18.0, 15.0])
    c = _table(tmp_path / "c.json", 12.0, [_row(0.6, _h(12))])
    out = str(tmp_path / "o" / "r.csv")
    missing = str(tmp_path / "none.json")
    bad = (([a], "give two or more"), ([a, b], "b.json has box=.*compare tables"),
           ([a, c], "repeat"), ([a, missing], "none.json does not exist"))  # fmt: skip
    for tables, match in bad:
        with pytest.raises((ValueError, FileNotFoundError), match=match):
            res.main(res.Args(tables=tables, out=out))
    assert not (tmp_path / "o").exists()
    assert cli.run(res.main, res.Args, ["--tables", a, b, "--out", out]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) <= 2 and "box" in err[0]


def test_a_table_written_before_a_preset_field_existed_counts_as_its_default(tmp_path):
    """Tables from before `held` (or `rho`, `melt_steps` ...) were recorded ran the default."""
    a = _table(tmp_path / "a.json", 12.0, [_row(0.6, _h(12))])
    b = _table(tmp_path / "b.json", 24.0, [_row(0.6, _h(24))], held=False)
    rows, orders = res.main(res.Args(tables=[a, b], out=str(tmp_path / "r.csv")))
    assert len(rows) == 2 and orders == []
    c = _table(tmp_path / "c.json", 24.0, [_row(0.6, _h(24))], held=True)
    with pytest.raises(ValueError, match="held=True"):
        res.main(res.Args(tables=[a, c], out=str(tmp_path / "r.csv")))
