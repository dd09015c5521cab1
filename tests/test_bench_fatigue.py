"""The fatigue bench: per-step series, their summaries, the trend figure and the CLI table."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from regret_search_env.agents import make_team, run_episode
from regret_search_env.cli import main
from regret_search_env.decision import DEFAULT_PRESET, RegretModel
from regret_search_env.experiments.bench import BenchSpec, load_runs, run_bench
from regret_search_env.experiments.fatigue import (
    SERIES,
    play_recording,
    summarise_fatigue,
    window_measures,
)
from regret_search_env.figures import plot_fatigue_trend


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("fatigue_bench")
    spec = BenchSpec(("fatigue",), ("regret", "ev"), 3, overrides={"max_steps": 80})
    summary = run_bench(spec, out, jobs=1, progress=False)
    return out, summary


def test_runs_keep_consistent_per_step_series(bench):
    out, _ = bench
    runs = load_runs(out / "runs.jsonl")
    assert len(runs) == 6
    for r in runs:
        s = r["series"]
        steps = int(r["metrics"]["duration_steps"])
        assert set(s) == set(SERIES) and all(len(s[k]) == steps for k in SERIES)
        assert np.mean(s["line"]) == pytest.approx(r["metrics"]["avg_queue_length"])
        assert sum(s["requests"]) == r["metrics"]["requests"]
        assert s["fatigue"][0] == 0.0 and 0.0 < s["fatigue"][-1] < 1.0
        req, dec = np.array(s["requests"]), np.array(s["decisions"])
        averse, seeking = np.array(s["averse"]), np.array(s["seeking"])
        assert np.all(req <= dec)
        # The regret team asks exactly where its model does: its departures from EV are
        # asking (averse) among its requests, not asking (seeking) among the rest.
        if r["team"] == "regret":
            assert np.all(averse <= req) and np.all(seeking <= dec - req)
        else:  # and the EV team the reverse
            assert np.all(seeking <= req) and np.all(averse <= dec - req)
        assert averse.sum() > 0


def test_series_recording_does_not_change_the_episode():
    env, agent = make_team("regret", "fatigue", seed=4, max_steps=60)
    metrics, series = play_recording(env, agent, 4, RegretModel.preset(DEFAULT_PRESET))
    history = [ev.fatigue for ev in env.history]
    assert series["fatigue"][1:] == history[:-1]  # the fatigue that priced each step
    env2, agent2 = make_team("regret", "fatigue", seed=4, max_steps=60)
    assert run_episode(env2, agent2, seed=4) == metrics


def test_summary_has_bins_quarters_and_paired_differences(bench):
    out, _ = bench
    on_disk = json.loads((out / "summary.json").read_text())
    trend = on_disk["fatigue"]["fatigue"]
    assert set(trend["teams"]) == {"regret", "ev"} and trend["bin_steps"] == 10
    for t in trend["teams"].values():
        assert t["bins"][0]["start"] == 1 and t["bins"][0]["seeds"] == 3
        assert t["late"]["fatigue"]["mean"] > t["early"]["fatigue"]["mean"]
        assert t["late_minus_early"]["fatigue"]["ci95"][0] > 0
    assert trend["regret_minus_ev_bins"][0]["seeds"] == 3
    assert (out / "fatigue_trend.png").stat().st_size > 20_000
    with Image.open(out / "fatigue_trend.png") as img:
        assert img.size[1] > img.size[0]  # five stacked panels


def test_window_measures_and_summary_on_hand_made_series():
    def run(team, seed, requests, decisions, line):
        n = len(line)
        series = {
            "decisions": decisions,
            "requests": requests,
            "line": line,
            "fatigue": [i / n for i in range(n)],
            "averse": [0] * n,
            "seeking": [1] * n,
        }
        return {"scenario": "s", "team": team, "seed": seed, "series": series}

    w = window_measures(run("x", 0, [1, 2, 0, 3], [2, 2, 0, 4], [1, 2, 3, 4])["series"], 1, 3)
    assert w["request_share"] == 2 / 2 and w["line"] == 2.5 and w["requests_per_step"] == 1.0
    empty = window_measures(run("x", 0, [0], [0], [0])["series"], 0, 1)
    assert empty["request_share"] is None and empty["averse_share"] is None
    runs = [
        run("regret", 0, [2] * 8, [2] * 8, [4] * 4 + [1] * 4),
        run("regret", 1, [2] * 12, [2] * 12, [4] * 6 + [1] * 6),
        run("ev", 0, [1] * 8, [2] * 8, [2] * 8),
        run("ev", 1, [1] * 4, [2] * 4, [2] * 4),
        {"scenario": "other", "team": "regret", "seed": 0},  # no series: ignored
    ]
    out = summarise_fatigue(runs, bin_steps=4)
    assert list(out) == ["s"]
    regret = out["s"]["teams"]["regret"]
    assert [b["seeds"] for b in regret["bins"]] == [2, 2, 1]
    assert regret["early"]["line"]["mean"] == 4.0 and regret["late"]["line"]["mean"] == 1.0
    assert regret["late_minus_early"]["line"]["mean"] == -3.0
    versus = out["s"]["regret_minus_ev"]
    assert versus["early"]["line"]["mean"] == 2.0 and versus["late"]["line"]["mean"] == -1.0
    assert versus["early"]["request_share"]["mean"] == 0.5
    paired = out["s"]["regret_minus_ev_bins"]
    assert [b["seeds"] for b in paired] == [2, 1]  # seed 1 of ev stops after 4 steps
    assert paired[0]["line"]["mean"] == 2.0 and paired[1]["line"]["mean"] == -1.0


def test_plot_fatigue_trend_refuses_an_empty_trend(tmp_path):
    with pytest.raises(ValueError, match="at least one team"):
        plot_fatigue_trend({"bin_steps": 10, "teams": {}}, tmp_path / "x.png")


def test_cli_bench_prints_the_fatigue_table(tmp_path, capsys):
    args = ["bench", "--scenario", "fatigue", "--teams", "regret,ev", "--seeds", "2"]
    assert main([*args, "--jobs", "1", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "a tiring human" in text and "regret - ev late" in text
    assert (tmp_path / "fatigue_trend.png").exists()
