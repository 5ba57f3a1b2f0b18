"""The console scripts: user errors end in one line and exit status 2 (no traceback), the
figure dispatcher lists and finds figures, and the commands work from outside the clone."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from cli_asserts import one_line

from microrobot_experiments import commands
from microrobot_experiments.figures import reproduce
from microrobot_experiments.training import evaluate, test_model, train


def test_train_bad_value_is_one_line(capsys, tmp_path):
    code = train.cli_main(["--case", "V", "--runs-dir", str(tmp_path)])
    one_line(capsys, code, "case='V' is not allowed: use one of I, II, III, IV")
    code = train.cli_main(["--episodes", "0", "--runs-dir", str(tmp_path)])
    one_line(capsys, code, "episodes=0")


def test_test_model_missing_run_is_one_line(capsys, tmp_path):
    code = test_model.cli_main(["--run", str(tmp_path / "nothing")])
    one_line(capsys, code, "no model.zip there")


def test_evaluate_refuses_an_environment_the_model_was_not_trained_in(capsys, tmp_path):
    run = train.main(
        train.Args(runs_dir=str(tmp_path), case="II", n_memory=2, smoke=True, progress=False)
    )
    model = str(run / "model.zip")
    code = evaluate.cli_main(["--model", model, "--case", "IV"])
    one_line(capsys, code, "was trained in another environment: case='IV'")
    # without contradicting options the model's own environment is used
    code = evaluate.cli_main(["--model", model, "--n-tests", "2", "--t-life", "2.0"])
    assert code == 0
    assert "caseII_NT2_R1_seed0" in capsys.readouterr().out


def test_figure_dispatcher_lists_resolves_and_refuses(capsys):
    assert commands.figure([]) == 0  # a listing succeeds
    listing = capsys.readouterr().out
    assert all(name in listing for name in commands.FIGURES)
    assert commands.sdpd([]) == 0 and "gait-table" in capsys.readouterr().out
    assert commands._resolve("fig05", commands.FIGURES) == "fig05_r1_learning"
    assert commands.figure(["fig99"]) == 2
    assert "unknown name 'fig99'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as done:  # argparse answers --help and exits 0
        commands.sdpd(["gait-table", "--help"])
    assert done.value.code == 0 and "--ship" in capsys.readouterr().out


def test_reproduce_bad_step_is_one_line(capsys, tmp_path):
    code = reproduce.cli_main(["--only", "fig99", "--out", str(tmp_path)])
    one_line(capsys, code, "only='fig99' is not allowed")


@pytest.mark.skipif(shutil.which("microrobot-figure") is None, reason="package not installed")
def test_console_scripts_run_outside_the_clone(tmp_path):
    out = subprocess.run(
        ["microrobot-figure", "fig10_steering", "--smoke", "--out", str(tmp_path / "f10")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "f10" / "fig10.png").stat().st_size > 0
    bad = subprocess.run(
        [sys.executable, "-m", "microrobot_experiments.training.train", "--case", "V"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1


CTRL_C_IN_IMPORT = """
import os, signal, sys

class CtrlCOnTorch:  # a real SIGINT, delivered while the command imports torch
    def find_spec(self, name, path=None, target=None):
        if name == "torch":
            os.kill(os.getpid(), signal.SIGINT)
        return None

sys.meta_path.insert(0, CtrlCOnTorch())
sys.argv = ["microrobot-train", "--episodes", "1"]
from microrobot_experiments.console import train
raise SystemExit(train())
"""


def test_ctrl_c_while_a_command_starts_ends_in_one_line(tmp_path):
    out = subprocess.run(
        [sys.executable, "-c", CTRL_C_IN_IMPORT],
        cwd=tmp_path,
        # a shell that starts pytest in the background ignores SIGINT; the child must not inherit it
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 130, out.stderr
    assert "Traceback" not in out.stderr, out.stderr
    assert out.stderr.splitlines()[-1] == "microrobot-train: interrupted", out.stderr
    assert not list(tmp_path.iterdir())  # nothing was started


BAD_ARGUMENT = """
import sys
sys.argv = ["microrobot-{cmd}", "--case", "V"]
from microrobot_experiments import console
try:
    code = console.{cmd}()
finally:
    heavy = [m for m in ("numba", "torch", "stable_baselines3", "scipy", "matplotlib")
             if m in sys.modules]
    print("imported:", *heavy)
raise SystemExit(code)
"""


@pytest.mark.parametrize("cmd", ["train", "evaluate", "test", "sweep"])
def test_a_bad_argument_is_refused_before_numba_and_torch_are_imported(tmp_path, cmd):
    # what makes the refusal take well under a second: no kernel library is loaded for it
    out = subprocess.run(
        [sys.executable, "-c", BAD_ARGUMENT.format(cmd=cmd)],
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 2, out.stderr
    assert out.stderr.count("\n") == 1 and "case" in out.stderr, out.stderr
    assert out.stdout.strip() == "imported:", out.stdout


def test_console_scripts_point_at_the_lazy_launchers():
    import tomllib

    from microrobot_experiments import console

    root = Path(__file__).resolve().parents[1]
    scripts = tomllib.loads((root / "pyproject.toml").read_text())["project"]["scripts"]
    assert sorted(scripts) == sorted(f"microrobot-{name}" for name in console.__all__)
    for script, target in scripts.items():
        module, function = target.split(":")
        assert module == "microrobot_experiments.console"
        assert callable(getattr(console, function)) and script.endswith(function)


@pytest.mark.parametrize(
    "argv0, spec, want",
    [
        ("/venv/bin/microrobot-train", None, "microrobot-train --seed 1 --name 'a b'"),
        ("run.py", None, "python run.py --seed 1 --name 'a b'"),
        (
            "x",
            "microrobot_experiments.training.train",
            "python -m microrobot_experiments.training.train --seed 1 --name 'a b'",
        ),
    ],
)
def test_the_recorded_command_line_is_the_one_to_type_again(monkeypatch, argv0, spec, want):
    import types

    from microrobot_experiments.core import provenance

    main = types.ModuleType("__main__")
    main.__spec__ = types.SimpleNamespace(name=spec) if spec else None
    monkeypatch.setitem(sys.modules, "__main__", main)
    monkeypatch.setattr(sys, "argv", [argv0, "--seed", "1", "--name", "a b"])
    assert provenance.command_line() == want
