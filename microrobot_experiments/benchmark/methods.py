"""The learned methods of the chemotaxis benchmark (:mod:`microrobot_experiments.benchmark.run`):
each SB3 or sb3-contrib algorithm is one :class:`SB3Method` (its hyperparameters, ``train`` and
``act``) in :data:`METHODS`; the settings and the shared budget; the sweep task
``benchmark_train`` that trains one of them and tests it on the paired starts; and what is left to
train (:func:`projection`)."""

from __future__ import annotations

import importlib
import shutil
import statistics
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

from microrobot_env import io as mrio
from microrobot_experiments.benchmark.settings import (
    SMOKE_EPISODES,
    SMOKE_TESTS,
    budget,
    env_kwargs,
    parse_setting,
    variant_changes,
)
from microrobot_experiments.benchmark.user_methods import registered
from microrobot_experiments.core.identity import RunKey
from microrobot_experiments.core.seeds import TEST_SEED
from microrobot_experiments.training.zoo import HYPERPARAMS

REPO = Path(__file__).resolve().parents[2]
ENV_ID = "MicroRobotChemotaxis-v0"

FIXED = ("shortsighted", "alternating", "adaptive")
"""Strategies that are not trained (evaluated once per setting)."""
PAPER = "double_dqn"
"""The paper's double DQN (microrobot-train)."""

ON_POLICY_SMOKE = {"n_envs": 2, "n_steps": 16}
"""Smoke sizes of the on-policy methods (a rollout fits the tiny budget)."""


def _linear(start: float):
    def schedule(progress_remaining: float) -> float:
        return progress_remaining * start

    return schedule


def run_name(
    method: str, case: str, n_memory: int, reward: str, seed: int, variant: str = ""
) -> str:
    """The run folder of ``method`` in a setting and its ``variant`` (the paper's double DQN:
    the shared run)."""
    prefix = "" if method == PAPER else method
    return RunKey(case, n_memory, reward, seed, prefix, variant=variant).name


def test_file(run_dir: Path, test_seed: int) -> Path:
    return Path(run_dir) / f"test_seed{test_seed}.json"


test_file.__test__ = False  # type: ignore[attr-defined]  # not a pytest test


class RunParams(NamedTuple):
    """The setting, seed and sizes of one benchmark run, from the sweep task's parameters (the
    smoke sizes replace the budget and the tests at smoke size); the setting is checked.
    ``variant``: one change of the setting's environment (:mod:`.settings`; '' none)."""

    case: str
    n_memory: int
    reward: str
    seed: int
    smoke: bool
    episodes: int
    n_tests: int
    test_seed: int
    variant: str = ""

    @classmethod
    def of(cls, params: Mapping[str, Any]) -> RunParams:
        case, nt, reward = params["case"], int(params["n_memory"]), params["reward"]
        parse_setting(f"{case}-{nt}-{reward}")
        variant = str(params.get("variant", ""))
        variant_changes(variant)  # checked before any work
        smoke = bool(params["smoke"])
        return cls(
            case, nt, reward, int(params["seed"]), smoke,
            SMOKE_EPISODES if smoke else int(params["episodes"]),
            SMOKE_TESTS if smoke else int(params["n_tests"]), int(params["test_seed"]), variant,
        )  # fmt: skip

    def env_kwargs(self) -> dict[str, Any]:
        return env_kwargs(self.case, self.n_memory, self.reward, self.smoke, self.variant)

    @property
    def epsilon(self) -> float:
        """The variant's decision noise (0: none)."""
        return variant_changes(self.variant).epsilon

    def budget(self) -> int:
        return budget(self.case, self.n_memory, self.episodes, self.smoke, self.variant)

    def record(self) -> dict[str, Any]:
        """What a run's summary.json says of its setting and size."""
        keys = ("case", "n_memory", "reward", "seed", "episodes", "smoke")
        out = {k: getattr(self, k) for k in keys}
        return {**out, "variant": self.variant} if self.variant else out


def record_tests(policy: Any, run: RunParams, run_dir: Path) -> Any:
    """Test ``policy`` on the run's paired starts and write ``test_seed<s>.json`` (the gains the
    table reads); returns the :class:`~microrobot_env.evaluation.EvalResult`."""
    from microrobot_env.evaluation import evaluate

    ekw = run.env_kwargs()
    res = evaluate(policy, ekw, n_tests=run.n_tests, seed=run.test_seed, epsilon=run.epsilon)
    mrio.write_json(
        test_file(run_dir, run.test_seed),
        {"n_tests": run.n_tests, "seed": run.test_seed, "env_kwargs": ekw, "epsilon": run.epsilon,
         "gains": res.gains, "seeds": res.seeds},
    )  # fmt: skip
    return res


CHECKPOINT_EVERY = 100_000
"""Decisions between the mid-run checkpoints of an SB3 run (about 7 % of the paper's budget)."""


def _read_checkpoint(run_dir: Path) -> dict[str, Any] | None:
    """The run's last complete checkpoint (``checkpoint.json``, written after its files) or None."""
    path = run_dir / "checkpoint.json"
    if not path.is_file():
        return None
    ckpt = mrio.read_json(path)
    files = [ckpt["model"]] + ([ckpt["replay"]] if ckpt.get("replay") else [])
    return ckpt if all((run_dir / f).is_file() for f in files) else None


def _monitor_rows(run_dir: Path, n: int) -> list[dict[str, str]]:
    """The first ``n`` episode rows of the run's monitor.csv (after its JSON line and header)."""
    import csv

    with open(run_dir / "monitor.csv", newline="") as fh:
        fh.readline()
        return [row for _, row in zip(range(n), csv.DictReader(fh), strict=False)]


def _after_checkpoint(ckpt: dict[str, Any]) -> None:
    """Called after each checkpoint is written (a seam for the interruption tests)."""


def _checkpointer(run_dir: Path, every: int, seconds_before: float, cpu_before: float = 0.0):
    """SB3 callback: at the end of a rollout (an episode, for DQN and QR-DQN) at least ``every``
    decisions after the last checkpoint, save the model (and the replay buffer of an off-policy
    method) under step-numbered names, then ``checkpoint.json`` naming them, atomically; older
    checkpoint files are removed once the new one is complete."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Checkpoint(BaseCallback):
        def _init_callback(self) -> None:
            self.last = self.model.num_timesteps
            self.t0 = time.perf_counter()
            self.c0 = time.process_time()

        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            t = self.model.num_timesteps
            if t - self.last < every:
                return
            self.last = t
            old = _read_checkpoint(run_dir)
            ckpt: dict[str, Any] = {"num_timesteps": t, "model": f"checkpoint_{t}.zip"}
            self.model.save(run_dir / ckpt["model"])
            if getattr(self.model, "replay_buffer", None) is not None:
                ckpt["replay"] = f"checkpoint_{t}_replay.pkl"
                self.model.save_replay_buffer(run_dir / ckpt["replay"])
            with open(run_dir / "monitor.csv", "rb") as fh:
                ckpt["episodes"] = max(0, sum(1 for _ in fh) - 2)
            ckpt["train_seconds"] = seconds_before + time.perf_counter() - self.t0
            ckpt["cpu_seconds"] = cpu_before + time.process_time() - self.c0
            mrio.write_json(run_dir / "checkpoint.json", ckpt)
            if old is not None:
                for key in ("model", "replay"):
                    if old.get(key):
                        (run_dir / old[key]).unlink(missing_ok=True)
            _after_checkpoint(ckpt)

    return Checkpoint()


# ---- the learned methods: one object each --------------------------------------------------------
@dataclass(frozen=True)
class SB3Method:
    """One learned method of the benchmark: an SB3 (or sb3-contrib) algorithm with its RL-Zoo
    hyperparameters, which trains on a setting (:meth:`train`) and acts from its run (:meth:`act`).

    Adding an algorithm is one entry of :data:`METHODS` (with its hyperparameters inline, or the
    RL-Zoo file of ``hyperparams/`` it names).
    """

    name: str
    """the benchmark's name of the method (``--methods``, the table's ``method`` column)"""
    module: str
    """the module of the algorithm class (``stable_baselines3``, ``sb3_contrib``)"""
    algorithm: str
    """the algorithm class (``PPO``)"""
    hyperparams: str | Mapping[str, Any]
    """the RL-Zoo file under ``hyperparams/`` (``ppo.yml``), or its entry for the environment"""
    cheaper: Mapping[str, tuple[str, str]] = field(default_factory=dict)
    """the file's policy -> module and class of the policy trained instead (same results, less
    time: equal to float32 rounding for RecurrentPPO's, bit for bit for DQN's and QR-DQN's)"""

    def algorithm_class(self) -> type:
        return getattr(importlib.import_module(self.module), self.algorithm)

    def hyperparameters(self) -> dict[str, Any]:
        """The entry of the hyperparameters for the environment, as written."""
        if not isinstance(self.hyperparams, str):
            return dict(self.hyperparams)
        import yaml

        path = HYPERPARAMS / self.hyperparams
        return dict(yaml.safe_load(path.read_text())[ENV_ID])

    def sb3_kwargs(self, reward: str, smoke: bool = False) -> tuple[dict[str, Any], int]:
        """SB3 keyword arguments from the hyperparameters, the way RL Zoo reads them
        (``lin_<x>`` schedules, ``dict(...)`` strings of ``*_kwargs``, lists as tuples), and
        ``n_envs``."""
        from torch import nn

        from microrobot_env.agents.protocol import GAMMAS

        hp = self.hyperparameters()
        for key in ("n_timesteps", "env_kwargs"):
            hp.pop(key, None)
        n_envs = int(hp.pop("n_envs", 1))
        out: dict[str, Any] = {}
        for key, value in hp.items():
            if isinstance(value, str) and value.startswith("lin_"):
                value = _linear(float(value[4:]))
            elif key.endswith("_kwargs") and isinstance(value, str):
                value = eval(value, {"__builtins__": {}}, {"dict": dict, "nn": nn})  # RL Zoo's
            elif isinstance(value, list):
                value = tuple(value)
            out[key] = value
        out["gamma"] = GAMMAS[reward]
        if smoke and "n_steps" in out:
            n_envs = ON_POLICY_SMOKE["n_envs"]
            out["n_steps"] = ON_POLICY_SMOKE["n_steps"]
            if "batch_size" in out:
                out["batch_size"] = n_envs * out["n_steps"]
        return out, n_envs

    def policy(self, name: str) -> Any:
        """The policy trained for the hyperparameters' ``policy: name``: the class of
        :attr:`cheaper` where it has one, else the name itself."""
        module, cls_name = self.cheaper.get(name, (None, name))
        return getattr(importlib.import_module(module), cls_name) if module else name

    def act(self, run_dir: Path) -> Any:
        """The trained model of a run as the policy :func:`~microrobot_env.evaluation.evaluate`
        tests (its greedy action per observation)."""
        return self.algorithm_class().load(Path(run_dir) / "model.zip", device="cpu")

    def train(self, params: Mapping[str, Any], run_dir: Path) -> dict[str, Any]:
        """Train on one setting with the benchmark's budget; test it; write the run.

        A run cut off after a checkpoint resumes from it: the model (and replay buffer), the
        first episodes of monitor.csv and the training time so far; the episode in progress is
        drawn again, so a resumed run is a valid run of the budget but not bit for bit the
        uninterrupted one. Its summary lists where it resumed. A run cut off before its first
        checkpoint starts again.
        """
        import torch
        from stable_baselines3.common.logger import configure
        from stable_baselines3.common.vec_env import VecMonitor

        from microrobot_env.agents.vec_env import MicroRobotChemotaxisSB3VecEnv

        run = RunParams.of(params)
        cls = self.algorithm_class()
        kwargs, n_envs = self.sb3_kwargs(run.reward, run.smoke)
        policy = self.policy(kwargs.pop("policy"))
        ckpt = _read_checkpoint(run_dir) if run_dir.exists() else None
        if ckpt is None and run_dir.exists():  # cut off before a checkpoint: start again
            shutil.rmtree(run_dir)
        run_dir.mkdir(parents=True, exist_ok=True)
        torch.set_num_threads(1)
        ekw = run.env_kwargs()
        done_rows = _monitor_rows(run_dir, ckpt["episodes"]) if ckpt else []
        with warnings.catch_warnings():
            # The adapter's infos carry Monitor's episode record; VecMonitor's is the same numbers.
            warnings.filterwarnings("ignore", "The environment is already wrapped with a `Monitor`")
            venv = VecMonitor(
                MicroRobotChemotaxisSB3VecEnv(n_envs, decision_noise=run.epsilon, **ekw),
                filename=str(run_dir / "monitor.csv"),
                info_keywords=("gain",),
            )  # rewrites monitor.csv: the episodes up to the checkpoint go back in
        for row in done_rows:
            venv.results_writer.write_row(row)
        resumed = list(ckpt.get("resumed_from", [])) + [ckpt["num_timesteps"]] if ckpt else []
        if ckpt:
            model = cls.load(run_dir / ckpt["model"], env=venv, device="cpu")
            if ckpt.get("replay"):
                model.load_replay_buffer(run_dir / ckpt["replay"])
            if (run_dir / "progress.csv").is_file():  # the logger would truncate it
                (run_dir / "progress.csv").replace(
                    run_dir / f"progress_to_{ckpt['num_timesteps']}.csv"
                )
        else:
            model = cls(policy, venv, seed=run.seed, device="cpu", verbose=0, **kwargs)
        model.set_logger(configure(str(run_dir), ["csv", "tensorboard"]))
        total = run.budget()
        seconds_before = float(ckpt["train_seconds"]) if ckpt else 0.0
        cpu_before = float(ckpt.get("cpu_seconds", 0.0)) if ckpt else 0.0
        every = int(params.get("checkpoint_every", CHECKPOINT_EVERY))
        t0, c0 = time.perf_counter(), time.process_time()
        model.learn(
            total_timesteps=max(0, total - model.num_timesteps),
            callback=_checkpointer(run_dir, every, seconds_before, cpu_before),
            reset_num_timesteps=not ckpt,
            progress_bar=False,
        )
        train_s = seconds_before + time.perf_counter() - t0
        cpu_s = cpu_before + time.process_time() - c0
        venv.close()
        model.save(run_dir / "model.zip")
        res = record_tests(model, run, run_dir)
        summary = {
            "method": self.name,
            **run.record(),
            "budget_decisions": total,
            "num_timesteps": int(model.num_timesteps),
            "n_envs": n_envs,
            "train_seconds": round(train_s, 3),
            "cpu_seconds": round(cpu_s, 3),  # the process's CPU time in learn (one torch thread)
            "test_mean": res.mean,
            "test_sem": res.sem,
            "hyperparams": self.hyperparams if isinstance(self.hyperparams, str) else "inline",
            "policy": type(model.policy).__name__,  # a resumed run: the class it was saved with
            "resumed_from": resumed,
        }
        mrio.write_json(run_dir / "summary.json", summary)  # last: marks the run complete
        last = _read_checkpoint(run_dir)
        for name in [last.get("model"), last.get("replay")] if last else []:
            if name:
                (run_dir / name).unlink(missing_ok=True)
        (run_dir / "checkpoint.json").unlink(missing_ok=True)
        return summary


METHODS: dict[str, SB3Method] = {
    m.name: m
    for m in (
        SB3Method("a2c", "stable_baselines3", "A2C", "a2c.yml"),
        SB3Method("ppo", "stable_baselines3", "PPO", "ppo.yml"),
        SB3Method(
            "dqn",
            "stable_baselines3",
            "DQN",
            "dqn.yml",
            {"MlpPolicy": ("microrobot_env.agents.lean", "LeanDQNPolicy")},
        ),
        SB3Method(
            "qrdqn",
            "sb3_contrib",
            "QRDQN",
            "qrdqn.yml",
            {"MlpPolicy": ("microrobot_env.agents.lean", "LeanQRDQNPolicy")},
        ),
        SB3Method(
            "recurrentppo",
            "sb3_contrib",
            "RecurrentPPO",
            "ppo_lstm.yml",
            {"MlpLstmPolicy": ("microrobot_env.agents.recurrent", "SequenceLstmPolicy")},
        ),
    )
}
"""The learned methods by name, cheapest to train first, so that an interrupted benchmark holds
the cheap methods' runs (benchmarks/bench_benchmark_methods.py)."""


# ---- a user's method, in the user's own package ------------------------------------------------
class PolicyMethod:
    """Base of a learned method that lives outside this package: subclass it, set :attr:`name`,
    write :meth:`learn` and :meth:`policy`, and register an instance in the entry-point group
    :data:`~microrobot_experiments.benchmark.user_methods.ENTRY_POINT_GROUP` of your package.
    The benchmark then trains it on every setting and seed with the same budget as every other
    method (:meth:`train`), tests it on the same paired starts and puts it in the table, the
    figure and the leaderboard."""

    name: str = ""
    """the method's name (``--methods``, the table's ``method`` column); the entry point's name"""

    def learn(self, env_kwargs: dict[str, Any], budget: int, seed: int, run_dir: Path) -> None:
        """Learn in ``gym.make("MicroRobotChemotaxis-v0", **env_kwargs)`` with at most
        ``budget`` decisions, seeded by ``seed``; save what :meth:`policy` needs into
        ``run_dir`` (an empty folder)."""
        raise NotImplementedError(f"{type(self).__name__}.learn")

    def policy(self, run_dir: Path) -> Any:
        """The learned policy from ``run_dir``: an object with SB3's ``predict(obs,
        deterministic=True) -> (actions, state)`` for a batch of observations (n, obs_dim)."""
        raise NotImplementedError(f"{type(self).__name__}.policy")

    def act(self, run_dir: Path) -> Any:
        return self.policy(Path(run_dir))

    def train(self, params: Mapping[str, Any], run_dir: Path) -> dict[str, Any]:
        """One run of the benchmark: :meth:`learn` in a fresh folder (a run cut off before its
        summary starts again), the test on the paired starts, ``test_seed<s>.json`` and
        ``summary.json`` (wall and process CPU seconds of :meth:`learn`; written last)."""
        run = RunParams.of(params)
        if run.epsilon > 0:  # learn() sees gym.make's arguments, which hold no decision noise
            raise ValueError(
                f"variant={run.variant!r} is not allowed for the user's method {self.name!r}: "
                "its learn() gets gym.make's arguments, which carry no decision noise"
            )
        if run_dir.exists():
            shutil.rmtree(run_dir)
        run_dir.mkdir(parents=True)
        total = run.budget()
        t0, c0 = time.perf_counter(), time.process_time()
        self.learn(run.env_kwargs(), total, run.seed, run_dir)
        train_s, cpu_s = time.perf_counter() - t0, time.process_time() - c0
        res = record_tests(self.policy(run_dir), run, run_dir)
        summary = {
            "method": self.name, **run.record(), "budget_decisions": total,
            "num_timesteps": total, "train_seconds": round(train_s, 3),
            "cpu_seconds": round(cpu_s, 3), "test_mean": res.mean, "test_sem": res.sem,
            "module": type(self).__module__,
        }  # fmt: skip
        mrio.write_json(run_dir / "summary.json", summary)  # last: marks the run complete
        return summary


def learned_methods() -> dict[str, Any]:
    """The benchmark's learned methods that SB3 trains (:data:`METHODS`) and those installed
    packages add through the entry-point group
    :data:`~microrobot_experiments.benchmark.user_methods.ENTRY_POINT_GROUP`, by name."""
    return {**METHODS, **registered(taken={*FIXED, "oracle", PAPER, *METHODS})}


def method(name: str) -> Any:
    """The learned method ``name``; ValueError naming the allowed ones for anything else."""
    known = learned_methods()
    if name not in known:
        raise ValueError(f"method={name!r} is not allowed: use one of {', '.join(known)}")
    return known[name]


def projection(args: Any, settings) -> dict[str, Any]:
    """The SB3 runs of the benchmark's ``args`` (its methods, seeds, runs folder, episodes, smoke)
    still missing and their one-core time, from each method's training seconds
    per decision, the median over its finished runs as for ``train_seconds`` (a run slowed by a
    paused machine does not inflate it; methods with no finished run: not projected). Where
    some runs were trained with the policy class the benchmark trains now
    (:attr:`SB3Method.cheaper`), only theirs count."""
    rate: dict[str, float] = {}
    missing: dict[str, int] = {}
    finished, finished_seconds = 0, 0.0
    known = learned_methods()
    for name in (m for m in args.methods if m in known):
        done, current, todo = [], [], 0
        sb3 = known[name]
        policy = sb3.policy(sb3.hyperparameters()["policy"]) if name in METHODS else None
        for st in settings:
            for seed in args.seeds:
                run = run_name(name, st.case, st.n_memory, st.reward, seed, st.variant)
                f = Path(args.runs_dir) / run / "summary.json"
                if f.is_file():
                    s = mrio.read_json(f)
                    done.append(s["train_seconds"] / s["budget_decisions"])
                    if policy is None or s.get("policy") == getattr(policy, "__name__", None):
                        current.append(done[-1])
                    finished += 1
                    finished_seconds += s["train_seconds"]
                else:
                    episodes = SMOKE_EPISODES if args.smoke else args.episodes
                    todo += budget(st.case, st.n_memory, episodes, args.smoke, st.variant)
        missing[name] = todo
        if done:
            rate[name] = float(statistics.median(current or done))
    seconds = {m: missing[m] * rate[m] for m in missing if m in rate}
    return {
        "missing_decisions": missing,
        "seconds_per_decision": rate,
        "projected_seconds": seconds,
        "unprojected": [m for m in missing if m not in rate and missing[m]],
        "finished_runs": finished,
        "finished_seconds": finished_seconds,
    }


def print_projection(p: Mapping[str, Any]) -> None:
    total = sum(p["projected_seconds"].values())
    print("still to train (one core, from the median measured seconds per decision):")
    for m, n in p["missing_decisions"].items():
        sec = p["projected_seconds"].get(m)
        when = f"{sec / 3600:6.2f} h" if sec is not None else "   (no finished run yet)"
        print(f"  {m:>13}: {n:>10,d} decisions {when}")
    print(f"  total: {total / 3600:.2f} h" + (" + unprojected" if p["unprojected"] else ""))
    print(
        f"finished: {p['finished_runs']} SB3 runs, {p['finished_seconds'] / 3600:.2f} h of "
        "training (their train_seconds)"
    )


class BenchTrainTask:
    """Sweep task ``benchmark_train``: one SB3 training of the benchmark and its test."""

    def fields(self) -> dict[str, Any]:
        return {
            "method": "ppo",
            "case": "IV",
            "n_memory": 4,
            "reward": "R1",
            "seed": 0,
            "episodes": 1600,
            "n_tests": 1000,
            "test_seed": TEST_SEED,
            "smoke": False,
            "checkpoint_every": CHECKPOINT_EVERY,
            "variant": "",
        }

    def run(self, params: Mapping[str, Any], run_dir: Path) -> dict[str, Any]:
        p = {**self.fields(), **params}
        return self._flat(method(p["method"]).train(p, Path(run_dir)))

    def is_complete(self, run_dir: Path) -> bool:
        return (run_dir / "model.zip").is_file() and (run_dir / "summary.json").is_file()

    def collect(self, run_dir: Path) -> dict[str, Any]:
        return self._flat(mrio.read_json(run_dir / "summary.json"))

    @staticmethod
    def _flat(summary: Mapping[str, Any]) -> dict[str, Any]:
        keys = ("budget_decisions", "num_timesteps", "train_seconds", "test_mean", "test_sem")
        return {k: summary[k] for k in keys}

    def units(self, params: Mapping[str, Any]) -> int:
        return SMOKE_EPISODES if params.get("smoke") else int(params.get("episodes", 1600))

    def units_done(self, run_dir: Path) -> int:
        try:
            with open(run_dir / "monitor.csv", "rb") as fh:
                return max(0, sum(1 for _ in fh) - 2)  # a JSON line and the header
        except OSError:
            return 0


# ---- the benchmark ------------------------------------------------------------------------------
