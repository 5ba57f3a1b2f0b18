"""The benchmark command at smoke size: the table's columns, the pairing with shortsighted, the
resume (a second call trains and tests nothing), and the hyperparameter files it reads."""

import dataclasses
import os

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")
pytest.importorskip("yaml")

from microrobot_env import io as mrio  # noqa: E402
from microrobot_experiments.benchmark import run as bm  # noqa: E402
from microrobot_experiments.benchmark.settings import Setting  # noqa: E402

IV4R1 = Setting("IV", 4, "R1")


def smoke_args(tmp_path, **kw):
    return bm.Args(
        settings=("IV-4-R1",),
        seeds=(0,),
        runs_dir=str(tmp_path / "bench"),
        paper_runs_dir=str(tmp_path / "paper"),
        out=str(tmp_path / "benchmark.csv"),
        fig=str(tmp_path / "benchmark.png"),
        seeds_out=str(tmp_path / "benchmark_seeds.csv"),
        smoke=True,
        progress=False,
        **kw,
    )


def test_benchmark_smoke_table_and_resume(tmp_path):
    args = smoke_args(tmp_path)
    rows = bm.main(args)
    table = mrio.read_csv(tmp_path / "benchmark.csv")
    assert tuple(table[0]) == bm.COLUMNS
    assert [r["method"] for r in table] == [*bm.FIXED, bm.ORACLE, bm.PAPER, *bm.METHODS]
    assert all(
        float(r["score"]) == pytest.approx(float(r["mean"]) / float(r["limit"])) for r in table
    )
    assert all(r["seeds"] == "1" and r["n_tests"] == str(bm.SMOKE_TESTS) for r in table)
    by = {r["method"]: r for r in rows}
    assert by["shortsighted"]["mean_diff"] == 0.0 and by["shortsighted"]["frac_positive"] == 0.0
    assert by["shortsighted"]["train_seconds"] == 0.0
    for m in (bm.PAPER, *bm.METHODS):
        assert by[m]["train_seconds"] > 0
        # the paired difference is the method's mean minus shortsighted's, on the same starts
        assert by[m]["mean_diff"] == pytest.approx(by[m]["mean"] - by["shortsighted"]["mean"])
        assert by[m]["frac_positive"] == float(by[m]["mean_diff"] > 0)
    assert (tmp_path / "benchmark.png").stat().st_size > 0
    assert (tmp_path / "benchmark_curves.png").stat().st_size > 0
    # the per-seed table: one row per training, its mean over the starts as in the table
    seeds = mrio.read_csv(tmp_path / "benchmark_seeds.csv")
    assert tuple(seeds[0]) == bm.SEED_COLUMNS
    assert [r["method"] for r in seeds] == [bm.PAPER, *bm.METHODS]
    for r in seeds:
        assert r["setting"] == "IV-4-R1" and r["seed"] == "0"
        assert float(r["mean"]) == pytest.approx(float(by[r["method"]]["mean"]), rel=1e-12)
        assert float(r["sem"]) > 0 and int(r["n_tests"]) == bm.SMOKE_TESTS
        assert float(r["wall_seconds"]) == pytest.approx(by[r["method"]]["train_seconds"])
        # every training records its CPU time (the paper's: microrobot-train's summary.json)
        assert 0 < float(r["cpu_seconds"]) < 10 * float(r["wall_seconds"]) + 1
    for m in bm.METHODS:  # learning curves: SB3 logger (CSV, TensorBoard) and the episodes
        run = tmp_path / "bench" / f"{m}_caseIV_NT4_R1_seed0"
        assert (run / "progress.csv").is_file() and list(run.glob("events.out.tfevents.*"))
        curve = (run / "monitor.csv").read_text().splitlines()
        assert curve[1] == "r,l,t,gain" and len(curve) >= 3
        summary = mrio.read_json(run / "summary.json")
        assert summary["budget_decisions"] == bm.budget("IV", 4, bm.SMOKE_EPISODES, True)
        assert summary["num_timesteps"] >= summary["budget_decisions"]
        assert (summary["policy"] == "SequenceLstmPolicy") == (m == "recurrentppo")
    # resume: everything is complete, the second call skips every run and retrains nothing
    stamps = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("model.zip")}
    assert len(stamps) == len(bm.METHODS) + 1
    rows2 = bm.main(args)
    assert {p: p.stat().st_mtime_ns for p in tmp_path.rglob("model.zip")} == stamps
    sweep = mrio.read_csv(tmp_path / "bench" / "benchmark_smoke_sweep.csv")
    assert [r["status"] for r in sweep] == ["skipped"] * len(bm.METHODS)
    paper = mrio.read_csv(tmp_path / "bench" / "benchmark_paper_smoke_sweep.csv")
    assert [r["status"] for r in paper] == ["skipped"]
    assert rows2 == rows
    plan = bm.projection(args, [IV4R1])
    assert set(plan["missing_decisions"].values()) == {0} and not plan["unprojected"]
    more = bm.projection(dataclasses.replace(args, seeds=(0, 1)), [IV4R1])
    assert more["missing_decisions"]["ppo"] == bm.budget("IV", 4, bm.SMOKE_EPISODES, True)
    assert more["projected_seconds"]["ppo"] > 0
    # --no-train on a fresh runs_dir: only the fixed strategies and the existing paper runs
    only = bm.main(
        dataclasses.replace(args, runs_dir=str(tmp_path / "empty"), train=False, train_paper=False)
    )
    assert [r["method"] for r in only] == [*bm.FIXED, bm.ORACLE, bm.PAPER]
    # a run cut off half-way is not complete: the sweep would run it again
    task = bm.BenchTrainTask()
    half = tmp_path / "bench" / "half"
    half.mkdir()
    (half / "model.zip").write_bytes(b"")
    assert not task.is_complete(half)


def test_the_table_through_ray_equals_the_table_in_this_process(tmp_path):
    pytest.importorskip("ray")
    methods = ("shortsighted", bm.PAPER, "ppo")
    local = bm.main(smoke_args(tmp_path / "local", methods=methods))
    ray = bm.main(smoke_args(tmp_path / "ray", methods=methods, ray_local=True))
    # trainings done by Ray workers: the same seeds give the same gains (wall times differ)
    keep = [c for c in bm.COLUMNS if c != "train_seconds"]
    assert [{c: r[c] for c in keep} for r in ray] == [{c: r[c] for c in keep} for r in local]
    assert all(r["train_seconds"] > 0 for r in ray if r["method"] != "shortsighted")


def test_ray_options_are_checked_before_any_work(tmp_path):
    with pytest.raises(ValueError, match="not both"):
        bm.main(smoke_args(tmp_path, ray_local=True, ray_address="auto"))
    assert not (tmp_path / "benchmark.csv").exists()


def test_hyperparameter_files_as_rl_zoo_reads_them():
    from torch import nn

    for method in bm.METHODS:
        kw, n_envs = bm.METHODS[method].sb3_kwargs("R1")
        assert kw["gamma"] == 0.9
        assert kw["policy_kwargs"]["activation_fn"] is nn.Tanh
        assert n_envs == (1 if method in ("dqn", "qrdqn") else 16)
        assert "n_timesteps" not in kw and "env_kwargs" not in kw
    kw, _ = bm.METHODS["dqn"].sb3_kwargs("R2")
    assert kw["gamma"] == 0.1  # the paper's discount for R2
    assert kw["learning_rate"](1.0) == 0.01 and kw["learning_rate"](0.5) == 0.005
    assert kw["train_freq"] == (1, "episode")
    assert bm.METHODS["qrdqn"].sb3_kwargs("R1")[0]["policy_kwargs"]["n_quantiles"] == 25


def test_budget_is_the_papers_1600_episodes():
    assert bm.budget("IV", 4, 1600) == 1600 * 948
    assert bm.budget("I", 2, 1600) == 1600 * 330


def test_projection_uses_the_median_rate_of_the_finished_runs(tmp_path):
    # three finished PPO runs, one slowed tenfold by a paused machine: the median rate projects
    args = dataclasses.replace(smoke_args(tmp_path), methods=("ppo",), seeds=(0, 1, 2, 3))
    n = bm.budget("IV", 4, bm.SMOKE_EPISODES, True)
    for seed, seconds in ((0, 2.0), (1, 20.0), (2, 3.0)):
        run = tmp_path / "bench" / bm.run_name("ppo", "IV", 4, "R1", seed)
        run.mkdir(parents=True)
        mrio.write_json(run / "summary.json", {"train_seconds": seconds, "budget_decisions": n})
    plan = bm.projection(args, [IV4R1])
    assert plan["missing_decisions"] == {"ppo": n}
    assert plan["seconds_per_decision"]["ppo"] == pytest.approx(3.0 / n)
    assert plan["projected_seconds"]["ppo"] == pytest.approx(3.0)
    assert plan["finished_runs"] == 3 and plan["finished_seconds"] == pytest.approx(25.0)
    # RecurrentPPO: once a run trained with SequenceLstmPolicy finished, only such runs count
    args = dataclasses.replace(args, methods=("recurrentppo",))
    for seed, seconds, policy in ((0, 20.0, None), (1, 30.0, "RecurrentActorCriticPolicy")):
        run = tmp_path / "bench" / bm.run_name("recurrentppo", "IV", 4, "R1", seed)
        run.mkdir(parents=True)
        summary = {"train_seconds": seconds, "budget_decisions": n, "policy": policy}
        mrio.write_json(run / "summary.json", summary)
    assert bm.projection(args, [IV4R1])["projected_seconds"]["recurrentppo"] == (
        pytest.approx(2 * 25.0)
    )  # the median of the two loop runs, for two missing seeds
    run = tmp_path / "bench" / bm.run_name("recurrentppo", "IV", 4, "R1", 2)
    run.mkdir(parents=True)
    mrio.write_json(
        run / "summary.json",
        {"train_seconds": 4.0, "budget_decisions": n, "policy": "SequenceLstmPolicy"},
    )
    assert bm.projection(args, [IV4R1])["projected_seconds"]["recurrentppo"] == (pytest.approx(4.0))


def test_variant_settings_train_test_and_join_the_table(tmp_path):
    """A variant's runs carry it in their names and environments (the paper's double DQN
    through microrobot-train's arguments, decision noise in its tests too); its rows join the
    table after the other settings' rows, which a run of other settings keeps."""
    methods = ("shortsighted", bm.ORACLE, bm.PAPER, "ppo")
    bm.main(smoke_args(tmp_path, methods=methods))
    first = mrio.read_csv(tmp_path / "benchmark.csv")
    variants = ("IV-4-R1-xi0.08", "II-4-R1-eps0.1")
    bm.main(dataclasses.replace(smoke_args(tmp_path, methods=methods), settings=variants))
    table = mrio.read_csv(tmp_path / "benchmark.csv")
    assert table[: len(first)] == first  # IV-4-R1's rows kept as they were
    got = [(r["setting"], r["method"]) for r in table[len(first) :]]
    # no oracle under decision noise: its twin of the environment cannot follow the noise
    noisy = [(variants[1], m) for m in methods if m != bm.ORACLE]
    assert got == [(variants[0], m) for m in methods] + noisy
    assert [r["setting"] for r in mrio.read_csv(tmp_path / "benchmark_seeds.csv")] == [
        "IV-4-R1", "IV-4-R1", *[v for v in variants for _ in range(2)],
    ]  # fmt: skip
    # a run of one setting and two methods rewrites those two rows (the same, from the cached
    # tests) and keeps the other methods' rows of that setting and every other setting's
    some = dataclasses.replace(
        smoke_args(tmp_path, methods=("shortsighted", "ppo")), settings=variants[:1], train=False
    )
    bm.main(dataclasses.replace(some, train_paper=False))
    assert mrio.read_csv(tmp_path / "benchmark.csv") == table
    xi = mrio.read_json(tmp_path / "paper" / "caseIV_NT4_R1_xi0.08_seed0" / "config.json")
    assert xi["env_kwargs"]["sensing_noise"] == 0.08
    eps = mrio.read_json(tmp_path / "paper" / "caseII_NT4_R1_eps0.1_seed0" / "config.json")
    assert eps["args"]["decision_noise"] == 0.1 and eps["args"]["case"] == "II"
    ppo = tmp_path / "bench" / "ppo_caseII_NT4_R1_eps0.1_seed0"
    assert mrio.read_json(ppo / "test_seed1000.json")["epsilon"] == 0.1
    # the double DQN's tests see the decision noise: without it, the same model on the same
    # starts gains otherwise
    from microrobot_experiments.training import test_model

    dqn = next(r for r in table if r["setting"] == variants[1] and r["method"] == bm.PAPER)
    run = tmp_path / "paper" / "caseII_NT4_R1_eps0.1_seed0"
    quiet = test_model.compare(run, bm.SMOKE_TESTS, 1000, strategies=("drl",))["drl"].gains
    noisy = test_model.compare(run, bm.SMOKE_TESTS, 1000, 0.1, strategies=("drl",))["drl"].gains
    assert float(dqn["mean"]) == pytest.approx(noisy.mean(), rel=1e-12)
    assert not np.allclose(quiet, noisy)


def test_bad_input_is_refused_before_work(tmp_path):
    with pytest.raises(ValueError, match="setting='V-4-R1' is not allowed"):
        bm.main(dataclasses.replace(smoke_args(tmp_path), settings=("V-4-R1",)))
    with pytest.raises(ValueError, match="method='sac' is not allowed"):
        bm.main(dataclasses.replace(smoke_args(tmp_path), methods=("sac",)))
    with pytest.raises(ValueError, match="episodes=0 is not allowed"):
        bm.main(dataclasses.replace(smoke_args(tmp_path), episodes=0))
    with pytest.raises(ValueError, match="variant='xi-1' is not allowed"):
        bm.main(dataclasses.replace(smoke_args(tmp_path), settings=("IV-4-R1-xi-1",)))
    with pytest.raises(ValueError, match="a setting is given twice"):
        bm.main(dataclasses.replace(smoke_args(tmp_path), settings=("IV-4-R1", "IV-4-R1")))
    assert not os.path.exists(tmp_path / "bench")
    assert bm.setting_of("III-2-R2") == ("III", 2, "R2", "")
    assert bm.setting_of("IV-2-R1-sigma0.06").name == "IV-2-R1-sigma0.06"


def test_smoke_runs_never_land_among_the_real_ones():
    moved = bm.smoke_defaults(bm.Args(smoke=True))
    assert moved.runs_dir == "runs/benchmark_smoke"
    assert moved.paper_runs_dir == "runs/benchmark_smoke/paper"
    assert moved.out == "runs/benchmark_smoke/benchmark.csv"
    kept = bm.smoke_defaults(bm.Args(smoke=True, runs_dir="elsewhere"))
    assert kept.runs_dir == "elsewhere" and kept.out == "runs/benchmark_smoke/benchmark.csv"
    assert bm.smoke_defaults(bm.Args()) == bm.Args()


@pytest.mark.parametrize("method", ["ppo", "dqn"])
def test_an_sb3_run_cut_off_after_a_checkpoint_resumes_from_it(tmp_path, monkeypatch, method):
    # Checkpoint at every rollout end (every episode for DQN), stop right after the first one with
    # a real KeyboardInterrupt, run again: it goes on from the checkpoint to the full budget.
    from microrobot_experiments.benchmark import methods as bmm

    params = {**bmm.BenchTrainTask().fields(), "method": method, "smoke": True}
    params["checkpoint_every"] = 1
    run = tmp_path / "run"
    seen = []

    def stop_after_first(ckpt):
        seen.append(ckpt)
        if len(seen) == 1:
            raise KeyboardInterrupt

    monkeypatch.setattr(bmm, "_after_checkpoint", stop_after_first)
    with pytest.raises(KeyboardInterrupt):
        bmm.METHODS[method].train(params, run)
    first = seen[0]
    assert not (run / "summary.json").exists()
    assert bmm._read_checkpoint(run)["num_timesteps"] == first["num_timesteps"] > 0
    before = bmm._monitor_rows(run, first["episodes"])
    assert (first.get("replay") is not None) == (method == "dqn")

    summary = bmm.METHODS[method].train(params, run)
    assert summary["resumed_from"] == [first["num_timesteps"]]
    assert summary["num_timesteps"] >= summary["budget_decisions"] > first["num_timesteps"]
    assert summary["train_seconds"] >= first["train_seconds"]
    assert summary["cpu_seconds"] >= first["cpu_seconds"] > 0  # CPU time carried over the resume
    rows = bmm._monitor_rows(run, 10_000)
    assert rows[: len(before)] == before
    if method == "dqn":  # one env, a checkpoint at each episode's end: episodes were added
        assert len(before) == 1 and len(rows) == bmm.SMOKE_EPISODES
    assert (run / "model.zip").is_file() and list(run.glob("progress_to_*.csv"))
    assert not list(run.glob("checkpoint*"))  # removed once the run is complete
    assert bmm.BenchTrainTask().is_complete(run)


def test_ablation_trains_each_variant_with_its_options_and_pairs_it(tmp_path):
    from microrobot_experiments.benchmark import ablation as ab

    args = ab.Args(
        seeds=(0,),
        runs_dir=str(tmp_path / "abl"),
        paper_runs_dir=str(tmp_path / "paper"),
        out=str(tmp_path / "ablation.csv"),
        smoke=True,
        progress=False,
    )
    rows = ab.main(args)
    table = mrio.read_csv(tmp_path / "ablation.csv")
    assert tuple(table[0]) == ab.COLUMNS and [r["variant"] for r in table] == list(ab.VARIANTS)
    assert (tmp_path / "ablation.png").stat().st_size > 0
    for r in rows:
        folder = ab.variant_dir(args, r["variant"]) / "caseIV_NT4_R1_seed0"
        trained = mrio.read_json(folder / "config.json")["args"]
        # each variant's run was trained with exactly its options, the rest the paper's
        want = {"loss": "mse", "lr_decay": 0.1, **ab.VARIANTS[r["variant"]]}
        found = {k: trained[k] for k in want}
        assert found == want, (r["variant"], found)
        assert (r["loss"], r["lr_decay"]) == (want["loss"], want["lr_decay"])
        assert r["mean_diff"] == pytest.approx(r["mean"] - r["shortsighted_mean"])
    assert ab.variant_dir(args, "paper") == tmp_path / "paper"
    # a rerun trains and tests nothing: the models and the cached tests are left alone
    kept = [
        *tmp_path.rglob("model.zip"),
        *tmp_path.rglob("summary.json"),
        *tmp_path.glob("abl/tests/*"),
    ]
    assert len(kept) == 3 * len(ab.VARIANTS) + 1  # + the shortsighted test
    stamps = {p: p.stat().st_mtime_ns for p in kept}
    assert [r["mean"] for r in ab.main(args)] == [r["mean"] for r in rows]
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    with pytest.raises(ValueError, match="variant='adam'"):
        ab.main(dataclasses.replace(args, variants=("adam",)))


def test_limits_only_adds_the_oracle_and_the_scores_without_runs(tmp_path):
    """--limits-only: the table of another build (no runs here, written before the ``setting``
    column) gains the oracle's row after the fixed strategies, the setting, the limit and the
    score; its rows are kept; a rerun is the same."""
    cols = bm.COLUMNS[bm.COLUMNS.index("method") : bm.COLUMNS.index("limit")]
    old = [
        {**dict.fromkeys(cols, "0"), "method": m, "case": "IV", "n_memory": "4", "reward": "R1"}
        for m in (*bm.FIXED, "ppo")
    ]
    old[-1]["mean"] = "3.5"
    mrio.write_csv(tmp_path / "benchmark.csv", old)
    args = smoke_args(tmp_path, limits_only=True)
    bm.main(args)
    table = mrio.read_csv(tmp_path / "benchmark.csv")
    assert tuple(table[0]) == bm.COLUMNS
    assert [r["method"] for r in table] == [*bm.FIXED, bm.ORACLE, "ppo"]
    assert {r["setting"] for r in table} == {"IV-4-R1"}
    ppo, oracle = table[-1], table[-2]
    assert float(ppo["score"]) == pytest.approx(3.5 / float(ppo["limit"]))
    assert 0 < float(oracle["mean"]) < float(oracle["limit"]) < float(oracle["hard_limit"])
    bm.main(args)
    assert mrio.read_csv(tmp_path / "benchmark.csv") == table
    with pytest.raises(ValueError, match="no rows"):
        bm.main(dataclasses.replace(args, settings=("I-2-R1",)))


def test_a_method_acts_from_its_run_as_it_was_tested(tmp_path):
    # One object per method: what it trains (train) is what acts from the run's folder (act).
    from microrobot_env.evaluation import evaluate
    from microrobot_experiments.benchmark import methods as bmm

    sb3 = bmm.METHODS["dqn"]
    params = {**bmm.BenchTrainTask().fields(), "method": "dqn", "smoke": True}
    run = tmp_path / "dqn_run"
    sb3.train(params, run)
    rec = mrio.read_json(bmm.test_file(run, params["test_seed"]))
    res = evaluate(sb3.act(run), rec["env_kwargs"], n_tests=rec["n_tests"], seed=rec["seed"])
    np.testing.assert_array_equal(res.gains, rec["gains"])


def test_a_method_with_inline_hyperparameters_needs_no_file(tmp_path):
    from microrobot_experiments.benchmark import methods as bmm

    zoo = bmm.METHODS["a2c"]
    inline = bmm.SB3Method("a2c_inline", zoo.module, zoo.algorithm, zoo.hyperparameters())
    (kw, n_envs), (kw_zoo, n_envs_zoo) = inline.sb3_kwargs("R1"), zoo.sb3_kwargs("R1")
    assert n_envs == n_envs_zoo and kw.keys() == kw_zoo.keys() and kw["gamma"] == kw_zoo["gamma"]
    with pytest.raises(ValueError, match="method='sac' is not allowed: use one of a2c, ppo"):
        bmm.BenchTrainTask().run({"method": "sac"}, tmp_path)


def test_markdown_prints_only_the_rows_of_the_settings_asked() -> None:
    """--markdown prints the rows of --settings (a run of some settings keeps the others' rows
    in its table but does not print them)."""
    from microrobot_experiments.benchmark.run import settings_markdown

    def row(setting: str, method: str) -> dict:
        return {"setting": setting, "method": method, "seeds": 1, "mean": 1.0, "sem": 0.1,
                "mean_diff": 0.5, "sem_diff": 0.1, "frac_positive": 1.0, "train_seconds": 2.0,
                "limit": 10.0, "score": 0.1}  # fmt: skip

    rows = [row("IV-4-R1", "ppo"), row("IV-2-R1-xi0.08", "ppo"), row("IV-2-R1-xi0.08", "a2c")]
    lines = settings_markdown(rows, ["IV-2-R1-xi0.08"]).splitlines()
    assert [ln.split(" | ")[:2] for ln in lines[2:]] == [
        ["| IV-2-R1-xi0.08", "ppo"], ["| IV-2-R1-xi0.08", "a2c"]]  # fmt: skip
    assert len(settings_markdown(rows, ["II-2-R1"]).splitlines()) == 2  # the header alone


def test_runs_and_caches_of_a_regenerated_gait_table_are_not_reused(tmp_path, monkeypatch):
    """A table variant's gaits come from a shipped gait table: when the table changes under
    them, a learned run made with the old gaits is refused (naming it) instead of entering the
    table, and a fixed strategy's cached tests are computed again with the new gaits."""
    from microrobot_experiments.benchmark import settings

    args = dataclasses.replace(
        smoke_args(tmp_path, methods=("shortsighted", "ppo", bm.PAPER)),
        settings=("IV-4-R1-stokes",),
    )
    bm.main(args)
    s = bm.setting_of("IV-4-R1-stokes")
    old = s.env_kwargs(smoke=True)
    assert bm.same_gaits(old, old) and bm.same_gaits({}, {"case": "IV"})
    before = bm.fixed_gains(args, "shortsighted", s)
    (cache,) = (tmp_path / "bench" / "fixed").glob("shortsighted_caseIV_NT4_stokes_*.json")
    assert mrio.read_json(cache)["gaits"] == old["gaits"]
    (dqn_cache,) = (tmp_path / "bench" / "double_dqn").glob("caseIV_NT4_R1_stokes_seed0_*.json")
    assert mrio.read_json(dqn_cache)["gaits"] == old["gaits"]

    monkeypatch.setitem(settings._TABLES, "stokes", "bulk")  # the table regenerated
    new = s.env_kwargs(smoke=True)
    assert not bm.same_gaits(old, new) and not bm.same_gaits({"case": "IV"}, new)
    after = bm.fixed_gains(args, "shortsighted", s)
    assert mrio.read_json(cache)["gaits"] == new["gaits"] and after != before
    again = dataclasses.replace(args, train=False, train_paper=False)
    # SB3's run is judged by its test file, the double DQN's by its config.json
    for method, run in (("ppo", "bench/ppo_"), (bm.PAPER, "paper/")):
        with pytest.raises(ValueError, match=f"{run}caseIV_NT4_R1_stokes_seed0 was trained on"):
            bm.main(dataclasses.replace(again, methods=(method,)))
