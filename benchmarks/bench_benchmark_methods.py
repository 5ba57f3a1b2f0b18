"""Training speed of the benchmark's SB3 methods (microrobot_experiments.benchmark.run): decisions
per second on one setting (default case IV, N_T = 4, R1), split into collecting experience
(``collect_rollouts``: the policy's forward passes and the env) and the gradient updates
(``train``), and the projected time of one full-budget run (1600 episodes, 1,516,800 decisions
in case IV, N_T = 4).

    python -m benchmarks.bench_benchmark_methods                # 16 episodes each (1 % budget)
    python -m benchmarks.bench_benchmark_methods --episodes 40 --methods ppo dqn
    python -m benchmarks.bench_benchmark_methods --methods recurrentppo --settings I-2-R1 IV-4-R1
    python -m benchmarks.bench_benchmark_methods --methods recurrentppo ppo --stock
    python -m benchmarks.bench_benchmark_methods --methods dqn qrdqn --stock

Each method trains with the policy the benchmark gives it
(``SB3Method.cheaper`` of ``microrobot_experiments.benchmark.methods``: RecurrentPPO's
``microrobot_env.agents.recurrent.SequenceLstmPolicy``, DQN's and QR-DQN's
``microrobot_env.agents.lean`` policies); ``--stock`` adds, for those methods, a row of the policy
the hyperparameter file names as SB3 or sb3-contrib ships it (RecurrentPPO's updates then loop
over time steps in Python, DQN and QR-DQN walk the module tree at every decision).

Each method trains exactly as a benchmark run does (same hyperparameter file, same vector env,
SB3 logger off), one torch thread. Run with NUMBA_NUM_THREADS=1; results to stdout and
runs/bench_benchmark_methods/results.json.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import torch

from microrobot_env import io as mrio
from microrobot_env.agents.recurrent import SequenceLstmPolicy, episode_start_positions
from microrobot_env.agents.vec_env import MicroRobotChemotaxisSB3VecEnv
from microrobot_experiments.benchmark import run as bm


def _timed(seconds: dict[str, float], key: str, fn):
    """``fn`` that adds its wall time to ``seconds[key]``."""

    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            seconds[key] += time.perf_counter() - t0

    return wrapper


def _count_lstm_passes(policy_cls: type, counts: dict[str, int]):
    """Count the LSTM passes of the gradient updates by where their episode starts are (none,
    only at the first step of a sequence, inside one): sb3-contrib's ``_process_sequence`` loops
    over time steps in Python for the last two, ``SequenceLstmPolicy`` for the last only.
    Returns the original, to put back."""
    original = policy_cls._process_sequence

    def counted(features, lstm_states, episode_starts, lstm):
        if torch.is_grad_enabled():
            counts[episode_start_positions(episode_starts, lstm_states[0].shape[1])] += 1
        return original(features, lstm_states, episode_starts, lstm)

    policy_cls._process_sequence = staticmethod(counted)
    return original


def time_method(method: str, episodes: int, setting: str = "IV-4-R1", stock: bool = False) -> dict:
    """One method's speed; ``stock``: the file's policy as SB3 or sb3-contrib ships it rather than
    the one the benchmark trains (``SB3Method.policy``)."""
    case, nt, reward = bm.parse_setting(setting)
    sb3 = bm.METHODS[method]
    cls = sb3.algorithm_class()
    kwargs, n_envs = sb3.sb3_kwargs(reward)
    policy = kwargs.pop("policy")
    policy = policy if stock else sb3.policy(policy)
    venv = MicroRobotChemotaxisSB3VecEnv(n_envs, **bm.env_kwargs(case, nt, reward))
    model = cls(policy, venv, seed=0, device="cpu", verbose=0, **kwargs)
    seconds = {"collect": 0.0, "train": 0.0}
    model.collect_rollouts = _timed(seconds, "collect", model.collect_rollouts)
    model.train = _timed(seconds, "train", model.train)
    lstm = {"none": 0, "first": 0, "inside": 0}
    policy_cls = type(model.policy)
    recurrent = hasattr(policy_cls, "_process_sequence")  # sb3-contrib's LSTM policies
    original = _count_lstm_passes(policy_cls, lstm) if recurrent else None
    n = bm.budget(case, nt, episodes)
    t0 = time.perf_counter()
    try:
        model.learn(total_timesteps=n)
    finally:
        if recurrent:
            policy_cls._process_sequence = staticmethod(original)
    wall = time.perf_counter() - t0
    full = bm.budget(case, nt, 1600)
    done = int(model.num_timesteps)
    looped = lstm["inside"] + (0 if policy_cls is SequenceLstmPolicy else lstm["first"])
    return {
        "method": method,
        "policy": policy_cls.__name__,
        "stock": stock,
        "setting": setting,
        "decisions": done,
        "wall_s": round(wall, 3),
        "decisions_per_s": round(done / wall, 1),
        "collect_us_per_decision": round(1e6 * seconds["collect"] / done, 1),
        "train_us_per_decision": round(1e6 * seconds["train"] / done, 1),
        "projected_full_run_s": round(full * wall / done, 1),
        "lstm_update_passes_looped": (  # None: no LSTM, or no update within the budget
            looped / sum(lstm.values()) if sum(lstm.values()) else None
        ),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=16)
    p.add_argument("--methods", nargs="+", default=list(bm.METHODS), choices=list(bm.METHODS))
    p.add_argument("--settings", nargs="+", default=["IV-4-R1"], help="e.g. I-2-R1 IV-4-R2")
    p.add_argument(
        "--stock",
        action="store_true",
        help="also time the methods the benchmark trains with another policy (RecurrentPPO, "
        "DQN, QR-DQN) with the file's policy as shipped",
    )
    a = p.parse_args()
    for setting in a.settings:  # a bad setting fails before any training
        try:
            bm.parse_setting(setting)
        except ValueError as err:
            p.error(str(err))
    torch.set_num_threads(1)
    time_method("dqn", 1)  # compile the kernels, import torch's paths, before timing
    runs = []  # each stock row right after its method's, for like machine load
    for setting in a.settings:
        for m in a.methods:
            runs.append((m, setting, False))
            if a.stock and bm.METHODS[m].hyperparameters()["policy"] in bm.METHODS[m].cheaper:
                runs.append((m, setting, True))
    rows = [time_method(m, a.episodes, s, stock) for m, s, stock in runs]
    print(
        f"{'method':>13} {'policy':>26} {'setting':>8} {'decisions':>9} {'wall_s':>7} {'dec/s':>8} "
        f"{'collect us':>10} {'train us':>8} {'full run (s)':>12}"
    )
    for r in rows:
        print(
            f"{r['method']:>13} {r['policy']:>26} {r['setting']:>8} {r['decisions']:9d} "
            f"{r['wall_s']:7.1f} {r['decisions_per_s']:8.0f} {r['collect_us_per_decision']:10.0f} "
            f"{r['train_us_per_decision']:8.0f} {r['projected_full_run_s']:12.0f}"
        )
    for r in rows:
        if r["lstm_update_passes_looped"] is not None:
            looped = 100 * r["lstm_update_passes_looped"]
            print(
                f"{r['method']} ({r['policy']}) {r['setting']}: {looped:.0f} % of the LSTM "
                "passes of the updates loop over time steps in Python"
            )
    for setting in a.settings:
        benchmark_rows = [r for r in rows if r["setting"] == setting and not r["stock"]]
        per_seed = sum(r["projected_full_run_s"] for r in benchmark_rows)
        print(f"all {len(a.methods)} methods, one seed, {setting}: {per_seed / 60:.1f} min")
    out = Path("runs/bench_benchmark_methods")
    out.mkdir(parents=True, exist_ok=True)
    mrio.write_json(
        out / "results.json",
        {"episodes": a.episodes, "machine": platform.platform(), "rows": rows},
    )


if __name__ == "__main__":
    main()
