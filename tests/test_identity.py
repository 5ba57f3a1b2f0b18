"""One run identity: the run names of the shipped tables, the training command's and the sweeps'
are RunKey's."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from microrobot_env import io as mrio
from microrobot_experiments.core.identity import RunKey
from microrobot_experiments.training import train

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("fig", ["fig05", "fig11", "fig16"])
def test_the_shipped_tables_name_their_runs_by_the_key(fig):
    names = set(json.loads((REPO / "results" / fig / "gains.json").read_text())["gains"])
    keys = {RunKey.of(r).name for r in mrio.read_csv(REPO / "results" / fig / "tests.csv")}
    assert keys == names


def test_the_training_default_name_is_the_key():
    args = train.resolve(train.Args(case="ii", n_memory=2, reward="R2", seed=3))
    assert args.name == RunKey("II", 2, "R2", 3).name == "caseII_NT2_R2_seed3"
    args = train.resolve(train.Args(init="pytorch"))
    assert args.name == "caseIV_NT4_R1_initpytorch_seed0"


def test_a_sweep_template_fills_in_to_the_key():
    point = {"method": "ppo", "case": "I", "n_memory": 4, "reward": "R1", "seed": 2}
    assert RunKey.template("{method}").format(**point) == RunKey.of(point, "ppo").name
    assert RunKey.template("fig14_15", reward="R1").format(**point) == (
        "fig14_15_caseI_NT4_R1_seed2"
    )
    assert str(RunKey(None, 4, "R1", 0)) == "custom_NT4_R1_seed0"
