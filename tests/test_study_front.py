"""``regret-search study front``: the EV curve over its decision c_w, and points against it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from regret_search_env.agents import make_team, run_episode
from regret_search_env.cli import cli_entry, main
from regret_search_env.decision import ExpectedValueModel, RegretModel
from regret_search_env.decision.decision_cost import DecisionCostEVModel
from regret_search_env.experiments.studies.front import compare_with_curve, curve_teams, run_front

S = "low_accuracy_high_cost"
CURVE = [(0.5, "a"), (1.0, "b"), (2.0, "c")]


def runs(team: str, services: list[float], found: list[float]) -> list[dict]:
    return [
        {
            "scenario": S,
            "team": team,
            "seed": 10_000 + i,
            "metrics": {"human_services": x, "objects_found_pct": y},
        }
        for i, (x, y) in enumerate(zip(services, found, strict=True))
    ]


# The curve: services 100, 200, 300 and found 40, 60, 70 on average, varying by seed.
CURVE_RUNS = (
    runs("a", [90, 110, 100, 100], [38, 42, 39, 41])
    + runs("b", [190, 210, 200, 200], [59, 61, 58, 62])
    + runs("c", [300, 300, 290, 310], [70, 71, 69, 70])
)


def test_a_known_dominated_point_is_reported_as_dominated() -> None:
    # At 150 services the curve finds 50 (half-way between a and b); the point finds 40.
    point = runs("p", [150, 150, 140, 160], [41, 39, 40, 40])
    got = compare_with_curve(CURVE_RUNS, point, S, CURVE, "p")
    assert got["verdict"] == "dominated" and got["between"] == ["a", "b"]
    assert got["lam"] == pytest.approx(0.5) and got["curve_found"] == pytest.approx(50.0)
    # Per seed: (38 + 59) / 2 - 41, (42 + 61) / 2 - 39, ...
    expected = np.mean([48.5 - 41, 51.5 - 39, 48.5 - 40, 51.5 - 40])
    assert got["difference"]["mean"] == pytest.approx(expected) and got["n"] == 4


def test_points_beyond_on_and_outside_the_curve() -> None:
    beyond = runs("p", [250] * 4, [75, 76, 74, 75])  # the curve: 65 at 250 services
    assert compare_with_curve(CURVE_RUNS, beyond, S, CURVE, "p")["verdict"] == "beyond the curve"
    on = runs("p", [250] * 4, [60, 70, 62, 68])  # 65 on average, spread over seeds
    assert compare_with_curve(CURVE_RUNS, on, S, CURVE, "p")["verdict"] == "on the curve"
    outside = compare_with_curve(CURVE_RUNS, runs("p", [400] * 4, [90] * 4), S, CURVE, "p")
    assert outside["verdict"] == "outside the curve" and outside["difference"] is None
    with pytest.raises(ValueError, match="common seeds"):
        compare_with_curve(CURVE_RUNS, beyond, "other", CURVE, "p")


def test_decision_cost_model_decides_with_its_own_cost() -> None:
    p, c_h = np.linspace(0.0, 1.0, 11), np.array([-5.0, -15.0])[:, None]
    own = DecisionCostEVModel(-60.0).net_advantage(p, c_h, -30.0)
    assert np.array_equal(own, ExpectedValueModel().net_advantage(p, c_h, -60.0))
    same = DecisionCostEVModel(-30.0).net_advantage(p, c_h, -30.0)
    assert np.array_equal(same, ExpectedValueModel().net_advantage(p, c_h, -30.0))
    assert DecisionCostEVModel(-60.0).separable_rule() is not None  # the compiled paths
    for bad in (0.0, 5.0, float("nan"), "x"):
        with pytest.raises(ValueError, match=r"^c_w = "):
            DecisionCostEVModel(bad)


def test_decision_cost_teams_change_decisions_not_charges() -> None:
    env, agent = make_team("ev_cw2", S)
    assert env.config.c_wrong == -30.0 and env.station_model == DecisionCostEVModel(-60.0)
    assert agent.model is env.station_model
    teams = [t for _, t in curve_teams()][::4]  # every fourth factor, in order
    asked = [run_episode(*make_team(t, S), seed=10_000)["human_services"] for t in teams]
    assert asked == sorted(asked) and asked[0] < asked[-1]  # a larger c_w' asks more
    assert run_episode(*make_team("ev_cw1.2", S, c_wrong=-20.0), seed=10_000)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("front")
    assert (
        main(["study", "front", "--quick", "--scenario", S, "--jobs", "2", "--out", str(out)]) == 0
    )
    return out


def test_quick_study_writes_summary_table_and_figure(study) -> None:
    summary = json.loads((study / "summary.json").read_text())
    curve = summary["curve"][S]
    assert len(curve) >= 12 and [c["factor"] for c in curve] == sorted(c["factor"] for c in curve)
    assert any(c["team"] == "ev" and c["factor"] == 1.0 for c in curve)
    points = summary["points"][S]
    assert set(points) == {"regret (calibrated)", "regret (yg)", "never", "always", "random"}
    for p in points.values():
        assert p["verdict"] in {
            "dominated",
            "beyond the curve",
            "on the curve",
            "outside the curve",
        }
    assert points["never"]["services"] == 0.0
    assert "| regret (calibrated) |" in (study / "table.md").read_text()
    sweep = summary["attitude_sweep"]["curve"][S]
    assert [p["alpha2"] for p in sweep] == [1.0, 3.0]
    config = json.loads((study / "regret-alpha2=3" / "config.json").read_text())
    calibrated = RegretModel.preset("calibrated").params()
    assert config["regret_params"] == {**calibrated, "alpha2": 3.0}
    assert (study / "front.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_unknown_preset_is_refused_by_name(tmp_path, capsys) -> None:
    with pytest.raises(ValueError, match=r"preset = 'nope' .*'calibrated'"):
        run_front(tmp_path / "x", presets=("nope",))
    assert cli_entry(["study", "front", "--presets", "nope", "--out", str(tmp_path / "y")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "preset = 'nope'" in err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()
    with pytest.raises(ValueError, match=r"^alpha2 = \(1.0, 1.0\) .*distinct"):
        run_front(tmp_path / "x", alpha2=(1.0, 1.0))
    with pytest.raises(ValueError, match=r"alpha2 = -1"):
        run_front(tmp_path / "x", alpha2=(-1.0,))
    assert not (tmp_path / "x").exists()
