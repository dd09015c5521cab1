"""``regret-search study sensitivity``: regret - ev over human-cost slope x sensor accuracy."""

from __future__ import annotations

import json

import pytest

from regret_search_env.agents import make_team, run_episode
from regret_search_env.cli import cli_entry, main
from regret_search_env.experiments.studies.sensitivity import (
    attitude,
    cell_name,
    run_sensitivity,
)


def effect(mean: float, lo: float, hi: float) -> dict:
    return {"mean": mean, "ci95": [lo, hi], "n": 5, "significant": lo > 0 or hi < 0}


def test_attitude_follows_the_sign_of_a_significant_services_difference() -> None:
    assert attitude(effect(+50, +20, +80)) == "risk-averse"
    assert attitude(effect(-50, -80, -20)) == "risk-seeking"
    assert attitude(effect(+5, -10, +20)) == "neutral"
    assert attitude(None) == "neutral"


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("sensitivity")
    assert main(["study", "sensitivity", "--quick", "--jobs", "2", "--out", str(out)]) == 0
    return out


def test_quick_study_writes_summary_table_and_figure(study) -> None:
    summary = json.loads((study / "summary.json").read_text())
    assert summary["rows"]["values"] == [-1.5, -10.0] and summary["cols"]["values"] == [0.5, 0.7]
    assert summary["grid"] == "slope-accuracy"
    assert [c["name"] for c in summary["cells"]] == [
        "slope=-1.5,a=0.5",
        "slope=-1.5,a=0.7",
        "slope=-10,a=0.5",
        "slope=-10,a=0.7",
    ]
    for c in summary["cells"]:
        assert (study / c["name"] / "runs.jsonl").is_file()
        assert c["attitude"] == attitude(c["effects"]["human_services"])
    table = (study / "table.md").read_text()
    assert "| -10 | " in table and "## services: regret - ev" in table
    assert (study / "sensitivity.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_paper_corners_are_the_paper_scenarios(study) -> None:
    """The cells (-1.5, 0.7) and (-10, 0.5) are the paper's two scenarios (docs/model.md
    section 8): the same worlds give the same episodes, and the two attitudes."""
    summary = json.loads((study / "summary.json").read_text())
    by = {c["name"]: c for c in summary["cells"]}
    assert by[cell_name("slope", -1.5, "a", 0.7)]["attitude"] == "risk-averse"
    assert by[cell_name("slope", -10, "a", 0.5)]["attitude"] == "risk-seeking"
    records = [
        json.loads(line)
        for line in (study / "slope=-10,a=0.5" / "runs.jsonl").read_text().splitlines()
    ]
    ev = next(r for r in records if r["team"] == "ev" and r["seed"] == 10_001)
    expected = run_episode(*make_team("ev", "low_accuracy_high_cost"), seed=10_001)
    assert ev["metrics"]["human_services"] == expected["human_services"]
    assert ev["metrics"]["objects_found_pct"] == expected["objects_found_pct"]


def test_bad_grids_are_refused_by_name(tmp_path, capsys) -> None:
    with pytest.raises(ValueError, match=r"^slope = 1.0 .*\[-100, 0\]"):
        run_sensitivity(tmp_path / "x", rows=(-1.0, 1.0))
    with pytest.raises(ValueError, match=r"^a = \(0.7,\) .*at least two distinct"):
        run_sensitivity(tmp_path / "x", cols=(0.7,))
    with pytest.raises(ValueError, match=r"^k = 2.5 .*an integer in \[1, 10\]"):
        run_sensitivity(tmp_path / "x", grid="cw-k", cols=(1, 2.5))
    with pytest.raises(ValueError, match=r"^grid = 'x' "):
        run_sensitivity(tmp_path / "x", grid="x")
    argv = ["study", "sensitivity", "--cols", "0.5,0.2", "--out", str(tmp_path / "y")]
    assert cli_entry(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "a = 0.2" in err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_the_cost_and_capacity_grid(tmp_path) -> None:
    """The cw-k grid: each cell's bench is configured with its own c_w and k."""
    argv = ["study", "sensitivity", "--grid", "cw-k", "--quick", "--seeds", "2"]
    assert main([*argv, "--jobs", "2", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["rows"]["name"] == "c_w" and summary["cols"]["values"] == [1.0, 3.0]
    cell = next(c for c in summary["cells"] if c["name"] == "c_w=-60,k=3")
    assert cell["overrides"] == {"c_wrong": -60.0, "service_rate": 3}
    config = json.loads((tmp_path / "c_w=-60,k=3" / "config.json").read_text())
    scenario = config["scenarios"]["high_accuracy_low_cost"]
    assert scenario["c_wrong"] == -60.0 and scenario["service_rate"] == 3
    assert (tmp_path / "sensitivity.png").is_file()
