"""Speed of the environment's frames: ``rgb_array`` per frame, and RecordVideo of one episode.

    python benchmarks/bench_rendering.py              # case IV, N_T = 4, shortsighted, seed 0
    python benchmarks/bench_rendering.py --case I --no-video

Renders every frame of one episode (948 decisions in case IV) and prints the medians and means of
the wall and CPU time per frame, the frame rate they give, and how many frames were drawn in full
(the others are blitted onto the saved picture). Every ``--every``-th frame is also drawn by a
fresh figure, as the renderer before the persistent figure did, in turn with the blitted one, so
that the ratio of the two holds on a loaded machine. Then ``gymnasium.wrappers.RecordVideo``
records one whole episode (needs moviepy, the ``video`` extra) and the wall time is printed,
split into stepping with frames and writing the mp4 (CPU of this process and of ffmpeg).
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import gymnasium as gym

import microrobot_env  # noqa: F401  (registers the env)
from microrobot_env.frames import SwimView
from microrobot_env.policies import Shortsighted


def timed(fn):
    w, c = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w, time.process_time() - c


def frames(case: str, n_memory: int, seed: int, every: int) -> None:
    env = gym.make("MicroRobotChemotaxis-v0", case=case, n_memory=n_memory, render_mode="rgb_array")
    policy = Shortsighted(env.unwrapped.config)
    obs, _ = env.reset(seed=seed)
    env.render()
    blit, fresh, done, k = [], [], False, 0
    while not done:
        obs, _, _, done, _ = env.step(int(policy.predict(obs)[0]))
        blit.append(timed(env.render))
        k += 1
        if every and k % every == 0:
            fresh.append(timed(lambda: SwimView().frame(env.unwrapped)))
    view = env.unwrapped._path.view
    print(
        f"case {case}, N_T = {n_memory}: {len(blit)} frames of {view.fig.canvas.get_width_height()}"
    )
    for name, times in (("persistent figure", blit), ("fresh figure", fresh)):
        if not times:
            continue
        wall, cpu = [1e3 * t[0] for t in times], [1e3 * t[1] for t in times]
        print(
            f"  {name:18s} per frame: wall median {statistics.median(wall):6.1f} ms, mean "
            f"{statistics.fmean(wall):6.1f} ms; CPU median {statistics.median(cpu):6.1f} ms, "
            f"mean {statistics.fmean(cpu):6.1f} ms ({1e3 * len(cpu) / sum(cpu):.1f}/s of CPU)"
        )
    print(f"  drawn in full: {view.full_draws} of {len(blit) + 1} frames")


def video(case: str, n_memory: int, seed: int) -> None:
    with tempfile.TemporaryDirectory() as folder:
        env = gym.wrappers.RecordVideo(
            gym.make(
                "MicroRobotChemotaxis-v0", case=case, n_memory=n_memory, render_mode="rgb_array"
            ),
            folder,
            episode_trigger=lambda e: True,
            disable_logger=True,
        )
        t0, c0 = time.perf_counter(), os.times()
        env.reset(seed=seed)
        done, n = False, 0
        while not done:
            _, _, _, done, _ = env.step(n % 2)
            n += 1
        t1 = time.perf_counter()
        env.close()  # writes the mp4
        t2, c2 = time.perf_counter(), os.times()
        mp4 = next(Path(folder).glob("*.mp4"))
        print(
            f"RecordVideo, one episode of {n} decisions: {t2 - t0:.1f} s wall ({t1 - t0:.1f} s "
            f"stepping and rendering, {t2 - t1:.1f} s writing {mp4.stat().st_size / 1e6:.1f} MB);"
            f" CPU {c2.user + c2.system - c0.user - c0.system:.1f} s here, "
            f"{c2.children_user + c2.children_system - c0.children_user - c0.children_system:.1f}"
            " s in ffmpeg"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="IV")
    ap.add_argument("--n-memory", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--every", type=int, default=10, help="time a fresh figure every so many")
    ap.add_argument("--video", action=argparse.BooleanOptionalAction, default=True)
    args = ap.parse_args()
    frames(args.case, args.n_memory, args.seed, args.every)
    if args.video:
        video(args.case, args.n_memory, args.seed)


if __name__ == "__main__":
    main()
