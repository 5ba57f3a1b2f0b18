"""Kill-and-resume trials of ``microrobot-train``: interrupted runs must end bit-identical to an
uninterrupted one with the same seed.

Each trial starts a small training as a subprocess, sends it SIGKILL or SIGINT at a random moment
(one to three times), resumes it each time with ``--resume``, and compares the result with a
reference run: every column of ``episodes.csv`` but the wall time, and the final model's
online and target network weights, optimiser state, counters and random generator, and the final
replay buffer, all compared for exact equality.

    python tools/kill_resume_trials.py --trials 6 --episodes 150 --out /tmp/kill_trials
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def train_cmd(runs: Path, name: str, episodes: int, seed: int, resume: bool) -> list[str]:
    cmd = [
        sys.executable,
        "-m",
        "microrobot_experiments.training.train",
        "--runs-dir",
        str(runs),
        "--name",
        name,
        "--t-life",
        "2.0",
        "--episodes",
        str(episodes),
        "--checkpoint-every",
        "7",
        "--seed",
        str(seed),
        "--no-progress",
    ]
    return cmd + (["--resume"] if resume else [])


def env() -> dict[str, str]:
    e = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    e["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), e.get("PYTHONPATH")]))
    return e


def rows(run: Path) -> list[list[str]]:
    lines = (run / "episodes.csv").read_text().splitlines()
    return [line.rsplit(",", 1)[0].split(",") for line in lines]  # wall_s dropped


def has_ckpt(run: Path) -> bool:
    return bool(checkpoints(run))


def model_state(run: Path, episodes: int) -> dict:
    import numpy as np

    from microrobot_env.agents import DoubleDQN

    m = DoubleDQN.load(run / "model.zip", device="cpu")
    m.load_replay_buffer(run / "checkpoints" / f"episode_{episodes:05d}_buffer.pkl")
    buf = m.replay_buffer
    n = buf.size()
    return {
        "q_net": {k: v.clone() for k, v in m.q_net.state_dict().items()},
        "q_net_target": {k: v.clone() for k, v in m.q_net_target.state_dict().items()},
        "optimizer": m.policy.optimizer.state_dict(),
        "counters": (m.n_episodes, m.num_timesteps, m._n_updates, m.n_target_copies),
        "rng": json.dumps(m.rng.bit_generator.state, sort_keys=True, default=str),
        "buffer": [
            np.array(getattr(buf, k)[:n])
            for k in ("observations", "next_observations", "actions", "rewards", "dones")
        ],
    }


def same_state(a: dict, b: dict) -> list[str]:
    import numpy as np
    import torch as th

    bad = []
    for net in ("q_net", "q_net_target"):
        if a[net].keys() != b[net].keys() or not all(
            th.equal(a[net][k], b[net][k]) for k in a[net]
        ):
            bad.append(net)
    oa, ob = a["optimizer"], b["optimizer"]
    if oa["param_groups"] != ob["param_groups"]:
        bad.append("optimizer param_groups")
    for k in oa["state"]:
        for key, v in oa["state"][k].items():
            w = ob["state"][k][key]
            if not (th.equal(v, w) if isinstance(v, th.Tensor) else v == w):
                bad.append(f"optimizer state {k}.{key}")
    if a["counters"] != b["counters"]:
        bad.append(f"counters {a['counters']} != {b['counters']}")
    if a["rng"] != b["rng"]:
        bad.append("rng")
    if not all(np.array_equal(x, y) for x, y in zip(a["buffer"], b["buffer"], strict=True)):
        bad.append("replay buffer")
    return bad


def n_rows(run: Path) -> int:
    try:
        return max(0, len((run / "episodes.csv").read_text().splitlines()) - 1)
    except OSError:
        return 0


def interrupt(cmd: list[str], run: Path, sig: int, delay: float) -> dict:
    """Run ``cmd``; ``delay`` s after it holds the lock and writes a new row, send ``sig``."""
    p = subprocess.Popen(
        cmd, env=env(), cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    r0 = n_rows(run)  # rows of the previous attempt (a resumed run cuts back, then passes them)
    lock, t0 = run / ".lock", time.monotonic()
    while p.poll() is None and time.monotonic() - t0 < 120:
        try:
            if f"pid={p.pid} " in lock.read_text():
                break
        except OSError:
            pass
        time.sleep(0.01)
    while p.poll() is None and n_rows(run) <= r0 and time.monotonic() - t0 < 120:
        time.sleep(0.005)  # a new row: set-up, loading and compilation done
    time.sleep(delay)
    at = n_rows(run)
    sent = p.poll() is None
    if sent:
        p.send_signal(sig)
    out, err = p.communicate(timeout=300)
    return {
        "signal": signal.Signals(sig).name if sent else "none (finished first)",
        "delay_s": round(delay, 3),
        "rows_at_signal": at,
        "rc": p.returncode,
        "stderr_last_line": err.strip().splitlines()[-1] if err.strip() else "",
        "traceback": "Traceback" in err,
        "last_checkpoints": [e for e, _ in checkpoints(run)][-2:],
    }


def checkpoints(run: Path) -> list[tuple[int, Path]]:
    return sorted(
        (int(q.stem.split("_")[1]), q) for q in (run / "checkpoints").glob("episode_*[0-9].zip")
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=6)
    ap.add_argument("--episodes", type=int, default=150)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--out", default="/tmp/kill_resume_trials")
    ap.add_argument("--rng", type=int, default=2026)
    ap.add_argument(
        "--signals", nargs="+", default=["KILL", "INT"], choices=["KILL", "INT", "TERM"]
    )
    a = ap.parse_args()
    out = Path(a.out)
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    rng = random.Random(a.rng)
    subprocess.run(
        train_cmd(out, "ref", a.episodes, a.seed, False),
        env=env(),
        cwd=REPO,
        check=True,
        capture_output=True,
    )
    ref_rows, ref_state = rows(out / "ref"), model_state(out / "ref", a.episodes)
    wall = json.loads((out / "ref" / "summary.json").read_text())["wall_s"]
    report, ok_all = [], True
    for t in range(a.trials):
        name = f"trial{t}"
        run = out / name
        events: list[dict] = []
        for _ in range(rng.randint(1, 3)):
            sig = rng.choice([getattr(signal, f"SIG{x}") for x in a.signals])
            cmd = train_cmd(out, name, a.episodes, a.seed, has_ckpt(run))
            events.append(interrupt(cmd, run, sig, rng.uniform(0.0, 0.8 * wall)))
            if (run / "summary.json").is_file():  # it finished before (or despite) the signal
                break
        fin = None
        if not (run / "summary.json").is_file():
            fin = subprocess.run(
                train_cmd(out, name, a.episodes, a.seed, has_ckpt(run)),
                env=env(),
                cwd=REPO,
                capture_output=True,
                text=True,
            )
        bad = []
        if fin is not None and fin.returncode != 0:
            bad.append(f"final rc {fin.returncode}: {fin.stderr[-300:]}")
        if not bad:
            if rows(run) != ref_rows:
                bad.append("episodes.csv differs")
            bad += same_state(ref_state, model_state(run, a.episodes))
        ok_all &= not bad
        resumed = [x for x in (fin.stdout if fin else "").splitlines() if x.startswith("resuming")]
        report.append(
            {
                "trial": t,
                "events": events,
                "final_resume": resumed,
                "identical": not bad,
                "differences": bad,
            }
        )
        print(json.dumps(report[-1]), flush=True)
    (out / "report.json").write_text(json.dumps(report, indent=1) + "\n")
    print(
        f"{sum(r['identical'] for r in report)}/{len(report)} trials bit-identical to the "
        f"uninterrupted run ({a.episodes} episodes, seed {a.seed})"
    )
    return 0 if ok_all else 1


if __name__ == "__main__":
    raise SystemExit(main())
