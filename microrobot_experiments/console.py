"""The console scripts of ``pip install microrobot-chemotaxis`` (``[project.scripts]``).

Each entry point imports its command only when called, under a handler of Ctrl-C: a command
starts by importing numba (and, once its arguments are checked, torch and Stable-Baselines3: a
few seconds), and an interruption then ends in one line and exit status 130, not in a traceback
of the import machinery. Once the command runs, :func:`microrobot_experiments.core.cli.run` handles
interruptions and user errors itself.

In a core install (``pip install .``: gymnasium, numpy, numba) a command that needs an optional
package ends in one line naming the extra that installs it, and exit status 2; set
``MICROROBOT_TRACEBACK=1`` to see the traceback.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = ["evaluate", "figure", "reproduce", "sdpd", "sweep", "test", "train", "zoo"]


#: The extra of pyproject.toml that installs each optional package (``None``: the command's own:
#: scipy and tqdm come with ``train`` and with ``sdpd``).
EXTRAS = {
    "torch": "train",
    "stable_baselines3": "train",
    "tensorboard": "train",
    "rich": "train",
    "scipy": None,
    "tqdm": None,
    "matplotlib": "figures",
    "sb3_contrib": "bench",
    "yaml": "bench",
    "ray": "ray",
    "moviepy": "video",
    "rl_zoo3": "zoo",
    "seaborn": "zoo",
}


def missing_extra(err: ModuleNotFoundError, extras: Sequence[str] = ("train",)) -> str | None:
    """The one line that names the extras to install when a command that needs ``extras``
    misses the package of ``err`` (None when that is no optional dependency: then it is a bug)."""
    top = (err.name or "").split(".")[0]
    if top not in EXTRAS:
        return None
    need = list(extras)
    if EXTRAS[top] is not None and EXTRAS[top] not in need:
        need.append(EXTRAS[top])
    names = ",".join(need)
    return (
        f"{top} is not installed: this command needs the {names} extra"
        f'{"s" if len(need) > 1 else ""}, pip install "microrobot-chemotaxis[{names}]" '
        f'(or ".[{names}]" in a clone)'
    )


def _launch(module: str, function: str = "cli_main", extras: Sequence[str] = ("train",)) -> int:
    prog = Path(sys.argv[0]).name or "microrobot"
    try:
        command = getattr(importlib.import_module(f"microrobot_experiments.{module}"), function)
        return int(command() or 0)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except ModuleNotFoundError as err:
        line = missing_extra(err, extras)
        if line is None or os.environ.get("MICROROBOT_TRACEBACK"):
            raise
        print(f"{prog}: error: {line}", file=sys.stderr)
        return 2


def train() -> int:
    """``microrobot-train``: one training run (:mod:`microrobot_experiments.training.train`)."""
    return _launch("training.train")


def test() -> int:
    """``microrobot-test``: greedy tests of a run
    (:mod:`microrobot_experiments.training.test_model`)."""
    return _launch("training.test_model")


def evaluate() -> int:
    """``microrobot-evaluate``: models and strategies on paired starts."""
    return _launch("training.evaluate")


def figure() -> int:
    """``microrobot-figure NAME``: one figure or table of the paper."""
    return _launch("commands", "figure", extras=("train", "figures"))


def reproduce() -> int:
    """``microrobot-reproduce``: every RL figure and table of the paper."""
    return _launch("figures.reproduce", extras=("train", "figures"))


def sweep() -> int:
    """``microrobot-sweep``: a grid of runs, local or on Ray."""
    return _launch("sweeps.sweep")


def sdpd() -> int:
    """``microrobot-sdpd JOB``: particle runs, calibrations and gait tables."""
    return _launch("commands", "sdpd", extras=("sdpd", "figures"))


def zoo() -> int:
    """``microrobot-zoo train|enjoy``: RL Zoo with ``ddqn`` and the package's hyperparameters."""
    return _launch("training.zoo", "main", extras=("zoo",))
