"""The benchmark's settings: the paper's (case, N_T, reward), their variants, the budget.

The ten settings of :data:`SETTINGS` are written ``case-N_T-reward`` (:func:`parse_setting`);
:func:`env_kwargs` gives the environment of one and :func:`budget` the decisions of a training.
A setting ``case-N_T-reward`` (``IV-4-R1``) may carry one variant, ``IV-4-R1-xi0.08``:

- ``xi<x>``: sensing noise xi (Sec. IV.C; the paper's level for case IV is 0.08);
- ``sigma<s>``: motility noise sigma* (the paper's level for case II is 0.06);
- ``eps<e>``: decision noise epsilon, drawn by the environment in training and in the tests;
- ``radial`` / ``gaussian``: a point or Gaussian source (the defaults of
  :mod:`microrobot_env.fields`) instead of the linear field of Eq. 15;
- ``stokes`` / ``sdpd``: the two gaits of a shipped gait table at omega 0.6 and 1.2
  (:func:`~microrobot_env.gait_table.gaits_from_table`: ``stokes_thin_bulk``, the Stokesian
  table with Fig. 2's trends, and ``bulk``, the SDPD one) instead of Table II's case;
- ``T<t>``: the lifespan t instead of 80.

:func:`variant_changes` gives the environment's keyword arguments of a variant and its decision
noise; every run of a variant goes through it, so a name means one environment everywhere.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any, NamedTuple

__all__ = [
    "COLUMNS", "PAPER_SETTINGS", "SETTINGS", "SMOKE_EPISODES", "SMOKE_TESTS", "SMOKE_T_LIFE",
    "VARIANT_HELP", "VARIANT_SETTINGS", "Setting", "Variant", "budget", "env_kwargs",
    "parse_setting", "row_setting", "setting_of", "split_setting", "variant_changes",
]  # fmt: skip

PAPER_SETTINGS = (
    "IV-4-R1",
    "I-2-R1",
    "I-4-R1",
    "II-2-R1",
    "II-4-R1",
    "III-2-R1",
    "III-4-R1",
    "IV-2-R1",
    "IV-4-R2",
    "IV-2-R2",
)
"""The paper's settings ``case-N_T-reward``, in the order they are computed."""
VARIANT_SETTINGS = (
    "IV-2-R1-xi0.08",
    "IV-2-R1-sigma0.06",
    "II-4-R1-xi0.08",
    "II-4-R1-sigma0.06",
    "II-4-R1-eps0.1",
    "IV-4-R1-sigma0.06",
    "IV-4-R1-stokes",
)
"""The settings that rank methods, chosen by the pilot (:mod:`.pilot`): in each the best method
the pilot trained scored below 0.85 (docs/benchmark.md)."""
SETTINGS = PAPER_SETTINGS + VARIANT_SETTINGS
"""The benchmark's settings, in the order they are computed."""

COLUMNS = (
    "setting",
    "method",
    "case",
    "n_memory",
    "reward",
    "seeds",
    "mean",
    "sem",
    "frac_positive",
    "train_seconds",
    "mean_diff",
    "sem_diff",
    "frac_better",
    "frac_worse",
    "n_tests",
    "limit",
    "hard_limit",
    "drift_limit",
    "score",
)

SMOKE_T_LIFE = 2.0  # the lifespan of microrobot-train --smoke
SMOKE_EPISODES = 3
SMOKE_TESTS = 8


def parse_setting(text: str) -> tuple[str, int, str]:
    """``'IV-4-R1'`` -> ``('IV', 4, 'R1')``; ValueError for anything else."""
    from microrobot_env.gaits import CASES

    parts = str(text).split("-")
    ok = len(parts) == 3 and parts[0] in CASES and parts[1].isdigit() and parts[2] in ("R1", "R2")
    if not ok or int(parts[1]) < 2:
        raise ValueError(
            f"setting={text!r} is not allowed: write case-N_T-reward, e.g. 'IV-4-R1' (case in "
            f"{', '.join(CASES)}, N_T >= 2, reward R1 or R2)"
        )
    return parts[0], int(parts[1]), parts[2]


class Setting(NamedTuple):
    """One setting of the benchmark: a paper setting and at most one variant of it."""

    case: str
    n_memory: int
    reward: str
    variant: str = ""
    """'' (the paper's environment) or one of :func:`variant_changes`"""

    @property
    def name(self) -> str:
        """``IV-4-R1`` or ``IV-4-R1-xi0.08``: the ``--settings`` spelling and the table's."""
        head = f"{self.case}-{self.n_memory}-{self.reward}"
        return f"{head}-{self.variant}" if self.variant else head

    def env_kwargs(self, smoke: bool = False) -> dict[str, Any]:
        """``gym.make``'s keyword arguments (:func:`env_kwargs`)."""
        return env_kwargs(self.case, self.n_memory, self.reward, smoke, self.variant)

    @property
    def epsilon(self) -> float:
        """The variant's decision noise (0: none)."""
        return variant_changes(self.variant).epsilon


def setting_of(text: str) -> Setting:
    """``'IV-4-R1-xi0.08'`` -> ``Setting('IV', 4, 'R1', 'xi0.08')``; ValueError for a bad case,
    N_T, reward or variant."""
    base, variant = split_setting(text)
    variant_changes(variant)
    return Setting(*parse_setting(base), variant)


def row_setting(row: Mapping[str, Any]) -> str:
    """The setting of a table row: its ``setting`` column, or ``case-N_T-reward`` for a table
    written before the column existed (every row of such a table is a paper setting)."""
    if row.get("setting"):
        return str(row["setting"])
    return f"{row['case']}-{int(row['n_memory'])}-{row['reward']}"


def env_kwargs(
    case: str, n_memory: int, reward: str, smoke: bool = False, variant: str = ""
) -> dict[str, Any]:
    """``gym.make``'s keyword arguments of a setting and its ``variant`` (:func:`variant_changes`:
    its gaits replace the case's; the smoke lifespan replaces its own)."""
    kw: dict[str, Any] = {"case": case, "n_memory": n_memory, "reward": reward}
    changes = variant_changes(variant).env
    if "gaits" in changes:
        del kw["case"]
    kw.update(changes)
    if smoke:
        kw["t_life"] = SMOKE_T_LIFE
    return kw


def budget(case: str, n_memory: int, episodes: int, smoke: bool = False, variant: str = "") -> int:
    """Decisions of ``episodes`` lifespans (the agent's decisions; the warm-up is the env's)."""
    from microrobot_env.settings import make_config

    cfg = make_config(**env_kwargs(case, n_memory, "R1", smoke, variant))
    return int(episodes * (cfg.n_decisions - cfg.n_warmup))


VARIANT_HELP = (
    "xi<x> (sensing noise), sigma<s> (motility noise), eps<e> (decision noise), radial, "
    "gaussian, stokes, sdpd, T<t> (lifespan)"
)
_LEVEL = re.compile(r"^(xi|sigma|eps|T)(\d+(?:\.\d+)?)$")
_TABLES = {"stokes": "stokes_thin_bulk", "sdpd": "bulk"}
TABLE_OMEGAS = (0.6, 1.2)
"""The rows of a gait-table variant: the slow and the fast beat of Figs. 2-3."""


class Variant(NamedTuple):
    """What a variant changes: environment keyword arguments and the decision noise."""

    env: dict[str, Any]
    """keyword arguments of ``gym.make`` set by the variant (``gaits`` replaces ``case``)"""
    epsilon: float
    """decision noise of training and tests (0: none)"""


def split_setting(text: str) -> tuple[str, str]:
    """``'IV-4-R1-xi0.08'`` -> ``('IV-4-R1', 'xi0.08')``; ``'IV-4-R1'`` -> ``('IV-4-R1', '')``."""
    parts = str(text).split("-", 3)
    return "-".join(parts[:3]), (parts[3] if len(parts) > 3 else "")


def _refuse(variant: str, why: str) -> ValueError:
    return ValueError(f"variant={variant!r} is not allowed: {why}; use one of {VARIANT_HELP}")


def variant_changes(variant: str) -> Variant:
    """The environment of ``variant`` ('' for none); ValueError naming the allowed ones."""
    if variant == "":
        return Variant({}, 0.0)
    if variant in ("radial", "gaussian"):
        return Variant({"field": variant}, 0.0)
    if variant in _TABLES:
        from microrobot_env.gait_table import gaits_from_table, shipped_table_path

        gaits = gaits_from_table(shipped_table_path(_TABLES[variant]), TABLE_OMEGAS)
        return Variant({"gaits": [list(g) for g in gaits]}, 0.0)
    m = _LEVEL.match(variant)
    if m is None:
        raise _refuse(variant, "unknown variant")
    name, value = m.group(1), float(m.group(2))
    if not math.isfinite(value) or value <= 0 or (name == "eps" and value > 1):
        raise _refuse(variant, f"{name} must be > 0" + (" and <= 1" if name == "eps" else ""))
    if name == "xi":
        return Variant({"sensing_noise": value}, 0.0)
    if name == "sigma":
        return Variant({"motility_noise": value}, 0.0)
    if name == "eps":
        return Variant({}, value)
    return Variant({"t_life": value}, 0.0)
