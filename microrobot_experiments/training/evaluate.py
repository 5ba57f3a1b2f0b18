"""``microrobot-evaluate``: strategies and trained models on paired seeded starts.

    microrobot-evaluate --case IV --n-memory 4 --policy shortsighted alternating
    microrobot-evaluate --model runs/caseIV_NT4_R1_seed0/model.zip --out runs/eval/IV.json --npz

Every policy swims from the same starts (:func:`microrobot_env.evaluation.evaluate`). The
environment options are those of :class:`microrobot_env.EnvSettings`. A trained model is
evaluated in the environment it was trained in: the ``config.json`` of its run folder sets the
environment, and an option on the command line that contradicts it is refused.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from microrobot_env import EnvSettings
from microrobot_env.io import write_json
from microrobot_experiments.core import cli
from microrobot_experiments.core.seeds import TEST_SEED
from microrobot_experiments.training.test_model import (
    check_model,
    run_env_kwargs,
    table_header,
    table_row,
)


@dataclass(frozen=True)
class Args(EnvSettings):
    """Evaluate strategies of MicroRobotChemotaxis-v0 on paired seeded starts."""

    policy: tuple[str, ...] = ("shortsighted", "alternating")
    """reference policies: shortsighted, alternating, random, constant:<gait>"""
    model: tuple[str, ...] = ()
    """trained model .zip files (each run folder's config.json sets the environment)"""
    n_tests: int = 40
    """paired random starts"""
    seed: int = TEST_SEED
    """seed of the paired test starts (the same default in every command)"""
    epsilon: float = 0.0
    """decision randomness during the tests (DecisionNoise)"""
    out: str = ""
    """write a JSON summary here (empty: do not)"""
    npz: bool = False
    """also save trajectories next to --out"""


def model_env_kwargs(model: Path, given: dict[str, Any]) -> dict[str, Any]:
    """The environment of a trained model's run; refuse ``given`` options that contradict it."""
    config = model.parent / "config.json"
    if not model.is_file():
        raise FileNotFoundError(f"model={str(model)!r}: no such file")
    if not config.is_file():
        raise FileNotFoundError(
            f"model={str(model)!r}: no config.json beside it, so its environment is unknown"
        )
    trained = run_env_kwargs(model.parent)
    ref = EnvSettings.from_kwargs(trained)
    clash = {k: (v, getattr(ref, k)) for k, v in given.items() if getattr(ref, k) != v}
    if clash:
        text = ", ".join(f"{k}={a!r} (trained with {b!r})" for k, (a, b) in clash.items())
        raise ValueError(f"model={str(model)!r} was trained in another environment: {text}")
    check_model(model, trained)
    return trained


def main(args: Args) -> dict[str, Any]:
    given = EnvSettings(**{n: getattr(args, n) for n in EnvSettings.names()}).to_kwargs()
    # Every model's environment is read and checked before any model is loaded.
    trained = [model_env_kwargs(path, given) for path in map(Path, args.model)]
    if len({json.dumps(kw, sort_keys=True) for kw in trained}) > 1:
        raise ValueError("model: the models were trained in different environments; give one")
    env_kwargs = trained[0] if trained else given
    models: dict[str, Any] = {}
    for path in map(Path, args.model):
        from microrobot_env.agents import DoubleDQN  # torch only when a model is asked for

        models[path.parent.name or path.stem] = DoubleDQN.load(path, device="cpu")
    cfg = EnvSettings.from_kwargs(env_kwargs).resolve()
    from microrobot_env.evaluation import evaluate, make_policy  # numba: once the values pass

    policies = {name: make_policy(name, cfg, args.seed) for name in args.policy}
    policies.update(models)
    out = Path(args.out) if args.out else None
    summary: dict[str, Any] = {"env_kwargs": env_kwargs, "seed": args.seed, "results": {}}
    written = []
    print(table_header(24))
    for name, pol in policies.items():
        res = evaluate(pol, env_kwargs, args.n_tests, args.seed, args.epsilon, record=args.npz)
        s = res.summary()
        summary["results"][name] = {**s, "gains": res.gains}
        print(table_row(name, s, 24))
        if out is not None and args.npz:
            path = out.with_name(f"{out.stem}_{name.replace(':', '_')}.npz")
            res.save(path)
            written.append(path)
    if out is not None:
        write_json(out, summary)
        written.insert(0, out)
    for path in written:
        print(f"wrote {path}")
    return summary


def cli_main(argv: list[str] | None = None) -> int:
    """Console script ``microrobot-evaluate``."""
    return cli.run(main, Args, argv)


if __name__ == "__main__":
    raise SystemExit(cli_main())
