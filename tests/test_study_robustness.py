"""``regret-search study robustness``: the claims over a Latin hypercube of regret parameters."""

from __future__ import annotations

import json

import numpy as np
import pytest

from regret_search_env.cli import cli_entry, main
from regret_search_env.decision import RegretModel
from regret_search_env.experiments.calibrate import BOUNDS
from regret_search_env.experiments.claims import PAPER_CLAIMS
from regret_search_env.experiments.options import RunOptions
from regret_search_env.experiments.studies.robustness import (
    claim_outcomes,
    outcome_shares,
    parameter_sets,
    run_robustness,
)

HIGH, LOW = "high_accuracy_low_cost", "low_accuracy_high_cost"


def test_parameter_sets_are_a_fixed_latin_hypercube_of_the_box() -> None:
    sets = parameter_sets(64)
    assert sets == parameter_sets(64) and len(sets) == 64
    for k, (lo, hi) in BOUNDS.items():
        x = np.array([p[k] for p in sets])
        assert (x >= lo).all() and (x <= hi).all()
        strata = np.floor((x - lo) / (hi - lo) * 64).astype(int)
        assert sorted(strata) == list(range(64))  # every stratum once
    for p in sets:
        assert p["gamma0"] == 0.0 and p["gamma1"] == 1.0
        RegretModel(**p)  # a valid model
    with pytest.raises(ValueError, match=r"^sets = 0 "):
        parameter_sets(0)


def runs(team: str, scenario: str, values: list[float]) -> list[dict]:
    """Hand-made runs whose every claimed metric takes the given value on each seed."""
    return [
        {
            "scenario": scenario,
            "team": team,
            "seed": 10_000 + i,
            "metrics": {m: v for m, _, _ in PAPER_CLAIMS[scenario]},
        }
        for i, v in enumerate(values)
    ]


def test_claim_outcomes_of_known_differences() -> None:
    ev = runs("ev", HIGH, [100, 110, 120, 130]) + runs("ev", LOW, [50, 60, 70, 80])
    more = runs("regret", HIGH, [120, 131, 139, 151])  # about +20: risk-averse, holds
    fewer_high = runs("regret", HIGH, [80, 91, 99, 111])  # about -20: reversed
    mixed = runs("regret", LOW, [60, 50, 80, 70])  # +-10: not significant
    got = claim_outcomes([*more, *mixed], ev, [HIGH, LOW])
    assert got == {
        **{f"{HIGH}/{m}": "holds" for m, _, _ in PAPER_CLAIMS[HIGH]},
        **{f"{LOW}/{m}": "not significant" for m, _, _ in PAPER_CLAIMS[LOW]},
    }
    fewer_low = runs("regret", LOW, [40, 51, 59, 71])  # about -10: risk-seeking, holds
    got = claim_outcomes([*fewer_high, *fewer_low], ev, [HIGH, LOW])
    assert set(got.values()) == {"reversed", "holds"}
    assert all(got[f"{HIGH}/{m}"] == "reversed" for m, _, _ in PAPER_CLAIMS[HIGH])
    assert all(got[f"{LOW}/{m}"] == "holds" for m, _, _ in PAPER_CLAIMS[LOW])
    # A scenario without a common seed is left out.
    assert list(claim_outcomes(fewer_high, ev[4:], [HIGH, LOW])) == []


def test_outcome_shares_count_known_outcomes() -> None:
    a, b = f"{HIGH}/x", f"{LOW}/y"
    sets = [
        {a: "holds", b: "holds"},
        {a: "holds", b: "reversed"},
        {a: "not significant", b: "holds"},
        {a: "holds", b: "holds"},
    ]
    shares = outcome_shares(sets)
    assert shares[a]["counts"] == {"holds": 3, "not significant": 1, "reversed": 0}
    assert shares[b]["shares"] == {"holds": 0.75, "not significant": 0.0, "reversed": 0.25}
    assert shares["all_hold"] == {"sets": 4, "count": 2, "share": 0.5}


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("robustness")
    argv = ["study", "robustness", "--quick", "--scenario", LOW, "--jobs", "2"]
    assert main([*argv, "--out", str(out)]) == 0
    return out


def test_quick_study_writes_summary_table_and_figure(study) -> None:
    summary = json.loads((study / "summary.json").read_text())
    assert len(summary["sets"]) == 4 and summary["seeds"]["count"] == 3
    assert [s["params"] for s in summary["sets"]] == parameter_sets(4)
    assert set(summary["presets"]) == {"calibrated", "yg"}
    for claim in summary["claims"]:
        share = summary["shares"][claim["claim"]]
        assert share["sets"] == 4 and sum(share["counts"].values()) == 4
        assert share["counts"]["holds"] == sum(
            s["outcomes"][claim["claim"]] == "holds" for s in summary["sets"]
        )
    for name in ("ev", "preset-calibrated", "preset-yg", "set-000", "set-003"):
        assert (study / name / "runs.jsonl").is_file()
    assert "| all | every claim holds |" in (study / "table.md").read_text()
    assert (study / "robustness.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_expected_value_team_is_run_once(study) -> None:
    lines = (study / "ev" / "runs.jsonl").read_text().splitlines()
    assert len(lines) == 3 and all(json.loads(x)["team"] == "ev" for x in lines)
    assert all(
        json.loads(x)["team"] == "regret"
        for x in (study / "set-001" / "runs.jsonl").read_text().splitlines()
    )


def test_bad_sizes_are_refused_by_name(tmp_path, capsys) -> None:
    with pytest.raises(ValueError, match=r"^sets = 0 "):
        run_robustness(tmp_path / "x", n_sets=0)
    with pytest.raises(SystemExit) as exit_:
        cli_entry(["study", "robustness", "--sets", "0", "--out", str(tmp_path)])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--sets" in err
    assert not (tmp_path / "x").exists()


def test_benches_run_side_by_side_resume_to_the_same_summary(study, capsys) -> None:
    before = (study / "summary.json").read_bytes()
    argv = ["study", "robustness", "--quick", "--scenario", LOW, "--jobs", "2"]
    assert main([*argv, "--out", str(study)]) == 0
    out = capsys.readouterr().out.replace("\n", " ")  # the console wraps long lines
    assert out.count("resuming: 3 runs found") == 7 and "0 episodes run (all resumed)" in out
    assert (study / "summary.json").read_bytes() == before


@pytest.mark.slow
def test_ray_backend_gives_the_same_study(tmp_path) -> None:
    """--backend ray: every bench as Ray tasks in one local Ray session, the same summary."""
    kw = {"n_seeds": 2, "n_sets": 2, "scenarios": (LOW,)}
    local = run_robustness(tmp_path / "local", options=RunOptions(jobs=2, progress=False), **kw)
    ray = RunOptions(backend="ray", progress=False)
    distributed = run_robustness(tmp_path / "ray", options=ray, **kw)
    assert (
        distributed["run"]["episodes"] == local["run"]["episodes"] == 5 * 2
    )  # ev, 2 presets, 2 sets
    drop = ("run",)
    assert {k: v for k, v in distributed.items() if k not in drop} == {
        k: v for k, v in local.items() if k not in drop
    }
