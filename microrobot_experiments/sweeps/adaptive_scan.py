"""The one scan that chose :class:`~microrobot_env.policies.AdaptiveSignalling`'s defaults.

    python -m microrobot_experiments.sweeps.adaptive_scan         # ~3 min on one core
    python -m microrobot_experiments.sweeps.adaptive_scan --smoke # seconds, for tests

The rule, fixed before looking: every combination of the grid below is evaluated on ``n_tests``
*training* starts (``seed`` 0; their reset seeds are checked to be disjoint from the test starts
of seed 1000 that the benchmark and every other command use) in each of the benchmark's eight
(case, N_T) environments; the score is the mean gain averaged over the eight (all in the same
units: concentration climbed in one lifespan, ``k_c = 1``). The best score's parameters are the
class defaults. The reward (R1/R2) does not enter: the controller is not trained. Writes
``<out>`` (CSV, one row per combination, best first) and prints it.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from microrobot_env.evaluation import evaluate, test_seeds
from microrobot_env.io import write_csv
from microrobot_env.policies import AdaptiveSignalling
from microrobot_env.settings import make_config
from microrobot_experiments.core import cli
from microrobot_experiments.core.seeds import TEST_SEED

ENVIRONMENTS = tuple((c, n) for c in ("I", "II", "III", "IV") for n in (2, 4))
"""The (case, N_T) environments of the benchmark."""


@dataclass
class Args:
    """Scan AdaptiveSignalling's parameters on training starts; print and save the scan."""

    relaxation: tuple[float, ...] = (0.125, 0.25, 0.5, 1.0)
    """relaxation times sigma to try, in helix periods"""
    adaptation: tuple[float, ...] = (0.5, 1.0, 2.0, 4.0)
    """adaptation times mu to try, in helix periods"""
    threshold: tuple[float, ...] = (0.0, 0.1)
    """switching thresholds to try (units of c*)"""
    polarity: tuple[int, ...] = (1, -1)
    """polarities to try"""
    n_tests: int = 100
    """training starts per environment"""
    seed: int = 0
    """seed of the training starts (must differ from the test seed 1000)"""
    out: str = "results/adaptive_scan.csv"
    """the scan table"""
    smoke: bool = False
    """two combinations, 4 starts, short lifespan (tests)"""


def main(args: Args) -> list[dict]:
    if args.seed == TEST_SEED:
        raise ValueError(f"seed={args.seed} is not allowed: it is the test seed; scan elsewhere")
    n_tests = 4 if args.smoke else args.n_tests
    overlap = set(test_seeds(args.seed, n_tests)) & set(test_seeds(TEST_SEED, 1000))
    if overlap:
        raise ValueError(f"seed={args.seed}: {len(overlap)} starts coincide with test starts")
    combos = list(
        itertools.product(args.relaxation, args.adaptation, args.threshold, args.polarity)
    )
    envs = ENVIRONMENTS
    if args.smoke:
        combos, envs = combos[:2], envs[:2]
    extra = {"t_life": 4.0} if args.smoke else {}
    from tqdm.auto import tqdm

    rows = []
    for sigma, mu, thr, pol in tqdm(combos, desc="adaptive scan", unit="combo"):
        gains = {}
        for case, nt in envs:
            kw = {"case": case, "n_memory": nt, **extra}
            policy = AdaptiveSignalling(
                make_config(**kw), relaxation=sigma, adaptation=mu, threshold=thr, polarity=pol
            )
            gains[f"gain_{case}_NT{nt}"] = evaluate(
                policy, kw, n_tests=n_tests, seed=args.seed
            ).mean
        score = float(np.mean(list(gains.values())))
        rows.append(
            {
                "relaxation": sigma,
                "adaptation": mu,
                "threshold": thr,
                "polarity": pol,
                "score": score,
                **gains,
            }
        )
    rows.sort(key=lambda r: -r["score"])
    write_csv(Path(args.out), rows)
    print(f"AdaptiveSignalling scan: {n_tests} training starts (seed {args.seed}) per environment")
    print(
        f"{'sigma':>6} {'mu':>5} {'thr':>5} {'pol':>4} {'score':>8}  "
        + " ".join(f"{k[5:]:>8}" for k in rows[0] if k.startswith("gain_"))
    )
    for r in rows:
        print(
            f"{r['relaxation']:6.3g} {r['adaptation']:5.3g} {r['threshold']:5.3g} "
            f"{r['polarity']:4d} {r['score']:8.3f}  "
            + " ".join(f"{v:8.3f}" for k, v in r.items() if k.startswith("gain_"))
        )
    b = rows[0]
    print(
        f"best: relaxation={b['relaxation']}, adaptation={b['adaptation']}, "
        f"threshold={b['threshold']}, polarity={b['polarity']} (score {b['score']:.3f})"
    )
    return rows


def cli_main(argv: list[str] | None = None) -> int:
    return cli.run(main, Args, argv)


if __name__ == "__main__":
    raise SystemExit(cli_main())
