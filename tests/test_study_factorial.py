"""``regret-search study factorial``: robots x station, main effects, interaction, attribution."""

from __future__ import annotations

import json

import numpy as np
import pytest

from regret_search_env.agents import make_team
from regret_search_env.agents.analytic import ExpectedValueAgent, RegretAgent
from regret_search_env.cli import cli_entry, main
from regret_search_env.decision import DEFAULT_PRESET, ExpectedValueModel, RegretModel
from regret_search_env.experiments.studies.common import contrast_range, paired_contrast
from regret_search_env.experiments.studies.factorial import (
    FACTORIAL_TEAMS,
    attribute,
    factorial_effects,
    run_factorial,
)

SCENARIO = "low_accuracy_high_cost"


def records(effect_r: float, effect_s: float, inter: float, noise: float = 0.0, n: int = 8):
    """Hand-made runs: y = base(seed) + effect_r R + effect_s S + inter R S (+ noise)."""
    rng = np.random.default_rng(0)
    out = []
    for seed in range(10_000, 10_000 + n):
        base = float(rng.uniform(50, 100))
        for team, (robots, station) in FACTORIAL_TEAMS.items():
            r, s = robots == "regret", station == "regret"
            y = base + effect_r * r + effect_s * s + inter * r * s + noise * rng.normal()
            out.append({"scenario": SCENARIO, "team": team, "seed": seed, "metrics": {"m": y}})
    return out


def test_known_main_effects_and_interaction_are_recovered_exactly() -> None:
    effects = factorial_effects(records(3.0, -2.0, 1.0), [SCENARIO], ["m"])[SCENARIO]["m"]
    # Main effects average over the other factor: robots 3 + 1/2, station -2 + 1/2.
    for factor, value in (("robots", 3.5), ("station", -1.5), ("interaction", 1.0)):
        assert effects[factor]["mean"] == pytest.approx(value)
        assert effects[factor]["ci95"] == pytest.approx([value, value])
        assert effects[factor]["n"] == 8 and effects[factor]["significant"]
    # The main effects add up to the paper's comparison regret - ev.
    assert effects["total"]["mean"] == pytest.approx(3.5 - 1.5)


def test_attribution_names_the_factor_with_the_claimed_sign() -> None:
    def who(r: float, s: float, i: float, sign: int) -> str:
        e = factorial_effects(records(r, s, i, noise=0.1), [SCENARIO], ["m"])[SCENARIO]["m"]
        return attribute(e, sign)

    assert who(0.0, -5.0, 0.0, -1) == "station"
    assert who(5.0, 0.0, 0.0, +1) == "robots"
    assert who(5.0, 5.0, 0.0, +1) == "both"
    assert who(5.0, 5.0, 0.0, -1) == "neither"  # significant, but the other sign
    assert who(-2.0, -2.0, 4.0, +1) == "interaction"  # main effects 0, interaction +4
    assert who(0.0, 0.0, 0.0, +1) == "neither"


def test_contrast_is_paired_on_common_seeds_and_clipped_to_its_range() -> None:
    runs = records(1.0, 0.0, 0.0, n=4)
    runs = [r for r in runs if not (r["team"] == "ev" and r["seed"] == 10_000)]
    e = paired_contrast(runs, SCENARIO, "m", {"regret": 1, "ev": -1})
    assert e["n"] == 3 and e["mean"] == pytest.approx(1.0)
    assert paired_contrast(runs, "other", "m", {"regret": 1, "ev": -1}) is None
    # A percentage: the interaction of four values in [0, 100] lies in [-200, 200].
    assert contrast_range("objects_found_pct", {"a": 1, "b": -1, "c": -1, "d": 1}) == (-200, 200)
    assert contrast_range("objects_found_pct", {"a": 0.5, "b": -0.5}) == (-50, 50)


def test_mixed_teams_give_the_regret_model_to_one_side() -> None:
    env, agent = make_team("regret_robots", SCENARIO)
    assert isinstance(env.station_model, ExpectedValueModel) and isinstance(agent, RegretAgent)
    env, agent = make_team("regret_station", SCENARIO, regret_preset="yg")
    assert env.station_model == RegretModel.preset("yg")
    assert isinstance(agent, ExpectedValueAgent) and not isinstance(agent, RegretAgent)
    assert make_team("regret_station")[0].station_model == RegretModel.preset(DEFAULT_PRESET)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("factorial")
    assert main(["study", "factorial", "--quick", "--jobs", "2", "--out", str(out)]) == 0
    return out


def test_quick_study_writes_summary_table_and_figure(study, capsys) -> None:
    summary = json.loads((study / "summary.json").read_text())
    assert summary["seeds"]["count"] == 3 and summary["seeds"]["first"] == 10_000
    assert summary["scenarios"] == ["high_accuracy_low_cost", "low_accuracy_high_cost"]
    assert {c["produced_by"] for c in summary["claims"]} <= {
        "robots",
        "station",
        "both",
        "interaction",
        "neither",
    }
    assert len(summary["claims"]) == 8
    for s in summary["scenarios"]:
        for m in summary["metrics"]:
            e = summary["effects"][s][m]
            assert e["robots"]["mean"] + e["station"]["mean"] == pytest.approx(e["total"]["mean"])
    assert "| interaction |" in (study / "table.md").read_text()
    assert (study / "factorial.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Resumed: nothing runs again and the summary is the same file.
    before = (study / "summary.json").read_bytes()
    argv = ["study", "factorial", "--quick", "--jobs", "1", "--out", str(study)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "resuming: 24 runs found" in out and "0 episodes run (all resumed)" in out
    assert (study / "summary.json").read_bytes() == before


def test_the_station_makes_the_low_accuracy_line_shorter(study) -> None:
    """Measured: the regret station rejects most requests when the human is expensive."""
    e = json.loads((study / "summary.json").read_text())["effects"][SCENARIO]
    assert e["avg_queue_length"]["station"]["ci95"][1] < 0


def test_bad_scenario_is_refused_by_name(tmp_path, capsys) -> None:
    with pytest.raises(ValueError, match=r"scenario = 'path_planning' .*station"):
        run_factorial(tmp_path / "x", scenarios=("path_planning",))
    assert cli_entry(["study", "factorial", "--scenario", "nope", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "scenario = 'nope'" in err
    assert not (tmp_path / "x").exists()


def test_small_effects_keep_their_digits() -> None:
    from regret_search_env.experiments.studies.common import format_interval

    assert format_interval({"mean": 0.04, "ci95": [0.03, 0.05], "significant": True}) == (
        "+0.040 [+0.030, +0.050]"
    )
    assert format_interval({"mean": 0.5, "ci95": [-0.2, 1.2], "significant": False}) == (
        "+0.5 [-0.2, +1.2] (n.s.)"
    )
    assert format_interval({"mean": 0.0, "ci95": [0.0, 0.0], "significant": False}) == (
        "0 (identical)"
    )
    assert format_interval(None) == "-"


def test_json_prints_the_summary_and_the_work_done(study, capsys) -> None:
    argv = ["study", "factorial", "--quick", "--jobs", "1", "--json", "--out", str(study)]
    assert main(argv) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["run"]["episodes"] == 0 and printed["out"] == str(study)
    on_disk = json.loads((study / "summary.json").read_text())
    assert {k: v for k, v in printed.items() if k not in ("run", "out")} == on_disk
