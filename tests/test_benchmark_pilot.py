"""The benchmark's setting variants and its pilot: a variant name means one environment, bad
names are refused before any work, the limits of every variant bound what policies reach
(per start for the sources), and the pilot trains, tests, resumes and writes its table."""

import math

import gymnasium as gym
import numpy as np
import pytest

import microrobot_env  # noqa: F401  (registers the environment)
from microrobot_env import io as mrio
from microrobot_env.evaluation import evaluate, test_seeds
from microrobot_env.settings import make_config
from microrobot_experiments.benchmark import pilot
from microrobot_experiments.benchmark.limits import Limits, limits, setting_limits
from microrobot_experiments.benchmark.methods import RunParams
from microrobot_experiments.benchmark.settings import (
    env_kwargs,
    split_setting,
    variant_changes,
)


def test_each_variant_changes_one_thing_of_the_environment():
    base = make_config(**env_kwargs("IV", 4, "R1"))
    cfg = {v: make_config(**env_kwargs("IV", 4, "R1", variant=v)) for v in
           ("xi0.08", "sigma0.06", "radial", "gaussian", "T40", "stokes", "sdpd")}  # fmt: skip
    assert cfg["xi0.08"].sensing_noise == 0.08 and cfg["xi0.08"].gaits == base.gaits
    assert cfg["sigma0.06"].motility_noise == 0.06 and cfg["sigma0.06"].sensing_noise == 0
    assert cfg["radial"].field.kind == "radial" and cfg["gaussian"].field.kind == "gaussian"
    t_life = cfg["T40"].n_decisions * cfg["T40"].decision_interval
    assert abs(t_life - 40) < 0.1 and cfg["T40"].gaits == base.gaits
    for v in ("stokes", "sdpd"):  # two gaits of the shipped table, not Table II's
        assert cfg[v].n_gaits == 2 and cfg[v].gaits != base.gaits
    assert variant_changes("eps0.1") == (({}, 0.1)) and variant_changes("") == ({}, 0.0)
    assert split_setting("II-4-R1-xi0.08") == ("II-4-R1", "xi0.08")
    assert split_setting("IV-4-R1") == ("IV-4-R1", "")
    for v in ("", "xi0.08", "stokes", "radial"):  # each makes a valid gym environment
        env = gym.make("MicroRobotChemotaxis-v0", **env_kwargs("IV", 4, "R1", variant=v))
        env.reset(seed=0)
        env.step(0)
        env.close()


@pytest.mark.parametrize("bad", ["xi", "xi-1", "eps1.5", "sigma0", "wind", "T0"])
def test_a_bad_variant_is_refused_with_the_allowed_ones(bad):
    with pytest.raises(ValueError, match=rf"variant='{bad}' is not allowed.*xi<x>"):
        variant_changes(bad)
    params = {"case": "IV", "n_memory": 4, "reward": "R1", "seed": 0, "smoke": True,
              "episodes": 3, "n_tests": 8, "test_seed": 1000, "variant": bad}  # fmt: skip
    with pytest.raises(ValueError, match="variant="):
        RunParams.of(params)


def test_a_variants_limits_reduce_to_the_linear_bound_or_to_the_hard_one():
    seeds = test_seeds(1000, 4)
    for v in ("", "xi0.08", "eps0.1", "T40", "stokes"):
        ekw = env_kwargs("IV", 4, "R1", variant=v)
        assert setting_limits(ekw, seeds) == limits(make_config(**ekw))
    lim = setting_limits(env_kwargs("IV", 4, "R1", variant="sigma0.06"), seeds)
    free = limits(make_config(**env_kwargs("IV", 4, "R1")))
    assert lim == Limits(free.hard_limit, free.hard_limit, free.drift_limit)


@pytest.mark.parametrize("variant", ["radial", "gaussian"])
def test_no_policy_exceeds_a_sources_limit_start_by_start(variant):
    """Per start the bound is c(source) - c(start) (capped by k_c v_max T): the oracle, which
    swims to the source, and shortsighted stay below it on every start, and the oracle comes
    close to it (the bound is no sham)."""
    ekw = {**env_kwargs("IV", 4, "R1", variant=variant), "t_life": 30.0}
    seeds = test_seeds(7, 6)
    per_start = [setting_limits(ekw, [s]).limit for s in seeds]
    assert np.isclose(np.mean(per_start), setting_limits(ekw, seeds).limit)
    from microrobot_env.policies import Oracle

    oracle = evaluate(Oracle(ekw, seeds), ekw, n_tests=6, seed=7).gains
    short = evaluate("shortsighted", ekw, n_tests=6, seed=7).gains
    assert np.all(oracle <= per_start) and np.all(short <= per_start)
    assert oracle.mean() > 0.5 * np.mean(per_start)


def test_the_pilot_trains_tests_resumes_and_writes_its_table(tmp_path, capsys):
    settings = ["IV-4-R1-xi0.08", "IV-4-R1-eps0.1"]
    args = pilot.Args(settings=settings, runs_dir=str(tmp_path / "runs"),
                      out=str(tmp_path / "pilot.csv"), fig=str(tmp_path / "pilot.png"),
                      smoke=True, progress=False)  # fmt: skip
    assert pilot.main(args) == 0
    rows = mrio.read_csv(args.out)
    assert tuple(rows[0]) == pilot.COLUMNS
    got = [(r["setting"], r["method"]) for r in rows]
    # the oracle's twin cannot follow decision noise: no oracle row there
    assert got == [(settings[0], "shortsighted"), (settings[0], "oracle"), (settings[0], "ppo"),
                   (settings[1], "shortsighted"), (settings[1], "ppo")]  # fmt: skip
    for r in rows:
        assert math.isclose(float(r["score"]), float(r["mean"]) / float(r["limit"]))
    run = tmp_path / "runs" / "ppo_caseIV_NT4_R1_eps0.1_seed0"  # the benchmark's run name
    test = mrio.read_json(run / "test_seed1000.json")
    assert test["epsilon"] == 0.1 and test["env_kwargs"]["case"] == "IV"
    summary = mrio.read_json(run / "summary.json")
    assert summary["variant"] == "eps0.1" and summary["cpu_seconds"] > 0
    assert (tmp_path / "pilot.png").stat().st_size > 0
    before = (run / "summary.json").stat().st_mtime_ns
    assert pilot.main(args) == 0  # everything finished: nothing is trained or tested again
    assert (run / "summary.json").stat().st_mtime_ns == before
    assert mrio.read_csv(args.out) == rows
    assert "ranks" in capsys.readouterr().out


def test_the_pilot_refuses_a_bad_setting_before_any_work(tmp_path):
    args = pilot.Args(settings=["IV-4-R1-wind"], runs_dir=str(tmp_path / "runs"), smoke=True)
    with pytest.raises(ValueError, match="variant='wind'"):
        pilot.main(args)
    assert not (tmp_path / "runs").exists()
