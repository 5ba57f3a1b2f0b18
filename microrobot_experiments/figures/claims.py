"""The paper's claims as seed fractions: every trained setting against the shortsighted strategy
on many paired starts.

For each setting (case, N_T, reward, initialisation) and each training seed, the greedy agent and
the shortsighted strategy swim from the same ``n_tests`` starts. Per setting: the fraction of
seeds whose paired mean difference (DRL - shortsighted) is positive, the paired difference pooled
over seeds and starts with its standard error, and the fractions of starts on which DRL does
better, identically (the same trajectory: |difference| < 1e-9; about 60 % of the starts in case IV
at N_T = 4, so a tie is not a loss) or worse.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from microrobot_experiments.core.stats import paired_summary
from microrobot_experiments.figures import runs
from microrobot_experiments.training import test_model


def setting_claims(
    runs_dir: str | Path,
    case: str,
    n_memory: int,
    reward: str,
    seeds: Sequence[int],
    n_tests: int,
    test_seed: int,
    smoke: bool = False,
    **train_overrides: Any,
) -> dict[str, Any]:
    """Train the missing runs of one setting and summarise them against shortsighted.

    The shortsighted strategy is deterministic, so on the same starts it gives the same gains for
    every seed of a setting: it is tested once per distinct environment of the seeds' runs.
    """
    drl, ref = [], []
    shortsighted: dict[str, Any] = {}
    for seed in seeds:
        run = runs.ensure_run(
            runs_dir, case, n_memory, reward, seed, smoke=smoke, **train_overrides
        )
        drl.append(test_model.compare(run, n_tests, test_seed, strategies=("drl",))["drl"].gains)
        env = repr(sorted(test_model.run_env_kwargs(run, None).items()))
        if env not in shortsighted:
            res = test_model.compare(run, n_tests, test_seed, strategies=("shortsighted",))
            shortsighted[env] = res["shortsighted"].gains
        ref.append(shortsighted[env])
    return {
        "case": case,
        "n_memory": n_memory,
        "reward": reward,
        "init": train_overrides.get("init", "keras"),
        **paired_summary(drl, ref),
    }
