"""Where a result came from: package versions, the git commit of the checkout, the command line."""

from __future__ import annotations

import platform
import shlex
import sys
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
"""The checkout (or installed location) whose git commit is recorded."""


def package_versions() -> dict[str, str]:
    from importlib import metadata

    out = {"python": platform.python_version()}
    for name in ("numpy", "numba", "torch", "stable-baselines3", "gymnasium", "matplotlib"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def commit_record() -> dict[str, Any]:
    """The checkout's commit as a run's config records it: ``{"commit": sha, "dirty": bool}``
    (dirty: a tracked file differs; ``"unknown"`` outside git), from
    :func:`microrobot_files.git_commit`."""
    from microrobot_files import git_commit

    state = git_commit(REPO)
    return {"commit": state.removesuffix("+dirty"), "dirty": state.endswith("+dirty")}


def command_line() -> str:
    """The command that started this process, as a user would type it again: ``python -m
    package.module ...``, ``python script.py ...`` or a console script (``microrobot-train``)."""
    main = sys.modules.get("__main__")
    spec = getattr(main, "__spec__", None)
    if spec is not None:
        head = ["python", "-m", spec.name]
    elif sys.argv[0].endswith(".py"):
        head = ["python", sys.argv[0]]
    else:
        head = [Path(sys.argv[0]).name]
    return shlex.join([*head, *sys.argv[1:]])
