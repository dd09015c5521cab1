"""The benchmark: paired runs, resumable results, refusal of mixed configurations, claims."""

import json
import subprocess
import sys
import time

import pytest

from regret_search_env.cli import main
from regret_search_env.experiments.bench import BenchSpec, load_runs, run_bench
from regret_search_env.experiments.claims import PAPER_CLAIMS, Interval, check_claims, summarise

TINY = {"max_steps": 12}
SCHEMA_KEYS = {"scenario", "team", "n_seeds", "metrics"}


def tiny_spec(**kw):
    args = {
        "scenarios": ("high_accuracy_low_cost", "low_accuracy_high_cost"),
        "teams": ("regret", "ev"),
        "n_seeds": 2,
        "overrides": TINY,
    }
    args.update(kw)
    return BenchSpec(**args)


def on_disk_seeds(out):
    seeds = json.loads((out / "summary.json").read_text())["seeds"]
    return {"first": seeds["first"], "count": seeds["count"]}


def test_bench_writes_every_output(tmp_path):
    summary = run_bench(tiny_spec(), tmp_path, jobs=1, progress=False)
    runs = load_runs(tmp_path / "runs.jsonl")
    assert len(runs) == 2 * 2 * 2
    assert {(r["scenario"], r["team"], r["seed"]) for r in runs} == {
        (s, t, i) for s in tiny_spec().scenarios for t in ("regret", "ev") for i in (10_000, 10_001)
    }
    assert on_disk_seeds(tmp_path) == {"first": 10_000, "count": 2}
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk == json.loads(json.dumps(summary))
    for row in on_disk["rows"]:
        assert set(row) == SCHEMA_KEYS and row["n_seeds"] == 2
        for name in (
            "objects_found_pct",
            "false_alarms",
            "misses",
            "human_services",
            "avg_queue_length",
            "duration_steps",
            "human_utilization",
            "team_cost",
        ):
            stat = row["metrics"][name]
            assert (
                set(stat) == {"mean", "ci95"} and stat["ci95"][0] <= stat["mean"] <= stat["ci95"][1]
            )
    for claim in on_disk["claims"]:
        assert set(claim) == {"scenario", "claim", "holds", "outcome", "n", "warning", "detail"}
        assert claim["holds"] == (claim["outcome"] == "holds")
        assert claim["warning"] is None or "n = 2" in claim["warning"]
    assert on_disk["warnings"]  # two seeds: too few for a claim, and said so
    table = (tmp_path / "table.md").read_text()
    assert "### high_accuracy_low_cost" in table and "| found (%) | services |" in table
    for png in ("pareto.png", "queue_timeline.png"):
        assert (tmp_path / png).stat().st_size > 5000


@pytest.mark.parametrize(
    ("engine", "seeds", "overrides"),
    [("env", 6, {"max_steps": 40}), ("vector", 24, {"region_shape": (8, 8), "n_objects": 64})],
)
def test_resume_after_a_killed_run(tmp_path, engine, seeds, overrides):
    """kill -9 part way; the resumed bench keeps what was written and runs the rest once.

    On the batched simulator the episodes of a (scenario, team) end at different steps
    (no truncation here), so its records stream out one by one too.
    """
    out = tmp_path / "bench"
    total = 3 * seeds
    code = (
        "from regret_search_env.experiments.bench import BenchSpec, run_bench\n"
        f"spec = BenchSpec(('low_accuracy_high_cost',), ('regret', 'ev', 'never'), {seeds}, "
        f"overrides={overrides!r})\n"
        f"run_bench(spec, {str(out)!r}, jobs=1, progress=False, engine={engine!r})\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code])
    runs_file = out / "runs.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline:
        if runs_file.exists() and len(runs_file.read_text().splitlines()) >= 3:
            break
        time.sleep(0.02)
    proc.kill()
    proc.wait()
    before = load_runs(runs_file)
    assert 3 <= len(before) < total, "the run must be killed part way"
    spec = BenchSpec(("low_accuracy_high_cost",), ("regret", "ev", "never"), seeds,
                     overrides=overrides)  # fmt: skip
    run_bench(spec, out, jobs=1, progress=False, engine=engine)
    after = load_runs(runs_file)
    keys = [(r["scenario"], r["team"], r["seed"]) for r in after]
    assert len(keys) == len(set(keys)) == total  # nothing lost, nothing run twice
    assert after[: len(before)] == before  # finished runs kept as they were


def test_a_changed_configuration_is_refused(tmp_path):
    run_bench(tiny_spec(n_seeds=1), tmp_path, jobs=1, progress=False)
    with pytest.raises(ValueError, match=r"^out = .*differs in ordering"):
        run_bench(tiny_spec(n_seeds=1, ordering="optimal"), tmp_path, jobs=1, progress=False)
    with pytest.raises(ValueError, match=r"differs in .*scenarios"):
        run_bench(
            tiny_spec(n_seeds=1, overrides={"max_steps": 13}), tmp_path, jobs=1, progress=False
        )
    # More seeds of the same configuration extend the bench.
    run_bench(tiny_spec(n_seeds=2), tmp_path, jobs=1, progress=False)
    assert len(load_runs(tmp_path / "runs.jsonl")) == 8


def test_process_pool_gives_the_same_results(tmp_path):
    a = run_bench(tiny_spec(), tmp_path / "a", jobs=1, progress=False)
    b = run_bench(tiny_spec(), tmp_path / "b", jobs=2, progress=False)
    key = lambda rows: sorted(json.dumps(r, sort_keys=True) for r in rows)  # noqa: E731
    assert key(a["rows"]) == key(b["rows"])


@pytest.mark.parametrize(
    ("kw", "pattern"),
    [
        ({"scenarios": ("nope",)}, r"^scenario = 'nope'"),
        ({"teams": ("nobody",)}, r"^team = 'nobody'"),
        ({"n_seeds": 0}, r"^seeds = 0"),
        ({"ordering": "best"}, r"^ordering = 'best'"),
        ({"overrides": {"c_wrong": 1.0}}, r"^c_wrong = 1.0"),
    ],
)
def test_bad_bench_arguments(kw, pattern):
    with pytest.raises(ValueError, match=pattern):
        tiny_spec(**kw)


def fake_runs(sign, scenario="high_accuracy_low_cost", n=5):
    runs = []
    for seed in range(n):
        for team in ("regret", "ev"):
            base = {
                "avg_queue_length": 2.0,
                "human_services": 300.0,
                "objects_found_pct": 70.0,
                "duration_steps": 150.0,
                "overtakes": 3.0,
            }
            if team == "regret":
                base = {
                    k: v + sign * (1.0 + 0.1 * seed) if k != "overtakes" else v
                    for k, v in base.items()
                }
            runs.append({"scenario": scenario, "team": team, "seed": seed, "metrics": base})
    return runs


def test_claims_hold_on_constructed_data():
    claims = check_claims(fake_runs(+1) + fake_runs(-1, "low_accuracy_high_cost"))
    paper = [c for c in claims if c["scenario"] != "all"]
    assert len(paper) == sum(len(v) for v in PAPER_CLAIMS.values())
    assert all(c["holds"] for c in claims)
    dynamic = [c for c in claims if c["scenario"] == "all"]
    assert dynamic and dynamic[0]["holds"]


def test_claims_fail_on_constructed_data():
    claims = check_claims(fake_runs(-1) + fake_runs(+1, "low_accuracy_high_cost"))
    assert not any(c["holds"] for c in claims if c["scenario"] != "all")
    no_overtake = fake_runs(+1)
    for r in no_overtake:
        r["metrics"]["overtakes"] = 0.0
    assert not next(c for c in check_claims(no_overtake) if c["scenario"] == "all")["holds"]


def test_claims_need_two_paired_seeds():
    assert not any(c["holds"] for c in check_claims(fake_runs(+1, n=1)) if c["scenario"] != "all")


def test_interval_and_summary():
    iv = Interval.of([1.0, 2.0, 3.0])
    assert iv.mean == 2.0 and iv.lo < 2.0 < iv.hi
    assert iv.hi - iv.lo == pytest.approx(2 * 4.302653 * 1.0 / 3**0.5, rel=1e-5)
    rows = summarise(fake_runs(+1))
    assert {r["team"] for r in rows} == {"regret", "ev"}


def test_interval_half_width_is_scipy_stats_t_quantile_bit_for_bit():
    """The interval's quantile (scipy.special.stdtrit) is the float scipy.stats.t.ppf gives."""
    import numpy as np
    from scipy import stats

    rng = np.random.default_rng(3)
    for n in (2, 3, 5, 30, 31, 200, 1001):
        x = rng.normal(size=n)
        iv = Interval.of(x.tolist())
        half = float(stats.t.ppf(0.975, n - 1) * x.std(ddof=1) / np.sqrt(n))
        assert (iv.lo, iv.hi) == (float(x.mean()) - half, float(x.mean()) + half)


def test_cli_run_and_bench(tmp_path, capsys):
    assert (
        main(["run", "--scenario", "low_accuracy_high_cost", "--team", "never", "--seed", "1"]) == 0
    )
    out = capsys.readouterr().out
    assert "objects_found_pct" in out and "team_cost" in out
    assert (
        main(
            [
                "bench",
                "--scenario",
                "low_accuracy_high_cost",
                "--teams",
                "never,always",
                "--seeds",
                "2",
                "--jobs",
                "1",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "low_accuracy_high_cost" in out and (tmp_path / "summary.json").exists()


@pytest.mark.slow
def test_ray_backend_runs_the_same_work(tmp_path):
    """--backend ray: the same runs as Ray tasks on a local Ray, identical results."""
    spec = tiny_spec(n_seeds=1, scenarios=("low_accuracy_high_cost",))
    local = run_bench(spec, tmp_path / "local", jobs=1, progress=False)
    distributed = run_bench(spec, tmp_path / "ray", backend="ray", progress=False)
    assert distributed["rows"] == local["rows"]
    assert len(load_runs(tmp_path / "ray" / "runs.jsonl")) == 2


def test_console_script_reports_bad_input_without_a_traceback():
    import subprocess
    import sys

    args = [sys.executable, "-m", "regret_search_env.cli", "run", "--scenario", "fatigued"]
    proc = subprocess.run(args, capture_output=True, text=True, check=False)
    assert proc.returncode == 2
    assert proc.stderr.startswith("regret-search: error: scenario = 'fatigued'")
    assert "'fatigue'" in proc.stderr and "Traceback" not in proc.stderr
