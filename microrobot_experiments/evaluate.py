"""``microrobot-evaluate``: strategies and trained models on paired seeded starts.

    microrobot-evaluate --case IV --n-memory 4 --policy shortsighted alternating \\
        --model runs/<run>/model.zip --out runs/eval/IV.json --npz

Every policy swims from the same starts (:func:`microrobot_env.evaluation.evaluate`); a trained
model is loaded with :class:`~microrobot_env.agents.DoubleDQN`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from microrobot_env.evaluation import evaluate, make_policy
from microrobot_env.io import write_json
from microrobot_env.settings import make_config
from microrobot_experiments.test_model import DEFAULT_TEST_SEED


def _parse(argv: Sequence[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(
        prog="microrobot-evaluate",
        description="Evaluate strategies of MicroRobotChemotaxis-v0 on paired seeded starts.",
    )
    ap.add_argument("--case", default="IV", choices=["I", "II", "III", "IV"])
    ap.add_argument("--n-memory", type=int, default=4)
    ap.add_argument("--omega-convention", default="midpoint", choices=["midpoint", "eq5"])
    ap.add_argument("--sensing-noise", type=float, default=0.0)
    ap.add_argument("--motility-noise", type=float, default=0.0)
    ap.add_argument("--epsilon", type=float, default=0.0, help="decision randomness")
    ap.add_argument("--t-life", type=float, default=80.0)
    ap.add_argument(
        "--policy",
        nargs="+",
        default=["shortsighted", "alternating"],
        help="reference policies: shortsighted, alternating, random, constant:<gait>",
    )
    ap.add_argument("--model", nargs="*", default=[], help="trained SB3 model .zip files")
    ap.add_argument("--n-tests", type=int, default=40)
    ap.add_argument(
        "--seed", type=int, default=DEFAULT_TEST_SEED, help="seed of the paired test starts"
    )
    ap.add_argument("--out", type=Path, default=None, help="write a JSON summary here")
    ap.add_argument("--npz", action="store_true", help="also save trajectories next to --out")
    return ap.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point ``microrobot-evaluate``."""
    args = _parse(argv)
    env_kwargs = {
        "case": args.case,
        "n_memory": args.n_memory,
        "omega_convention": args.omega_convention,
        "sensing_noise": args.sensing_noise,
        "motility_noise": args.motility_noise,
        "t_life": args.t_life,
    }
    cfg = make_config(**env_kwargs)
    policies: dict[str, Any] = {name: make_policy(name, cfg, args.seed) for name in args.policy}
    for path in args.model:
        from microrobot_env.agents import DoubleDQN  # torch only when a model is asked for

        policies[Path(path).stem] = DoubleDQN.load(path, device="cpu")
    summary: dict[str, Any] = {"env_kwargs": env_kwargs, "results": {}}
    print(f"{'policy':>16} {'mean':>9} {'sem':>8} {'median':>9} {'frac>0':>7}")
    for name, pol in policies.items():
        res = evaluate(pol, env_kwargs, args.n_tests, args.seed, args.epsilon, record=args.npz)
        s = res.summary()
        summary["results"][name] = {**s, "gains": res.gains}
        print(
            f"{name:>16} {s['mean']:9.3f} {s['sem']:8.3f} {s['median']:9.3f} "
            f"{s['frac_positive']:7.2f}"
        )
        if args.out is not None and args.npz:
            res.save(args.out.with_name(f"{args.out.stem}_{name.replace(':', '_')}.npz"))
    if args.out is not None:
        write_json(args.out, summary)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
