"""A core install (gymnasium, numpy, numba): the console scripts say which extra to install, and
argument errors are refused before torch or Stable-Baselines3 is imported."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# what `pip install .` lacks: every package of an extra (and what they pull in)
BLOCKED = (
    "torch stable_baselines3 sb3_contrib tensorboard matplotlib scipy tqdm ray rl_zoo3 moviepy "
    "yaml rich seaborn pandas"
)

RUN = textwrap.dedent(
    """
    import importlib.abc, sys

    class CoreInstall(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            if {block} and name.split(".")[0] in {blocked!r}.split():
                raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)

    sys.meta_path.insert(0, CoreInstall())
    from microrobot_experiments import console

    sys.argv = {argv!r}
    try:
        code = getattr(console, {fn!r})()
    except SystemExit as stop:  # argparse's exit
        code = stop.code
    heavy = [m for m in ("torch", "stable_baselines3") if m in sys.modules]
    print("exit", code, "imported", heavy)
    """
)


def console(fn, args, tmp_path, block):
    code = RUN.format(block=block, blocked=BLOCKED, argv=[f"microrobot-{fn}", *args], fn=fn)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1"}
    env.pop("MICROROBOT_TRACEBACK", None)
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout.strip().splitlines()[-1], out.stderr.strip().splitlines()


@pytest.mark.parametrize(
    "fn, args, extras",
    [
        ("train", ["--smoke"], "train"),
        ("figure", ["quickstart", "--smoke"], "train,figures"),
        ("reproduce", ["--smoke"], "train,figures"),
        (
            "sweep",
            ["--grid", '{"name": "t", "base": {"smoke": true}, "grid": {"seed": [0]}}'],
            "train",
        ),
        ("sdpd", ["swim", "--smoke"], "sdpd,figures"),
        ("zoo", ["train", "--algo", "ddqn"], "zoo"),
    ],
)
def test_each_console_script_in_a_core_install_ends_in_one_line_naming_the_extra(
    fn, args, extras, tmp_path
):
    last, err = console(fn, args, tmp_path, block=True)
    assert last.startswith("exit 2 ")
    assert len(err) == 1, err  # one line, no traceback
    assert f'pip install "microrobot-chemotaxis[{extras}]"' in err[0]
    assert err[0].startswith(f"microrobot-{fn}: error: ") and "is not installed" in err[0]


@pytest.mark.parametrize(
    "fn, args, match",
    [
        ("train", ["--case", "V"], "case='V' is not allowed"),
        ("train", ["--n-memory", "0"], "n_memory"),
        ("train", ["--seed", "-1"], "--seed"),
        ("figure", ["quickstart", "--seed", "-2"], "--seed"),
    ],
)
def test_argument_errors_come_before_torch_is_imported(fn, args, match, tmp_path):
    last, err = console(fn, args, tmp_path, block=False)  # a full install: torch is there
    assert last == "exit 2 imported []"
    assert len(err) == 1 and match in err[0], err


def test_a_missing_package_that_is_no_extra_is_a_bug_with_its_traceback(tmp_path):
    from microrobot_experiments.console import missing_extra

    assert missing_extra(ModuleNotFoundError("x", name="microrobot_env.nothing")) is None
    line = missing_extra(ModuleNotFoundError("x", name="scipy.linalg"), ("sdpd",))
    assert line.startswith("scipy is not installed") and '"microrobot-chemotaxis[sdpd]"' in line


def test_a_mistyped_option_is_one_line_with_the_closest_option(capsys):
    from microrobot_experiments.core import cli
    from microrobot_experiments.training import train

    for argv, hint in (
        (["--sed", "3"], "did you mean --seed?"),
        (["--n-memroy", "2"], "--n-memory"),
    ):
        with pytest.raises(SystemExit) as stop:
            cli.parse_args(train.Args, argv)
        err = capsys.readouterr().err.strip().splitlines()
        assert stop.value.code == 2 and len(err) == 1 and hint in err[0], err


@pytest.mark.parametrize(
    "argv, copied",
    [
        ([], True),
        (["--seeds", "0", "1"], False),
        (["--n-tests", "10"], False),
        (["--n-tests", "10", "--write-results"], True),
        (["--seeds", "0", "--results-dir", ""], False),
    ],
)
def test_only_a_full_size_figure_run_writes_the_results_tables(argv, copied, capsys):
    from microrobot_experiments.core import cli
    from microrobot_experiments.figures import fig11_tests

    args = cli.smoke(cli.parse_args(fig11_tests.Args, argv))
    assert args.results_dir == ("results" if copied else "")
    said = capsys.readouterr().out
    assert ("--write-results" in said) == (not copied and "--results-dir" not in argv)
