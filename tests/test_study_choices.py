"""``regret-search study choices``: each modelling choice's paired effect, resumable."""

from __future__ import annotations

import json

import pytest

from regret_search_env.cli import cli_entry, main
from regret_search_env.experiments.bench import BenchSpec
from regret_search_env.experiments.studies.choices import CHOICES, run_choices
from regret_search_env.experiments.studies.common import bench_runs, paired_effect

SCENARIO = "low_accuracy_high_cost"  # short episodes


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("choices")
    argv = ["study", "choices", "--scenario", SCENARIO, "--choices", "human_cost_at,stop_rule"]
    assert main([*argv, "--seeds", "3", "--jobs", "2", "--out", str(out)]) == 0
    return out


def test_every_choice_is_an_option_with_a_distinct_alternative() -> None:
    from regret_search_env.env.config import ScenarioConfig

    for c in CHOICES:
        assert getattr(ScenarioConfig(), c.field) == c.ours != c.alternative
        assert getattr(ScenarioConfig(**{c.field: c.alternative}), c.field) == c.alternative
        assert c.paper and c.where.startswith("section ")


def test_study_writes_summary_table_and_figure(study) -> None:
    summary = json.loads((study / "summary.json").read_text())
    assert [c["variant"] for c in summary["choices"]] == [
        "stop_rule=all_cells",
        "human_cost_at=admission",
    ]  # in the order of CHOICES, whatever order they were asked in
    assert summary["seeds"]["first"] == 10_000 and summary["seeds"]["count"] == 3
    for variant in ("default", "stop_rule=all_cells", "human_cost_at=admission"):
        assert (study / variant / "runs.jsonl").is_file()
    table = (study / "table.md").read_text()
    assert "| `human_cost_at` |" in table and "| `human_cost_at=admission` | regret |" in table
    assert (study / "choices.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_charging_at_admission_changes_costs_only_and_never_lowers_them(study) -> None:
    """Decisions do not depend on when c_H is paid: every trajectory figure is unchanged;
    charged at admission, a robot later pushed out of the line pays too, so the mission cost
    can only fall (per seed: the paired interval lies at or below 0)."""
    effects = json.loads((study / "summary.json").read_text())["effects"]
    for team in ("ev", "regret"):
        e = effects["human_cost_at=admission"][SCENARIO][team]
        for metric in ("objects_found_pct", "human_services", "avg_queue_length", "duration_steps"):
            assert e[metric]["mean"] == 0.0 and e[metric]["ci95"] == [0.0, 0.0]
        assert e["mission_cost"]["ci95"][1] <= 0.0


def test_searching_every_cell_takes_longer(study) -> None:
    effects = json.loads((study / "summary.json").read_text())["effects"]
    for team in ("ev", "regret"):
        e = effects["stop_rule=all_cells"][SCENARIO][team]["duration_steps"]
        assert e["mean"] > 0 and e["significant"]


def test_effects_are_the_paired_differences_of_the_benches(study) -> None:
    summary = json.loads((study / "summary.json").read_text())
    base = BenchSpec((SCENARIO,), ("ev", "regret"), 3)
    alt = BenchSpec((SCENARIO,), ("ev", "regret"), 3, overrides={"stop_rule": "all_cells"})
    a, b = bench_runs(alt, study / "stop_rule=all_cells"), bench_runs(base, study / "default")
    mine = {r["seed"]: r["metrics"]["human_services"] for r in a if r["team"] == "ev"}
    theirs = {r["seed"]: r["metrics"]["human_services"] for r in b if r["team"] == "ev"}
    expected = sum(mine[s] - theirs[s] for s in mine) / 3
    e = summary["effects"]["stop_rule=all_cells"][SCENARIO]["ev"]["human_services"]
    assert e["mean"] == pytest.approx(expected)
    assert e == paired_effect(a, b, SCENARIO, "ev", "human_services")


def test_study_resumes_to_the_same_summary(study, capsys) -> None:
    before = (study / "summary.json").read_bytes()
    argv = ["study", "choices", "--scenario", SCENARIO, "--choices", "stop_rule,human_cost_at"]
    assert main([*argv, "--seeds", "3", "--jobs", "1", "--out", str(study)]) == 0
    assert capsys.readouterr().out.count("resuming: 6 runs found") == 3
    assert (study / "summary.json").read_bytes() == before


def test_unknown_choice_is_refused_by_name(tmp_path, capsys) -> None:
    with pytest.raises(ValueError, match=r"choice = 'speed' .*'decision_p', 'stop_rule'"):
        run_choices(tmp_path / "x", fields=("speed",))
    argv = ["study", "choices", "--choices", "speed", "--out", str(tmp_path / "y")]
    assert cli_entry(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "choice = 'speed'" in err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()
