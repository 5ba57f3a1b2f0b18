"""Run N environment steps (case IV, N_T = 4): the workload for instruction counts.

    PY=$(python -c 'import sys; print(sys.executable)')
    for n in 500 20500; do OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=1 \\
        valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.$n \\
        $PY benchmarks/env_steps.py $n; done

Instructions per step = (Ir(20500) - Ir(500)) / 20000, independent of the machine's load (run it
once first so that numba's cache is warm).
"""

import sys

import gymnasium as gym

import microrobot_env  # noqa: F401  (registers the env)

env = gym.make("MicroRobotChemotaxis-v0", case="IV", n_memory=4)
env.reset(seed=0)
for k in range(int(sys.argv[1]) if len(sys.argv) > 1 else 1000):
    _, _, _, truncated, _ = env.step(k & 1)
    if truncated:
        env.reset()
