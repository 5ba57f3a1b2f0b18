"""The benchmark's leaderboard: scores ranked, the oracle kept out of "best", and the docs' table
equal to the command's output on the shipped table."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from microrobot_env import io as mrio
from microrobot_experiments.benchmark import leaderboard as lb

REPO = Path(__file__).resolve().parents[1]


def _row(method, case, score, limit=10.0, sem=0.5):
    numbers = {"mean": score * limit, "sem": sem, "limit": limit, "score": score}
    setting = {"method": method, "case": case, "n_memory": "4", "reward": "R1", "seeds": "1"}
    return {**setting, **{k: str(v) for k, v in numbers.items()}}


def test_methods_rank_by_mean_score_and_the_oracle_is_never_best():
    rows = [_row("oracle", "IV", 0.99), _row("ppo", "IV", 0.9), _row("dqn", "IV", 0.5),
            _row("oracle", "I", 0.6), _row("ppo", "I", 0.3), _row("dqn", "I", 0.8)]  # fmt: skip
    board = lb.leaderboard(rows)
    assert board.settings == ("IV-4-R1", "I-4-R1")
    assert board.methods == ("oracle", "dqn", "ppo")  # means 0.795, 0.65, 0.6
    assert board.best("IV-4-R1") == ("ppo", 0.9)
    assert board.error["ppo", "IV-4-R1"] == pytest.approx(0.05)
    table = lb.markdown(board)
    assert "| IV-4-R1 | 0.99 | 0.50 | 0.90 | ppo 0.90 | no |" in table
    assert "| I-4-R1 | 0.60 | 0.80 | 0.30 | dqn 0.80 | yes |" in table


def test_a_method_twice_in_one_setting_is_refused():
    with pytest.raises(ValueError, match="two rows of ppo in IV-4-R1"):
        lb.leaderboard([_row("ppo", "IV", 0.9), _row("ppo", "IV", 0.8)])


def test_the_docs_table_is_the_commands_output(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out = tmp_path / "leaderboard.png"
    lb.main(lb.Args(table=str(REPO / "results/benchmark.csv"), out=str(out), markdown=True))
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    printed = capsys.readouterr().out.split("\n", 1)[1]
    page = (REPO / "docs/leaderboard.md").read_text()
    docs = re.search(r"<!-- leaderboard table: generated -->\n(.*?)<!-- end", page, re.S)
    assert docs is not None and docs.group(1) == printed


def test_a_non_finite_score_is_refused_naming_the_file(tmp_path):
    rows = mrio.read_csv(REPO / "results/benchmark.csv")
    rows[3]["score"] = "nan"
    bad = tmp_path / "benchmark.csv"
    mrio.write_csv(bad, rows)
    with pytest.raises(ValueError, match="benchmark.csv: column .score. holds 1 value"):
        lb.main(lb.Args(table=str(bad), out=str(tmp_path / "x.png")))
