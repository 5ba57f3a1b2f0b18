"""Decisions per second of the native vector env against Gymnasium's SyncVectorEnv, and SB3.

    NUMBA_NUM_THREADS=1 python -m benchmarks.bench_vector            # envs 1 16 256 1024
    NUMBA_NUM_THREADS=1 python -m benchmarks.bench_vector --sb3      # also the SB3 comparison

Case IV, N_T = 4 (42 substeps per decision). Every run steps ``--steps`` times with random
actions drawn beforehand, after an untimed ``reset(seed=0)``; 1000 steps cross the automatic
reset of every sub-environment (an episode is 948 steps), which is inside the timing. Each
number is the median of ``--repeats`` timed runs after a warm-up run, in wall-clock time or,
with ``--cpu-time``, in CPU time of this process (what one core spent, whatever else runs).

``--sb3`` compares, at ``--sb3-envs`` environments, :class:`MicroRobotChemotaxisSB3VecEnv` with
SB3's ``DummyVecEnv`` of ``gym.make`` environments (SB3's own synchronous vectorisation; SB3 has
no adapter for a Gymnasium ``VectorEnv``): stepping with random actions; one PPO rollout of
``--ppo-steps`` timesteps alone (policy forward passes and env steps); ``PPO.learn`` and
``A2C.learn`` for ``--ppo-steps`` timesteps (gradient steps included). Torch runs on one thread.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import gymnasium as gym
import numba
import numpy as np

import microrobot_env  # noqa: F401  (registers the env)

ENV_ID = "MicroRobotChemotaxis-v0"
SB3_REF = "DummyVecEnv(gym.make)"


def median_time(fn, repeats: int, setup=None) -> float:
    """Median seconds of ``fn()`` after a warm-up call, each run after an untimed ``setup()``:
    wall clock, or with ``--cpu-time`` the CPU time of this process (what one core spent,
    whatever else shares the machine)."""
    times = []
    for k in range(repeats + 1):  # run 0 is the warm-up (JIT, caches)
        if setup is not None:
            setup()
        t0 = CLOCK()
        fn()
        if k:
            times.append(CLOCK() - t0)
    return statistics.median(times)


CLOCK = time.perf_counter


def gym_rate(mode: str, m: int, steps: int, repeats: int, kw: dict) -> float:
    env = gym.make_vec(ENV_ID, m, vectorization_mode=mode, **kw)
    actions = np.random.default_rng(0).integers(2, size=(steps, m))

    def run():
        for k in range(steps):
            env.step(actions[k])

    rate = m * steps / median_time(run, repeats, setup=lambda: env.reset(seed=0))
    env.close()
    return rate


def kernel_rates(m: int, decisions: int, repeats: int, kw: dict) -> dict[str, float]:
    """Decisions/s of the bare kernels on m swimmers: the lane kernel and the swimmer loop of
    kinematics.batch_decision_step (one thread: its prange loop runs serially)."""
    from gymnasium.utils import seeding

    from microrobot_env import kinematics as kin
    from microrobot_env.engine import reset_swimmer
    from microrobot_env.lanes import batch_decision_step_lanes
    from microrobot_env.settings import make_config

    cfg = make_config(**kw)
    states = [reset_swimmer(seeding.np_random(i)[0], cfg) for i in range(m)]
    f, w, o = (np.stack([getattr(st, k) for st in states]) for k in ("frame", "work", "obs"))
    acts = np.random.default_rng(0).integers(2, size=(decisions, m))
    errs, noise, traj, p = np.zeros(m), np.zeros((m, 0, 2)), np.zeros((m, 0, 3)), cfg.kernel_params

    def lanes():
        for k in range(decisions):
            batch_decision_step_lanes(f, w, o, p, acts[k], errs)

    def loop():
        for k in range(decisions):
            kin.batch_decision_step(f, w, o, p, acts[k], noise, errs, traj, 1)

    return {
        "lanes.batch_decision_step_lanes": m * decisions / median_time(lanes, repeats),
        "kinematics.batch_decision_step": m * decisions / median_time(loop, repeats),
    }


def sb3_rates(m: int, steps: int, ppo_steps: int, repeats: int, kw: dict) -> dict[str, float]:
    """Steps/s of SB3 work on the adapter and on DummyVecEnv: random stepping, PPO's rollout
    collection alone (policy forward passes + env steps), PPO.learn and A2C.learn."""
    import torch
    from stable_baselines3 import A2C, PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from microrobot_env.agents.vec_env import MicroRobotChemotaxisSB3VecEnv

    torch.set_num_threads(1)
    makers = {
        "MicroRobotChemotaxisSB3VecEnv": lambda: MicroRobotChemotaxisSB3VecEnv(m, **kw),
        SB3_REF: lambda: DummyVecEnv([lambda: gym.make(ENV_ID, **kw)] * m),
    }
    actions = np.random.default_rng(0).integers(2, size=(steps, m))
    n_steps = max(1, ppo_steps // m)
    out = {}
    for name, make in makers.items():
        env = make()

        def run(env=env):
            for k in range(steps):
                env.step(actions[k])

        def setup(env=env):
            env.seed(0)
            env.reset()

        out[f"step {name}"] = m * steps / median_time(run, repeats, setup)

        ppo = PPO("MlpPolicy", env, n_steps=n_steps, batch_size=256, seed=0, device="cpu")
        ppo._setup_learn(n_steps * m, None)

        def collect(ppo=ppo, env=env):
            ppo.rollout_buffer.reset()
            ppo.collect_rollouts(env, ppo._init_callback(None), ppo.rollout_buffer, n_steps)

        out[f"PPO rollout collection {name}"] = n_steps * m / median_time(collect, repeats)

        def learn_ppo(env=env):
            PPO("MlpPolicy", env, n_steps=n_steps, batch_size=256, seed=0, device="cpu").learn(
                n_steps * m
            )

        out[f"PPO.learn {name}"] = n_steps * m / median_time(learn_ppo, repeats)

        def learn_a2c(env=env):
            A2C("MlpPolicy", env, seed=0, device="cpu").learn(n_steps * m)

        out[f"A2C.learn {name}"] = n_steps * m / median_time(learn_a2c, repeats)
        env.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, nargs="+", default=[1, 16, 256, 1024])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--sync-steps", type=int, default=1000, help="steps of the SyncVectorEnv")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--sb3", action="store_true")
    ap.add_argument("--sb3-envs", type=int, nargs="+", default=[16, 128])
    ap.add_argument("--ppo-steps", type=int, default=16384)
    ap.add_argument("--kernel-envs", type=int, default=256, help="swimmers of the kernel rows")
    ap.add_argument("--cpu-time", action="store_true", help="time with process CPU time")
    args = ap.parse_args()
    global CLOCK
    CLOCK = time.process_time if args.cpu_time else time.perf_counter
    load = os.getloadavg()
    kw = dict(case="IV", n_memory=4)
    print(
        f"case IV, N_T=4, numba threads={numba.get_num_threads()}, "
        f"{args.steps} steps per run (sync: {args.sync_steps}), median of {args.repeats}, "
        f"{'CPU' if args.cpu_time else 'wall'} time, load average {load[0]:.2f} at start"
    )
    print("| envs | native vector env, decisions/s | SyncVectorEnv, decisions/s | speed-up |")
    print("| --- | --- | --- | --- |")
    for m in args.envs:
        ours = gym_rate("vector_entry_point", m, args.steps, args.repeats, kw)
        sync = gym_rate("sync", m, args.sync_steps, args.repeats, kw)
        print(f"| {m} | {ours:,.0f} | {sync:,.0f} | {ours / sync:.1f}x |", flush=True)
    print(f"\nbare kernels, {args.kernel_envs} swimmers, 300 decisions each run")
    print("| kernel | decisions/s |")
    print("| --- | --- |")
    for name, rate in kernel_rates(args.kernel_envs, 300, args.repeats, kw).items():
        print(f"| {name} | {rate:,.0f} |", flush=True)
    if args.sb3:
        names = ("MicroRobotChemotaxisSB3VecEnv", SB3_REF)
        whats = ("step", "PPO rollout collection", "PPO.learn", "A2C.learn")
        print(f"\nSB3 ({args.steps} random steps; PPO/A2C {args.ppo_steps} timesteps), steps/s")
        print(f"| envs | measurement | {names[0]} | {names[1]} | speed-up |")
        print("| --- | --- | --- | --- | --- |")
        for m in args.sb3_envs:
            rates = sb3_rates(m, args.steps, args.ppo_steps, args.repeats, kw)
            for what in whats:
                ours, ref = (rates[f"{what} {n}"] for n in names)
                print(
                    f"| {m} | {what} | {ours:,.0f} | {ref:,.0f} | {ours / ref:.1f}x |", flush=True
                )
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
