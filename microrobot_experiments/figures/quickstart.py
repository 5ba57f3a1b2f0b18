"""Quickstart: a short double-DQN training and its test against the reference strategies.

    microrobot-figure quickstart                  # case I, N_T = 4, R1, 300 episodes (minutes)
    microrobot-figure quickstart --episodes 1600  # the paper's length

Trains with the paper protocol (Table III) into ``runs/quickstart_<case>_NT<N_T>_<reward>/``
(TensorBoard events, model.zip, config.json, episodes.csv, checkpoints), then tests the greedy
policy, the shortsighted strategy and the alternating pattern on the same ``n_tests`` paired
starts and prints the table of final gains (also written to ``quickstart.json`` in the run folder).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from microrobot_env import io as mrio
from microrobot_experiments.core import cli
from microrobot_experiments.training import test_model, train


@dataclass
class Args:
    """A short training and its paired test against the reference strategies."""

    case: str = "I"
    """Table II case"""
    n_memory: int = 4
    """N_T"""
    reward: str = "R1"
    """R1 or R2 (R2 needs a 3D case)"""
    episodes: int = 300
    """training episodes (the paper: 1600)"""
    seed: int = 0
    """training seed"""
    n_tests: int = 40
    """paired test starts"""
    runs_dir: str = "runs"
    """where the run folder goes"""
    smoke: bool = False
    """tiny sizes for tests"""


def main(args: Args) -> dict:
    name = f"quickstart_{args.case}_NT{args.n_memory}_{args.reward}"
    targs = train.Args(
        name=name,
        runs_dir=args.runs_dir,
        seed=args.seed,
        episodes=args.episodes,
        case=args.case,
        n_memory=args.n_memory,
        reward=args.reward,
        smoke=args.smoke,
    )
    run = Path(args.runs_dir) / name
    targs = replace(targs, resume=train.has_checkpoint(run))
    if (run / "model.zip").exists():
        print(f"{run} is already trained; testing it (delete the folder to retrain)")
    else:  # resume=True continues an interrupted quickstart from its last checkpoint
        run = Path(train.main(targs))
    n_tests = 3 if args.smoke else args.n_tests
    results = test_model.compare(run, n_tests=n_tests, t_life=5.0 if args.smoke else None)
    summary = test_model.summarise(results)
    test_model.print_table(summary, title=f"\n{name}: final gain on {n_tests} paired starts")
    mrio.write_json(run / "quickstart.json", {"run": str(run), "summary": summary})
    print(f"\nrun folder: {run}  (tensorboard --logdir {run})")
    return summary


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
