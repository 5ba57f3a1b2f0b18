"""The figure registry is the one list of figures: the command dispatcher, the reproduction's
steps, the docs table and the modules themselves agree with it."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest

from microrobot_experiments import commands
from microrobot_experiments.core import cli
from microrobot_experiments.figures import registry, reproduce

ROOT = Path(__file__).resolve().parents[1]


def test_the_docs_table_is_the_registry():
    page = (ROOT / "docs" / "figures.md").read_text()
    found = re.search(r"<!-- registry:[^\n]*-->\n(.*?)<!-- /registry -->", page, re.S)
    assert found, "docs/figures.md lost its registry markers"
    assert found.group(1) == registry.docs_table(), (
        "docs/figures.md is out of date: python -m microrobot_experiments.figures.registry"
    )


def test_the_dispatcher_and_the_reproduction_read_the_registry(capsys):
    on_command_line = [f.name for f in registry.FIGURES if f.command_line]
    assert list(commands.FIGURES) == on_command_line
    assert commands.figure([]) == 0
    listing = capsys.readouterr().out
    assert all(name in listing for name in on_command_line)
    assert "claims" not in commands.FIGURES  # a step of microrobot-reproduce only
    steps = [f.name for f in registry.FIGURES if f.step]
    assert sorted(reproduce.STEPS) == sorted(steps)
    assert [registry.by_name()[s].step for s in reproduce.STEPS] == list(range(1, len(steps) + 1))
    # docs/reproduce.md names the steps in the registry's order
    page = (ROOT / "docs" / "reproduce.md").read_text()
    para = page[page.index("The command runs, in this order,") :].split("\n\n")[0]
    assert re.findall(r"`([a-z0-9_]+)`", para)[: len(steps)] == list(reproduce.STEPS)


def test_names_are_unique_and_prefixes_resolve():
    names = [f.name for f in registry.FIGURES]
    assert len(names) == len(set(names))
    assert commands._resolve("fig05", commands.FIGURES) == "fig05_r1_learning"


@pytest.mark.parametrize("fig", registry.FIGURES, ids=lambda f: f.name)
def test_every_entry_names_a_module_whose_smoke_options_parse(fig):
    mod = registry.module(fig.name)
    assert mod.__name__ == fig.dotted
    assert callable(getattr(mod, fig.function))
    if fig.function != "main":
        return
    assert dataclasses.is_dataclass(mod.Args)
    args = cli.parse_args(mod.Args, list(fig.smoke))
    assert args.smoke is True  # every entry's smoke options select the smoke size
