"""A learned method of the chemotaxis benchmark that lives in its own package: a random policy.

Register it in your package's pyproject.toml (the entry point's name is the method's name)::

    [project.entry-points."microrobot_chemotaxis.benchmark_methods"]
    random = "random_method:METHOD"

then ``pip install`` your package and run
``python -m microrobot_experiments.benchmark.run --methods shortsighted random``: the benchmark
trains it on every setting and seed with every method's budget, tests it on the same paired
starts and adds its rows to the table, the figure and the leaderboard.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from microrobot_experiments.benchmark.methods import PolicyMethod


class RandomPolicy:
    """Each decision a uniformly random gait from its own seeded generator (SB3's predict)."""

    def __init__(self, n_gaits: int, seed: int) -> None:
        self.n_gaits = n_gaits
        self.rng = np.random.default_rng(seed)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(obs)
        n = obs.shape[0] if obs.ndim == 2 else 1
        actions = self.rng.integers(self.n_gaits, size=n)
        return (actions if obs.ndim == 2 else actions[0]), state


class RandomMethod(PolicyMethod):
    name = "random"

    def learn(self, env_kwargs: dict[str, Any], budget: int, seed: int, run_dir: Path) -> None:
        import gymnasium as gym

        env = gym.make("MicroRobotChemotaxis-v0", **env_kwargs)  # what a real method learns in
        n_gaits = int(env.action_space.n)
        env.close()
        (run_dir / "policy.json").write_text(json.dumps({"n_gaits": n_gaits, "seed": seed}))

    def policy(self, run_dir: Path) -> RandomPolicy:
        saved = json.loads((run_dir / "policy.json").read_text())
        return RandomPolicy(saved["n_gaits"], saved["seed"])


METHOD = RandomMethod()
