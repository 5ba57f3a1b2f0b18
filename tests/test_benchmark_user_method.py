"""A user's method through the entry-point group: the example of docs/benchmark.md (the random
policy of examples/random_method.py) registered by a distribution on sys.path, trained, tested
and tabled at smoke size; broken registrations refused naming the entry point."""

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from microrobot_env import io as mrio
from microrobot_env.evaluation import evaluate
from microrobot_experiments.benchmark import methods, settings, user_methods
from microrobot_experiments.benchmark import run as bm

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "random_method.py"


def _install(tmp_path, monkeypatch, entry: str, name: str = "random", module: str = "") -> Path:
    """A distribution `user_methods` on sys.path whose entry point `name` is `entry`."""
    site = tmp_path / "site"
    info = site / "user_methods-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: user-methods\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        f"[{user_methods.ENTRY_POINT_GROUP}]\n{name} = {entry}\n"
    )
    if module:
        (site / "broken_method.py").write_text(module)
    shutil.copy(EXAMPLE, site / "random_method.py")
    monkeypatch.syspath_prepend(str(site))
    for m in ("random_method", "broken_method"):
        sys.modules.pop(m, None)
    return site


def test_the_example_method_is_trained_tested_and_tabled_like_every_method(tmp_path, monkeypatch):
    _install(tmp_path, monkeypatch, "random_method:METHOD")
    assert "random" in methods.learned_methods()
    args = bm.Args(
        settings=("IV-4-R1",), seeds=(0, 1), methods=("shortsighted", "random"),
        runs_dir=str(tmp_path / "bench"), paper_runs_dir=str(tmp_path / "paper"),
        out=str(tmp_path / "benchmark.csv"), fig=str(tmp_path / "benchmark.png"),
        seeds_out=str(tmp_path / "seeds.csv"), smoke=True, progress=False,
    )  # fmt: skip
    rows = bm.main(args)
    row = next(r for r in rows if r["method"] == "random")
    assert int(row["seeds"]) == 2 and int(row["n_tests"]) == settings.SMOKE_TESTS
    per_seed = []
    for seed in (0, 1):
        run = tmp_path / "bench" / methods.run_name("random", "IV", 4, "R1", seed)
        summary = mrio.read_json(run / "summary.json")
        full = settings.budget("IV", 4, settings.SMOKE_EPISODES, True)
        assert summary["budget_decisions"] == full
        assert summary["cpu_seconds"] >= 0 and summary["train_seconds"] >= 0
        # the table's numbers are the method's own policy on the paired starts
        policy = methods.method("random").act(run)
        ekw = settings.env_kwargs("IV", 4, "R1", smoke=True)
        gains = evaluate(policy, ekw, n_tests=settings.SMOKE_TESTS, seed=args.test_seed).gains
        np.testing.assert_array_equal(gains, mrio.read_json(methods.test_file(run, 1000))["gains"])
        per_seed.append(gains.mean())
    assert float(row["mean"]) == pytest.approx(np.mean(per_seed), rel=1e-12)
    assert (tmp_path / "benchmark.png").is_file()
    seeds = mrio.read_csv(tmp_path / "seeds.csv")
    assert [float(r["mean"]) for r in seeds] == pytest.approx(per_seed, rel=1e-12)
    assert all(float(r["cpu_seconds"]) >= 0 for r in seeds)
    again = bm.main(args)  # complete runs are not trained again
    assert [r["mean"] for r in again] == [r["mean"] for r in rows]


@pytest.mark.parametrize(
    ("entry", "name", "module", "message"),
    [
        ("random_method:NOPE", "random", "", "does not load: AttributeError"),
        ("broken_method:METHOD", "broken", "METHOD = object()\n", "must be a method object"),
        ("random_method:METHOD", "other", "", "its object's name is 'random'"),
        ("broken_method:METHOD", "ppo", "from random_method import RandomMethod\n"
         "class P(RandomMethod):\n    name = 'ppo'\nMETHOD = P()\n", "is taken"),
    ],
)  # fmt: skip
def test_a_broken_registration_is_refused_naming_its_entry_point(
    tmp_path, monkeypatch, entry, name, module, message
):
    _install(tmp_path, monkeypatch, entry, name, module)
    with pytest.raises(ValueError, match=message) as err:
        bm.main(bm.Args(methods=("shortsighted",), smoke=True, progress=False,
                        runs_dir=str(tmp_path / "b"), out=str(tmp_path / "t.csv")))  # fmt: skip
    assert f"entry point {name!r}" in str(err.value)
    assert not (tmp_path / "b").exists()  # refused before any work


def test_the_docs_show_the_example_as_it_is():
    page = (ROOT / "docs" / "benchmark.md").read_text()
    assert EXAMPLE.read_text().strip() in page


def test_a_users_method_is_refused_a_variant_with_decision_noise(tmp_path, monkeypatch):
    """Its learn() gets gym.make's arguments, which cannot carry the decision noise the tests
    would apply: refused, not trained on another environment than it is tested on."""
    _install(tmp_path, monkeypatch, "random_method:METHOD")
    method = methods.method("random")
    params = {**methods.BenchTrainTask().fields(), "method": "random", "smoke": True,
              "variant": "eps0.1"}  # fmt: skip
    with pytest.raises(ValueError, match="variant='eps0.1' is not allowed for the user's method"):
        method.train(params, tmp_path / "run")
    assert not (tmp_path / "run").exists()
