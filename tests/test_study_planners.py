"""``regret-search study planners``: the DP against its alternatives, and the path claims."""

from __future__ import annotations

import json

import pytest

from regret_search_env.cli import cli_entry, main
from regret_search_env.env.config import ScenarioConfig
from regret_search_env.experiments.studies.planners import (
    PLANNER_VARIANTS,
    path_claims,
    run_planners,
)


def path_runs(gains: list[float], cheap: list[float]) -> list[dict]:
    """Hand-made path_planning runs of the regret team with known path measures."""
    return [
        {
            "scenario": "path_planning",
            "team": "regret",
            "seed": 10_000 + i,
            "metrics": {
                "overtakes": 0.0,
                "path_step_distance": 1.0,
                "path_random_distance": 1.0 + g,
                "path_early_cost_gain": c,
            },
        }
        for i, (g, c) in enumerate(zip(gains, cheap, strict=True))
    ]


def test_path_claims_read_known_path_measures() -> None:
    claims = path_claims(path_runs([8.0, 9.0, 10.0, 9.0], [-0.1, 0.1, -0.05, 0.05]))
    assert [c["outcome"] for c in claims] == ["holds", "not significant at n = 4"]
    assert "= +9.000" in claims[0]["detail"]
    reversed_ = path_claims(path_runs([-1.0, -2.0, -1.5], [-1.0, -1.1, -0.9]))
    assert [c["outcome"] for c in reversed_] == ["reversed", "reversed"]
    # Runs of other scenarios or teams say nothing about the path.
    other = [{**r, "scenario": "high_accuracy_low_cost"} for r in path_runs([1.0] * 3, [1.0] * 3)]
    assert path_claims(other) == []


def test_every_variant_is_a_valid_configuration() -> None:
    for overrides, description in PLANNER_VARIANTS.values():
        config = ScenarioConfig.from_scenario("path_planning", **overrides)
        assert all(getattr(config, k) == v for k, v in overrides.items()) and description
    assert PLANNER_VARIANTS["dp"][0] == {}


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("planners")
    assert main(["study", "planners", "--quick", "--jobs", "2", "--out", str(out)]) == 0
    return out


def test_quick_study_writes_summary_table_and_figure(study) -> None:
    summary = json.loads((study / "summary.json").read_text())
    assert summary["teams"] == ["regret"] and summary["seeds"]["count"] == 2
    assert summary["scenarios"] == ["path_planning", "low_accuracy_high_cost"]
    assert list(summary["effects"]) == ["dp_no_revisits", "greedy", "lawnmower"]
    assert set(summary["path_claims"]) == set(PLANNER_VARIANTS)
    for claims in summary["path_claims"].values():
        assert [c["scenario"] for c in claims] == ["path_planning", "path_planning"]
    for v in PLANNER_VARIANTS:
        assert (study / v / "runs.jsonl").is_file()
    table = (study / "table.md").read_text()
    assert "| `lawnmower` | regret |" in table and "The path claims" in table
    assert (study / "planners.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_planners_agree_where_every_cell_costs_the_same(study) -> None:
    """With a = d (both team scenarios) every expected local cost is equal (docs/model.md
    section 7): the DP walks the nearest cells, lowest index first, the lawnmower's sweep;
    on path_planning (a != d) the lawnmower travels differently."""
    effects = json.loads((study / "summary.json").read_text())["effects"]
    for v in ("dp_no_revisits", "greedy", "lawnmower"):
        for m in ("cost_travel", "cost_wrong", "mission_cost", "duration_steps"):
            e = effects[v]["low_accuracy_high_cost"]["regret"][m]
            assert e["mean"] == 0.0 and e["ci95"] == [0.0, 0.0]
    assert effects["lawnmower"]["path_planning"]["regret"]["cost_travel"]["ci95"] != [0.0, 0.0]


def test_unknown_planner_is_refused_by_name(tmp_path, capsys) -> None:
    with pytest.raises(ValueError, match=r"planner = 'astar' .*'dp', 'dp_no_revisits'"):
        run_planners(tmp_path / "x", variants=("astar",))
    assert cli_entry(["study", "planners", "--planners", "astar", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "planner = 'astar'" in err
    assert not (tmp_path / "x").exists()
