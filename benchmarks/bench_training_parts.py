"""The pieces of a paper-protocol training step, each against the code path it replaced.

- `forward`: the greedy gait of one observation, `mlp.greedy_gait` (certified: vectorised tanh
  with an error bound) against `mlp.greedy_gait_exact` (libm tanh), on a paper network after
  30 training episodes, 20,000 random observations, ten passes each;
- `adam`: one Adam step on the 4 x 32 network, multi-tensor (`foreach=True`, the default of
  `DoubleDQN`) against the per-tensor loop;
- `q_values`: one forward pass of the online network on a batch of 128 (no gradient),
  `agents.dqn.agent.q_values` against the module's own `forward`.

Each pair alternates three times in one process; CPU time per call, medians printed.

    NUMBA_NUM_THREADS=1 python -m benchmarks.bench_training_parts
"""

from __future__ import annotations

import statistics
import time

import gymnasium as gym
import numpy as np
import torch as th
from numba import njit

import microrobot_env  # noqa: F401
from microrobot_env.agents import DoubleDQN, paper_protocol
from microrobot_env.agents.dqn.agent import q_values
from microrobot_env.agents.dqn.episode_kernel import kernel_net
from microrobot_env.mlp import greedy_gait, greedy_gait_exact


@njit(cache=True)
def _gaits(obs, net, reps, exact):  # pragma: no cover - compiled
    params_t, layout, acts, h, s, k, norms = net
    total = 0
    for _ in range(reps):
        for o in range(obs.shape[0]):
            if exact:
                total += greedy_gait_exact(obs[o], params_t, layout, acts, h, s)
            else:
                total += greedy_gait(obs[o], params_t, layout, acts, h, s, k, norms)
    return total


def _per_call(f, n: int) -> float:
    t0 = time.process_time()
    for _ in range(n):
        f()
    return (time.process_time() - t0) / n * 1e6


def main() -> None:
    th.set_num_threads(1)
    env = gym.make("MicroRobotChemotaxis-v0", case="IV", n_memory=4, reward="R1")
    model = DoubleDQN(env=env, seed=0, **paper_protocol("R1"))
    model.learn_episodes(30)
    net = kernel_net(model.q_net)
    obs = np.random.default_rng(2).normal(size=(20_000, 8))
    assert _gaits(obs, net, 1, True) == _gaits(obs, net, 1, False)  # the same gaits
    opt = model.policy.optimizer
    batch = th.from_numpy(np.random.default_rng(3).normal(size=(128, 8)).astype(np.float32))
    model.train(1)  # Adam's state exists

    def adam(foreach: bool) -> float:
        for group in opt.param_groups:
            group["foreach"] = foreach
        return _per_call(opt.step, 300)

    def forward(plain: bool) -> float:
        with th.no_grad():
            if plain:
                return _per_call(lambda: q_values(model.q_net, batch), 2000)
            return _per_call(lambda: model.q_net(batch), 2000)

    def gait(exact: bool) -> float:
        t0 = time.process_time()
        _gaits(obs, net, 10, exact)
        return (time.process_time() - t0) / (10 * len(obs)) * 1e6

    pairs = {  # name: (this code, the path it replaced)
        "forward (us per decision)": (lambda: gait(False), lambda: gait(True)),
        "adam (us per step)": (lambda: adam(True), lambda: adam(False)),
        "q_values (us per batch of 128)": (lambda: forward(True), lambda: forward(False)),
    }
    for name, (now, before) in pairs.items():
        new, old = [], []
        for _ in range(3):
            new.append(now())
            old.append(before())
        runs = f"new {[round(x, 1) for x in new]}, before {[round(x, 1) for x in old]}"
        medians = f"new {statistics.median(new):.3g}, before {statistics.median(old):.3g}"
        print(f"{name}: {medians} ({runs})")


if __name__ == "__main__":
    main()
