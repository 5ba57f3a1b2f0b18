"""``microrobot-zoo``: RL Baselines3 Zoo's command with the package's own algorithm and files.

    microrobot-zoo train --algo ddqn --env MicroRobotChemotaxis-v0 -n 3000
    microrobot-zoo enjoy --algo ddqn --env MicroRobotChemotaxis-v0 --no-render -n 948
    microrobot-zoo train --algo ppo --env MicroRobotChemotaxis-v0

It runs ``rl_zoo3 train`` / ``rl_zoo3 enjoy`` with three differences: ``ddqn``
(:class:`microrobot_env.agents.DoubleDQN`, the paper's double DQN) is among the algorithms;
``--conf-file`` defaults to the package's hyperparameter file of the algorithm
(:data:`HYPERPARAMS`, ``<algo>.yml``, shipped in the wheel), so the environment's entry is found
without a clone of the zoo; and ``--gym-packages`` defaults to ``microrobot_env`` (which
registers the environment). ``enjoy``'s ``--folder`` defaults to ``logs``, where ``train``
writes. Every other option is the zoo's (``microrobot-zoo train --help``). Needs the ``zoo``
extra (rl_zoo3); the zoo's plotting scripts (which need seaborn) are not wrapped.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = ["HYPERPARAMS", "SCRIPTS", "main"]

HYPERPARAMS = Path(__file__).resolve().parents[1] / "hyperparams"
"""The package's RL Zoo hyperparameter files, one per algorithm (``ddqn.yml``, ``dqn.yml``, ...)."""

SCRIPTS = ("train", "enjoy")
"""The zoo scripts ``microrobot-zoo`` runs."""


def _has(argv: Sequence[str], *flags: str) -> bool:
    return any(a in flags or a.split("=")[0] in flags for a in argv)


def _algo(argv: Sequence[str]) -> str:
    """The value of ``--algo`` in ``argv`` (the zoo's default, ppo, without one)."""
    for k, a in enumerate(argv):
        if a == "--algo" and k + 1 < len(argv):
            return argv[k + 1]
        if a.startswith("--algo="):
            return a.split("=", 1)[1]
    return "ppo"


def zoo_argv(script: str, argv: Sequence[str]) -> list[str]:
    """``argv`` with the package's defaults added where the user gave none."""
    out = list(argv)
    if not _has(out, "--gym-packages"):
        out += ["--gym-packages", "microrobot_env"]
    conf = HYPERPARAMS / f"{_algo(out)}.yml"
    if script == "train" and not _has(out, "--conf-file", "-conf", "--conf") and conf.is_file():
        out += ["--conf-file", str(conf)]
    if script == "enjoy" and not _has(out, "-f", "--folder"):
        out += ["--folder", "logs"]
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``microrobot-zoo SCRIPT [zoo options]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    prog = "microrobot-zoo"
    if not argv or argv[0] in ("-h", "--help"):
        print(f"usage: {prog} {{{','.join(SCRIPTS)}}} [RL Zoo options]   ({prog} train --help)")
        print(__doc__.split("\n\n", 2)[2].strip())
        return 0
    script, rest = argv[0], argv[1:]
    if script not in SCRIPTS:
        print(
            f"{prog}: error: unknown script {script!r}; use one of {', '.join(SCRIPTS)}",
            file=sys.stderr,
        )
        return 2
    import rl_zoo3.enjoy
    import rl_zoo3.train
    from rl_zoo3.utils import ALGOS

    from microrobot_env.agents import DoubleDQN

    ALGOS["ddqn"] = DoubleDQN  # the one table the zoo's train and enjoy read their choices from
    sys.argv = [f"{prog} {script}", *zoo_argv(script, rest)]
    {"train": rl_zoo3.train.train, "enjoy": rl_zoo3.enjoy.enjoy}[script]()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
