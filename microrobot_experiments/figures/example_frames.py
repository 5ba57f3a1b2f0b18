"""The example frames of the docs: the environment's ``rgb_array`` frames of cases I and IV and
the recorded tests of an evaluation, written as PNG.

    python -m microrobot_experiments.figures.example_frames --out docs/img   # shortsighted, seed 0
"""

from __future__ import annotations

import argparse
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from microrobot_env.frames import FRAME_DPI
from microrobot_env.io import atomic_write_bytes
from microrobot_env.trajectory_plots import plot_trajectories


def _save_png(fig_or_frame: Any, path: Path) -> None:
    """Write a figure or an RGB frame to ``path`` as PNG, atomically."""
    buf = io.BytesIO()
    if isinstance(fig_or_frame, np.ndarray):
        from matplotlib.image import imsave

        imsave(buf, fig_or_frame, format="png")
    else:
        fig_or_frame.savefig(buf, format="png", dpi=FRAME_DPI)
    atomic_write_bytes(path, buf.getvalue())


def example_frames(out: Path, seed: int = 0) -> list[Path]:
    """The frames of the docs: cases I and IV with the shortsighted strategy, a few times."""
    import gymnasium as gym

    from microrobot_env.evaluation import evaluate
    from microrobot_env.policies import Shortsighted

    written = []
    for case, steps in (("I", (20, 120, 400)), ("IV", (20, 120, 400))):
        env = gym.make("MicroRobotChemotaxis-v0", case=case, n_memory=4, render_mode="rgb_array")
        policy = Shortsighted(env.unwrapped.config)
        obs, _ = env.reset(seed=seed)
        for k in range(1, max(steps) + 1):
            action, _ = policy.predict(obs)
            obs, *_ = env.step(int(action))
            if k in steps:
                path = out / f"case{case}_step{k:03d}.png"
                _save_png(env.render(), path)
                written.append(path)
        env.close()
    for case in ("I", "IV"):
        kw = dict(case=case, n_memory=4)
        res = evaluate("shortsighted", kw, n_tests=5, seed=seed, record=True, substep_stride=6)
        fig = plot_trajectories(
            res, env_kwargs=kw, title=f"case {case}, shortsighted strategy, 5 paired tests"
        )
        path = out / f"case{case}_evaluate_shortsighted.png"
        _save_png(fig, path)
        written.append(path)
    return written


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Write example frames of MicroRobotChemotaxis-v0.")
    ap.add_argument("--out", type=Path, default=Path("docs/img"))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    for path in example_frames(args.out, args.seed):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
