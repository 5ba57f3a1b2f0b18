"""Run identity: the name of a training run's folder, written in one place.

A training run of the paper's settings lives in ``runs/<name>/`` with ``<name>`` =
``[<prefix>_]case<case>_NT<n_memory>_<reward>[_<variant>][_init<init>]_seed<seed>``, e.g.
``caseIV_NT4_R1_seed0`` (``microrobot-train``'s default), ``ppo_caseIV_NT4_R1_seed0`` (a
benchmark method), ``ppo_caseIV_NT4_R1_xi0.08_seed0`` (a benchmark method in a variant of the
setting) or ``fig14_15_caseII_NT2_R1_seed0``. Every command that looks a run up, and
every sweep grid that names its runs (``run_name``, a format string the sweep fills in from each
point, :meth:`RunKey.template`), goes through :class:`RunKey`, so that a run trained by one
command is found by the others.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["RunKey"]

_NAME = "{head}{label}_NT{n_memory}_{reward}{variant}{init}_seed{seed}"
"""The one format of a run name (``head``: the prefix and ``_``; ``label``: ``case<case>``)."""


@dataclass(frozen=True)
class RunKey:
    """What names a training run: setting, seed and, for runs of one command only, a prefix."""

    case: str | None
    """paper case (``"IV"``); None: custom gaits (the name says ``custom``)"""
    n_memory: int
    """N_T, the observation's memory"""
    reward: str
    """``"R1"`` or ``"R2"``"""
    seed: int
    """training seed"""
    prefix: str = ""
    """the command or method whose run it is (``"ppo"``, ``"fig14_15"``); empty: the shared run"""
    init: str = ""
    """initial weights when not the paper's (``"pytorch"``: the name ends ``_initpytorch_...``)"""
    variant: str = ""
    """the benchmark's change of the setting's environment (``"xi0.08"``); empty: none"""

    @property
    def name(self) -> str:
        """The run folder's name."""
        return _NAME.format(
            head=f"{self.prefix}_" if self.prefix else "",
            label="custom" if self.case is None else f"case{self.case}",
            n_memory=self.n_memory,
            reward=self.reward,
            variant=f"_{self.variant}" if self.variant else "",
            init=f"_init{self.init}" if self.init else "",
            seed=self.seed,
        )

    def __str__(self) -> str:
        return self.name

    @classmethod
    def of(cls, row: Mapping[str, Any], prefix: str = "") -> RunKey:
        """The key of a table row with ``case``, ``n_memory``, ``reward`` and ``seed`` columns."""
        return cls(row["case"], row["n_memory"], row["reward"], row["seed"], prefix)

    @staticmethod
    def template(prefix: str = "", reward: str = "{reward}") -> str:
        """The sweep grid's ``run_name`` for these runs: a format string of the grid's keys
        ``case``, ``n_memory``, ``seed`` (and ``reward`` unless fixed); ``prefix`` may itself be
        a key (``"{method}"``)."""
        return _NAME.format(
            head=f"{prefix}_" if prefix else "",
            label="case{case}",
            n_memory="{n_memory}",
            reward=reward,
            variant="",
            init="",
            seed="{seed}",
        )
