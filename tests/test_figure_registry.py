"""The figure registry is the one list of figures: the command dispatcher, the reproduction's
steps, the docs table and the modules themselves agree with it."""

from __future__ import annotations

import dataclasses
import importlib.util
import re
from pathlib import Path

import pytest

from microrobot_experiments import commands
from microrobot_experiments.core import cli
from microrobot_experiments.figures import registry, reproduce

ROOT = Path(__file__).resolve().parents[1]


def test_the_docs_table_is_the_registry():
    # The page holds the markers only; the site's build fills in the registry's table.
    spec = importlib.util.spec_from_file_location("hook", ROOT / "tools" / "figures_table_hook.py")
    hook = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hook)
    page = (ROOT / "docs" / "figures.md").read_text()
    assert f"{hook.START}\n{hook.END}" in page, "docs/figures.md: keep the markers, no table"
    built = hook.fill(page)
    assert f"{hook.START}\n{registry.docs_table()}{hook.END}" in built
    assert all(f"`microrobot-figure {f.name}" in built for f in registry.FIGURES if f.command_line)
    with pytest.raises(ValueError, match="lost its registry markers"):
        hook.fill(page.replace(hook.END, ""))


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
