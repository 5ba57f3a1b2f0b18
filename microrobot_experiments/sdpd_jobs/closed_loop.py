"""Closing the loop: chemotaxis on gaits measured by this project's own SDPD runs.

    microrobot-sdpd closed-loop                      # shipped bulk table, R1 and R2
    microrobot-sdpd closed-loop --episodes 1600      # the paper's training length

Two rows of a gait table (default `microrobot_env/data/sdpd_gaits_bulk.json`, frequencies 0.6
and 1.2) are converted to the environment's units (`microrobot_env.gait_table`, scale 'match':
mean curvature 6.5 and mean speed 2.0 as in Table II, the measured ratios between the rows and
tau / kappa kept). For each reward (R1, Eq. 16; R2, Eq. 17, 3D only) a double-DQN agent is
trained with the paper's protocol (Table III, `microrobot_experiments.training.train.agent_kwargs`)
and
tested on 40 paired random starts against the shortsighted strategy (Algorithm 1), the alternating
pattern, random and constant gaits (`microrobot_env.evaluation`). If the training code is not
importable, only the reference strategies are evaluated (and the result says so).

Writes runs/<name>/results.json (gaits, steering step, per-strategy gains: mean, s.e., median,
fraction > 0) and tests.csv.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from microrobot_env import io as mrio
from microrobot_experiments.core import cli, provenance


@dataclass
class Args:
    """Train and test the chemotaxis agent on SDPD-derived gaits."""

    table: str = "microrobot_env/data/sdpd_gaits_bulk.json"
    """gait table (JSON) written by microrobot_experiments.sdpd_jobs.gait_table"""
    omegas: tuple[float, ...] = (0.6, 1.2)
    """frequencies (rows of the table) that become the robot's gaits"""
    scale: str = "match"
    """SDPD -> env units: match (Table II means) or physical (5 um per length, 20 Hz at omega 1)"""
    rewards: tuple[str, ...] = ("R1", "R2")
    """rewards to train with (R2 needs non-planar gaits)"""
    n_memory: int = 4
    """N_T, memory length"""
    episodes: int = 400
    """training episodes per reward (the paper: 1600)"""
    seed: int = 0
    """agent seed"""
    test_seed: int = 12345
    """seed of the 40 paired test starts"""
    n_tests: int = 40
    """test swimmers per strategy (the paper's protocol: 40)"""
    name: str = "sdpd_closed_loop"
    """run folder under runs_dir"""
    runs_dir: str = "runs"
    """parent folder of the run folders"""
    smoke: bool = False
    """seconds-long check: 2 episodes of 2 s, 4 tests"""
    progress: bool = False
    """show a progress bar while training"""


def _strategy_row(name: str, res: Any) -> dict[str, Any]:
    s = res.summary()
    return {
        "strategy": name,
        "mean": s["mean"],
        "sem": s["sem"],
        "median": s["median"],
        "frac_positive": s["frac_positive"],
        "n_tests": s["n_tests"],
    }


def main(args: Args) -> dict[str, Any]:
    from microrobot_env.evaluation import evaluate
    from microrobot_env.gait_table import gaits_from_table, load_gait_table
    from microrobot_env.gaits import as_gaits, helix_angle, steering_step

    t_life = 80.0
    if args.smoke:
        args.episodes, args.n_tests, t_life = 2, 4, 2.0
    table = load_gait_table(args.table)
    gaits = [tuple(g) for g in gaits_from_table(table, args.omegas, scale=args.scale)]
    gs = as_gaits(gaits)
    planar = all(g.tau == 0 for g in gs)
    out: dict[str, Any] = {
        "args": asdict(args),
        "table": {
            "path": args.table,
            "preset": table.meta.get("preset"),
            "commit": table.meta.get("commit"),
        },
        "sdpd_rows": [table.row(w) for w in args.omegas],
        "gaits_env_units": gaits,
        "helix": [
            {"radius": g.radius, "pitch": g.pitch, "theta0_deg": math.degrees(helix_angle(g))}
            for g in gs
        ],
        "steering_step_deg": steering_step(gs[0], gs[1]),
        "results": {},
    }
    try:
        from microrobot_env.agents import DoubleDQN
        from microrobot_experiments.training import train
    except ImportError as err:  # the training helper's code is optional here
        train, DoubleDQN = None, None
        out["training"] = f"not available ({err}); reference strategies only"
    rows = []
    for reward in args.rewards:
        if reward == "R2" and planar:
            out["results"][reward] = "skipped: R2 needs non-planar gaits"
            continue
        env_kw = {"gaits": gaits, "n_memory": args.n_memory, "reward": reward, "t_life": t_life}
        res: dict[str, Any] = {}
        if train is not None:
            import gymnasium as gym
            import torch as th

            import microrobot_env  # noqa: F401  (registers the env)

            th.set_num_threads(1)
            targs = train.Args(reward=reward, n_memory=args.n_memory, seed=args.seed)
            env = gym.make("MicroRobotChemotaxis-v0", **env_kw)
            model = DoubleDQN(env=env, seed=args.seed, **train.agent_kwargs(targs))
            t0 = time.perf_counter()
            model.learn_episodes(args.episodes)
            res["train_wall_s"] = time.perf_counter() - t0
            run = Path(args.runs_dir) / args.name
            run.mkdir(parents=True, exist_ok=True)
            import io  # the model is written whole to a unique temporary name, then renamed

            buf = io.BytesIO()
            model.save(buf)
            mrio.atomic_write_bytes(run / f"model_{reward}.zip", buf.getvalue())
            r = evaluate(model, env_kw, n_tests=args.n_tests, seed=args.test_seed)
            res["DRL"] = _strategy_row("DRL", r)
            env.close()
        for name in ("shortsighted", "alternating", "random", "constant:0", "constant:1"):
            r = evaluate(name, env_kw, n_tests=args.n_tests, seed=args.test_seed)
            res[name] = _strategy_row(name, r)
        out["results"][reward] = res
        for v in res.values():
            if isinstance(v, dict):
                rows.append({"reward": reward, **v})
    run = Path(args.runs_dir) / (args.name + ("_smoke" if args.smoke else ""))
    out["git"] = provenance.commit_record()
    mrio.write_json(run / "results.json", out)
    mrio.write_csv(run / "tests.csv", rows)
    for r in rows:
        print(
            f"{r['reward']} {r['strategy']:>13}: dc = {r['mean']:7.3f} +- {r['sem']:.3f} "
            f"(median {r['median']:.3f}, {100 * r['frac_positive']:.0f}% > 0)"
        )
    return out


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
