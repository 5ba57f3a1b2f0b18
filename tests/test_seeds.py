"""One test seed: every command's default test starts are TEST_SEED's, the seed of the shipped
results."""

from __future__ import annotations

import dataclasses
import importlib
import json
import pkgutil
from pathlib import Path

import microrobot_experiments
from microrobot_experiments.core.seeds import TEST_SEED

REPO = Path(__file__).resolve().parents[1]
SEED_FIELDS = ("test_seed",)
# The SDPD closed loop tests on SDPD-measured gaits, not the paper's tables: its own starts
# (results/ holds none of its tables at TEST_SEED).
OWN_SEED = {"microrobot_experiments.sdpd_jobs.closed_loop.Args": 12345}


def _args_classes():
    for mod in pkgutil.walk_packages(microrobot_experiments.__path__, "microrobot_experiments."):
        m = importlib.import_module(mod.name)
        for obj in vars(m).values():
            if (
                dataclasses.is_dataclass(obj)
                and isinstance(obj, type)
                and obj.__module__ == m.__name__
            ):
                yield obj


def test_the_shipped_results_were_measured_at_the_test_seed():
    assert json.loads((REPO / "results/fig14_15_noise.json").read_text())["test_seed"] == TEST_SEED
    assert TEST_SEED == 1000  # the paired starts of every committed table


def test_every_test_seed_option_defaults_to_the_one_constant():
    seen = []
    for cls in _args_classes():
        for f in dataclasses.fields(cls):
            if f.name in SEED_FIELDS:
                name = f"{cls.__module__}.{cls.__qualname__}"
                seen.append(name)
                assert f.default == OWN_SEED.get(name, TEST_SEED), f"{name}.{f.name}"
    assert len(seen) >= 5  # the figure, benchmark and ablation commands
