"""The console scripts of ``pip install microrobot-chemotaxis`` (``[project.scripts]``).

Each entry point imports its command only when called, under a handler of Ctrl-C: a command
starts by importing torch, Stable-Baselines3 and numba (a few seconds), and an interruption then
ends in one line and exit status 130, not in a traceback of the import machinery. Once the command
runs, :func:`microrobot_experiments.cli.run` handles interruptions and user errors itself.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

__all__ = ["evaluate", "figure", "reproduce", "sdpd", "sweep", "test", "train"]


def _launch(module: str, function: str = "cli_main") -> int:
    try:
        command = getattr(importlib.import_module(f"microrobot_experiments.{module}"), function)
        return int(command() or 0)
    except KeyboardInterrupt:
        print(f"{Path(sys.argv[0]).name or 'microrobot'}: interrupted", file=sys.stderr)
        return 130


def train() -> int:
    """``microrobot-train``: one training run (:mod:`microrobot_experiments.train`)."""
    return _launch("train")


def test() -> int:
    """``microrobot-test``: greedy tests of a run (:mod:`microrobot_experiments.test_model`)."""
    return _launch("test_model")


def evaluate() -> int:
    """``microrobot-evaluate``: models and strategies on paired starts."""
    return _launch("evaluate")


def figure() -> int:
    """``microrobot-figure NAME``: one figure or table of the paper."""
    return _launch("commands", "figure")


def reproduce() -> int:
    """``microrobot-reproduce``: every RL figure and table of the paper."""
    return _launch("reproduce")


def sweep() -> int:
    """``microrobot-sweep``: a grid of runs, local or on Ray."""
    return _launch("sweep")


def sdpd() -> int:
    """``microrobot-sdpd JOB``: particle runs, calibrations and gait tables."""
    return _launch("commands", "sdpd")
