"""``regret-search reproduce``: both stop rules, five teams, rankings, resumable."""

from __future__ import annotations

import json

import pytest

from regret_search_env.cli import main
from regret_search_env.experiments.reproduce import (
    REPRODUCE_SCENARIOS,
    REPRODUCE_TEAMS,
    STOP_RULES,
    rank_teams,
)


def runs_of(costs: dict[str, list[float]], **parts: dict[str, list[float]]) -> list[dict]:
    """Hand-made records of one scenario ``"s"``: ``costs[team][i]`` on seed ``10_000 + i``."""
    out = []
    for team, values in costs.items():
        for i, v in enumerate(values):
            metrics = {"mission_cost": v}
            for name, by_team in parts.items():
                metrics[name] = by_team[team][i]
            out.append({"scenario": "s", "team": team, "seed": 10_000 + i, "metrics": metrics})
    return out


def test_rank_teams_orders_by_mean_and_pairs_each_step() -> None:
    runs = runs_of(
        {"a": [-10.0, -12.0, -11.0], "b": [-11.0, -13.0, -12.0], "c": [-30.0, -10.0, -20.0]},
        cost_wrong={"a": [-1, -1, -1], "b": [-9, -9, -9], "c": [-2, -2, -2]},
        cost_missed={"a": [-5, -5, -5], "b": [0, 0, 0], "c": [-1, -1, -1]},
    )
    ranked = rank_teams(runs, "s")
    assert [e["team"] for e in ranked] == ["a", "b", "c"]
    assert ranked[0]["mean"] == pytest.approx(-11.0) and ranked[0]["vs_above"] is None
    # b - a is exactly -1 on every seed: a degenerate interval, a real step down.
    step = ranked[1]["vs_above"]
    assert step["team"] == "a" and step["mean"] == pytest.approx(-1.0)
    assert step["ci95"] == pytest.approx([-1.0, -1.0]) and ranked[1]["significant"] is True
    # c - b = -19, +3, -8: a wide interval over 0, so the step is not significant.
    assert ranked[2]["vs_above"]["mean"] == pytest.approx(-8.0)
    assert ranked[2]["significant"] is False
    assert ranked[0]["dominant"] == "cost_missed" and ranked[1]["dominant"] == "cost_wrong"
    assert ranked[0]["parts"] == {"cost_wrong": -1.0, "cost_missed": -5.0}


def test_rank_teams_pairs_on_common_seeds_only() -> None:
    runs = runs_of({"a": [-1.0, -1.0, -100.0], "b": [-2.0, -2.0]})
    ranked = rank_teams(runs, "s")
    assert [e["team"] for e in ranked] == ["b", "a"]  # a's mean is -34
    assert ranked[1]["vs_above"]["mean"] == pytest.approx(1.0)  # seeds 10000, 10001 only


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    assert main(["reproduce", "--seeds", "2", "--jobs", "2", "--out", str(out)]) == 0
    return out


def test_reproduce_writes_both_stop_rules_and_all_teams(reproduction) -> None:
    summary = json.loads((reproduction / "summary.json").read_text())
    assert summary["seeds"]["first"] == 10_000 and summary["seeds"]["count"] == 2
    assert summary["teams"] == list(REPRODUCE_TEAMS)
    assert list(summary["stop_rules"]) == list(STOP_RULES)
    for rule in STOP_RULES:
        config = json.loads((reproduction / rule / "config.json").read_text())
        for scenario in REPRODUCE_SCENARIOS:
            assert config["scenarios"][scenario]["stop_rule"] == rule
            assert config["scenarios"][scenario]["reward"] == "mission"
        rows = summary["stop_rules"][rule]["rows"]
        assert {(r["scenario"], r["team"]) for r in rows} == {
            (s, t) for s in REPRODUCE_SCENARIOS for t in REPRODUCE_TEAMS
        }
        for scenario in REPRODUCE_SCENARIOS:
            ranking = summary["rankings"][rule][scenario]
            assert sorted(e["team"] for e in ranking) == sorted(REPRODUCE_TEAMS)
            means = [e["mean"] for e in ranking]
            assert means == sorted(means, reverse=True)
    for claim in summary["claims"]:
        assert set(claim["outcomes"]) == set(STOP_RULES)
        assert claim["depends_on_stop_rule"] == (0 < len(claim["holds_under"]) < 2)
    table = (reproduction / "table.md").read_text()
    assert "## Stop rule `declared`" in table and "## Stop rule `all_cells`" in table
    assert "ranking by mission cost" in table and "## Claims under each stop rule" in table


def test_all_cells_finalises_every_cell_and_declared_may_stop_early(reproduction) -> None:
    summary = json.loads((reproduction / "summary.json").read_text())

    def row(rule: str, team: str) -> dict:
        rows = summary["stop_rules"][rule]["rows"]
        return next(
            r["metrics"]
            for r in rows
            if r["team"] == team and r["scenario"] == "low_accuracy_high_cost"
        )

    for team in REPRODUCE_TEAMS:
        assert row("all_cells", team)["cells_finalised_pct"]["mean"] == 100.0
        assert row("all_cells", team)["cost_missed"]["mean"] == 0.0
    # The team that never asks declares fast and stops early under the paper's rule, and is
    # charged for what it left unfound.
    assert row("declared", "never")["cells_finalised_pct"]["mean"] < 100.0
    assert row("declared", "never")["cost_missed"]["mean"] < 0.0


def test_reproduce_resumes_to_the_same_summary(reproduction, capsys) -> None:
    before = (reproduction / "summary.json").read_bytes()
    assert main(["reproduce", "--seeds", "2", "--jobs", "1", "--out", str(reproduction)]) == 0
    assert "resuming: 30 runs found" in capsys.readouterr().out
    assert (reproduction / "summary.json").read_bytes() == before


def test_reproduce_killed_part_way_resumes_to_the_same_files(reproduction, tmp_path):
    """kill -9 while the shared pool runs; the rerun writes the files of an unbroken run."""
    import subprocess
    import sys
    import time

    out = tmp_path / "killed"
    argv = ["reproduce", "--seeds", "2", "--jobs", "2", "--out", str(out)]
    code = f"from regret_search_env.cli import main\nmain({argv!r})\n"
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL)
    runs = out / "declared" / "runs.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline:
        if runs.exists() and len(runs.read_text().splitlines()) >= 3:
            break
        time.sleep(0.01)
    proc.kill()
    proc.wait()
    written = len(runs.read_text().splitlines())
    assert 3 <= written < 30, "the reproduction must be killed part way"
    assert not (out / "summary.json").exists()
    assert main(argv) == 0
    for name in ("summary.json", "table.md"):
        assert (out / name).read_bytes() == (reproduction / name).read_bytes()
    for rule in STOP_RULES:
        assert (out / rule / "summary.json").read_bytes() == (
            reproduction / rule / "summary.json"
        ).read_bytes()
        keys = [
            (r["scenario"], r["team"], r["seed"])
            for r in map(json.loads, (out / rule / "runs.jsonl").read_text().splitlines())
        ]
        assert len(keys) == len(set(keys)) == 30  # nothing lost, nothing run twice


def test_reproduce_on_the_environment_writes_the_same_files(reproduction, tmp_path):
    out = tmp_path / "env"
    argv = ["reproduce", "--seeds", "2", "--jobs", "2", "--engine", "env", "--out", str(out)]
    assert main(argv) == 0
    for name in ("summary.json", "table.md", "declared/summary.json", "all_cells/pareto.png"):
        assert (out / name).read_bytes() == (reproduction / name).read_bytes(), name
