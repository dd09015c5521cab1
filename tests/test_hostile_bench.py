"""Attacks on the bench: its data can't be mixed, lost, counted twice or silently wrong.

One test per attack. Every user error must end in a ``ValueError`` whose message names the
file or flag; on the command line in one line ``regret-search: error: ...`` with exit 2.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from regret_search_env.cli import cli_entry
from regret_search_env.experiments.bench import (
    LOCK_FILE,
    BenchSpec,
    config_digest,
    load_runs,
    run_bench,
)
from regret_search_env.experiments.claims import (
    MIN_CLAIM_SEEDS,
    Interval,
    check_claims,
    paired_difference,
    summarise,
)
from regret_search_env.experiments.fatigue import summarise_fatigue
from regret_search_env.experiments.store import DirectoryLock

TINY = {"max_steps": 12}
SCENARIO = "low_accuracy_high_cost"
#: The command-line bench of the module's template directory (CLI defaults otherwise).
CLI_BENCH = ["bench", "--scenario", SCENARIO, "--teams", "regret,ev", "--seeds", "2"]


def tiny_spec(**kw):
    args = {"scenarios": (SCENARIO,), "teams": ("regret", "ev"), "n_seeds": 2, "overrides": TINY}
    args.update(kw)
    return BenchSpec(**args)


def cli_error(argv, capsys) -> str:
    """Run the console script in-process; it must fail with one ``regret-search: error`` line."""
    assert cli_entry(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("regret-search: error: ") and err.count("\n") == 1, err
    return err


def wait_for(condition, timeout=60.0, what="condition"):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if condition():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def line_count(path: Path) -> int:
    return path.read_bytes().count(b"\n") if path.exists() else 0


def start_bench(out: Path, seeds: int = 200, jobs: int = 1, **kw) -> subprocess.Popen:
    """A long bench in a subprocess (killed by the test)."""
    code = (
        "from regret_search_env.experiments.bench import BenchSpec, run_bench\n"
        f"spec = BenchSpec(({SCENARIO!r},), ('regret', 'ev', 'never'), {seeds}, **{kw!r})\n"
        f"run_bench(spec, {str(out)!r}, jobs={jobs}, progress=False)\n"
    )
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL)


@pytest.fixture(scope="module")
def template(tmp_path_factory):
    """A finished bench made by :data:`CLI_BENCH` (copy it before changing it)."""
    out = tmp_path_factory.mktemp("template") / "bench"
    assert cli_entry([*CLI_BENCH, "--jobs", "1", "--out", str(out)]) == 0
    return out


@pytest.fixture
def bench_dir(template, tmp_path):
    out = tmp_path / "bench"
    shutil.copytree(template, out)
    return out


# -- duplicate names and duplicate records ------------------------------------------------------
def test_duplicate_team_is_refused(tmp_path, capsys):
    with pytest.raises(ValueError, match=r"^teams = 'regret,ev,regret' .*'regret' given more"):
        tiny_spec(teams=("regret", "ev", "regret"))
    argv = ["bench", "--teams", "regret,ev,regret", "--seeds", "3", "--out", str(tmp_path / "o")]
    assert "teams = 'regret,ev,regret'" in cli_error(argv, capsys)
    assert not (tmp_path / "o").exists()


def test_duplicate_scenario_is_refused(capsys, tmp_path):
    with pytest.raises(ValueError, match=r"^scenarios = .*given more than once"):
        tiny_spec(scenarios=(SCENARIO, SCENARIO))
    argv = ["bench", "--scenario", f"{SCENARIO},{SCENARIO}", "--out", str(tmp_path / "o")]
    assert f"scenarios = '{SCENARIO},{SCENARIO}'" in cli_error(argv, capsys)


def test_records_written_twice_are_counted_once(bench_dir, capsys):
    before = json.loads((bench_dir / "summary.json").read_text())
    runs = bench_dir / "runs.jsonl"
    runs.write_bytes(runs.read_bytes() * 3)  # every record three times
    assert cli_entry([*CLI_BENCH, "--jobs", "1", "--out", str(bench_dir)]) == 0
    assert "4 runs found" in capsys.readouterr().out
    after = json.loads((bench_dir / "summary.json").read_text())
    assert after == before and {r["n_seeds"] for r in after["rows"]} == {2}


def test_summary_statistics_ignore_duplicate_records():
    runs = [
        {"scenario": "s", "team": t, "seed": i, "metrics": {"x": float(i + (t == "regret"))}}
        for i in range(3)
        for t in ("regret", "ev")
    ]
    doubled = runs + [dict(r) for r in runs]
    assert summarise(doubled) == summarise(runs) and summarise(doubled)[0]["n_seeds"] == 3
    assert paired_difference(doubled, "s", "x") == paired_difference(runs, "s", "x")
    assert paired_difference(runs, "s", "x").n == 3


# -- claims at small n, bounded intervals -------------------------------------------------------
def claim_runs(diffs, scenario="high_accuracy_low_cost"):
    runs = []
    for seed, d in enumerate(diffs):
        base = {
            "avg_queue_length": 2.0,
            "human_services": 300.0,
            "objects_found_pct": 50.0,
            "duration_steps": 150.0,
        }
        runs.append({"scenario": scenario, "team": "ev", "seed": seed, "metrics": base})
        regret = {k: v + d for k, v in base.items()}
        runs.append({"scenario": scenario, "team": "regret", "seed": seed, "metrics": regret})
    return runs


def test_claim_not_significant_at_small_n_is_not_printed_no(capsys):
    claims = check_claims(claim_runs([2.0, -1.0, 0.5]))
    assert claims and all(c["outcome"] == "not significant at n = 3" for c in claims)
    assert not any(c["holds"] for c in claims)
    assert all("n = 3" in c["warning"] and str(MIN_CLAIM_SEEDS) in c["warning"] for c in claims)
    from rich.console import Console

    from regret_search_env.cli.bench import print_summary
    from regret_search_env.experiments.claims import claim_warnings

    summary = {"rows": [], "claims": claims, "warnings": claim_warnings(claims)}
    print_summary(summary, Path("x"), Console(width=200))
    text = capsys.readouterr().out
    assert "not significant at n = 3" in text and " NO " not in text
    assert "warning: high_accuracy_low_cost: only n = 3 paired seeds" in text


def test_claim_significant_the_other_way_is_reversed():
    claims = check_claims(claim_runs([-1.0, -1.2, -0.9, -1.1] * 3))
    assert {c["outcome"] for c in claims} == {"reversed"} and not any(c["holds"] for c in claims)
    assert all(c["n"] == 12 and c["warning"] is None for c in claims)
    holds = check_claims(claim_runs([1.0, 1.2, 0.9, 1.1] * 3))
    assert {c["outcome"] for c in holds} == {"holds"}


def test_one_paired_seed_is_never_significant():
    claims = check_claims(claim_runs([5.0]))
    assert {c["outcome"] for c in claims} == {"not significant at n = 1"}


def test_intervals_stay_inside_the_range_of_each_metric():
    # 90.5 [33, 148] % found with a plain t interval: clipped to [0, 100].
    runs = [
        {
            "scenario": "s",
            "team": "t",
            "seed": i,
            "metrics": {"objects_found_pct": pct, "false_alarms": fa, "team_cost": cost},
        }
        for i, (pct, fa, cost) in enumerate(
            [(100.0, 0.0, -5.0), (100.0, 0.0, -9.0), (71.5, 3.0, 2.0)]
        )
    ]
    plain = Interval.of([100.0, 100.0, 71.5])
    assert plain.hi > 100  # the attack: an unclipped interval leaves the range
    m = summarise(runs)[0]["metrics"]
    assert m["objects_found_pct"]["ci95"] == [pytest.approx(plain.lo), 100.0]
    assert m["false_alarms"]["ci95"][0] == 0.0 and m["false_alarms"]["ci95"][1] > 1.0
    assert m["team_cost"]["ci95"][0] < -9.0  # unbounded metrics are not clipped
    diff = paired_difference(
        [
            {"scenario": "s", "team": t, "seed": i, "metrics": {"objects_found_pct": v}}
            for i, pair in enumerate([(100.0, 0.0), (100.0, 0.0), (100.0, 60.0)])
            for t, v in zip(("regret", "ev"), pair, strict=True)
        ],
        "s",
        "objects_found_pct",
    )
    assert diff.hi == 100.0 and diff.lo > -100.0  # a difference of percentages: [-100, 100]


def test_fatigue_bands_stay_inside_the_range_of_each_measure():
    def run(team, seed, requests, decisions, line):
        n = len(line)
        series = {
            "decisions": decisions,
            "requests": requests,
            "line": line,
            "fatigue": [0.99 if seed else 0.2] * n,
            "averse": [0] * n,
            "seeking": [0] * n,
        }
        return {"scenario": "s", "team": team, "seed": seed, "series": series}

    runs = [
        run("regret", 0, [2] * 8, [2] * 8, [0] * 8),
        run("regret", 1, [2] * 8, [2] * 8, [0] * 8),
        run("regret", 2, [0] * 8, [2] * 8, [6] * 8),
        run("ev", 0, [0] * 8, [2] * 8, [6] * 8),
        run("ev", 1, [0] * 8, [2] * 8, [6] * 8),
        run("ev", 2, [2] * 8, [2] * 8, [0] * 8),
    ]
    trend = summarise_fatigue(runs, bin_steps=4)["s"]
    regret = trend["teams"]["regret"]
    cells = [*regret["bins"], regret["early"], regret["late"]]
    for cell in cells:
        for measure in ("request_share", "fatigue", "averse_share"):
            lo, hi = cell[measure]["ci95"]
            assert 0.0 <= lo <= hi <= 1.0, (measure, lo, hi)
        assert cell["line"]["ci95"][0] == 0.0  # unclipped it is negative
    for when in ("early", "late"):
        lo, hi = trend["regret_minus_ev"][when]["request_share"]["ci95"]
        assert -1.0 <= lo and hi <= 1.0 and (lo, hi) == (-1.0, 1.0)


# -- the lock -----------------------------------------------------------------------------------
def test_second_bench_on_a_running_out_is_refused(tmp_path):
    out = tmp_path / "bench"
    first = start_bench(out)
    try:
        wait_for(lambda: line_count(out / "runs.jsonl") >= 1, what="the first bench's runs")
        argv = [sys.executable, "-m", "regret_search_env.cli", "bench", "--scenario", SCENARIO]
        argv += ["--teams", "regret,ev,never", "--seeds", "2", "--ordering", "fifo"]
        proc = subprocess.run([*argv, "--out", str(out)], capture_output=True, text=True)
        assert proc.returncode == 2 and proc.stdout == ""
        assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
        assert proc.stderr.startswith(f"regret-search: error: out = '{out}'")
        assert f"another bench, process {first.pid}," in proc.stderr
        assert "wait for it to finish, or give a new --out" in proc.stderr
        assert first.poll() is None  # the first bench runs on, untouched
    finally:
        first.kill()
        first.wait()
    digests = {r["config"] for r in load_runs(out / "runs.jsonl")}
    assert len(digests) == 1  # only the first bench ever wrote


def test_lock_is_released_when_a_bench_is_killed(tmp_path):
    out = tmp_path / "bench"
    first = start_bench(out, seeds=6, overrides=TINY)
    wait_for(lambda: line_count(out / "runs.jsonl") >= 2, what="runs")
    first.send_signal(signal.SIGKILL)
    first.wait()
    spec = BenchSpec((SCENARIO,), ("regret", "ev", "never"), 6, overrides=TINY)
    run_bench(spec, out, jobs=1, progress=False)  # not refused: the lock died with it
    keys = [(r["team"], r["seed"]) for r in load_runs(out / "runs.jsonl")]
    assert len(keys) == len(set(keys)) == 18


def test_lock_is_released_when_a_bench_ends(tmp_path):
    run_bench(tiny_spec(n_seeds=1), tmp_path, jobs=1, progress=False)
    with DirectoryLock(tmp_path):  # free again; and now held by this process
        with pytest.raises(ValueError, match=r"^out = .*another bench, process \d+, holds"):
            run_bench(tiny_spec(n_seeds=1), tmp_path, jobs=1, progress=False)
    run_bench(tiny_spec(n_seeds=2), tmp_path, jobs=1, progress=False)
    assert (tmp_path / LOCK_FILE).read_text().strip() == str(os.getpid())


@pytest.mark.parametrize("orderings", [("paper", "fifo"), ("paper", "paper")])
def test_two_benches_started_together_never_mix_or_run_twice(tmp_path, orderings):
    out = tmp_path / "bench"
    procs = []
    for ordering in orderings:
        argv = [
            sys.executable,
            "-m",
            "regret_search_env.cli",
            *CLI_BENCH,
            "--seeds",
            "3",
            "--jobs",
            "1",
        ]
        argv += ["--ordering", ordering, "--out", str(out)]
        procs.append(subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE))
    errors = [p.communicate()[1].decode() for p in procs]
    codes = [p.returncode for p in procs]
    assert 0 in codes and set(codes) <= {0, 2}, errors
    if orderings[0] != orderings[1]:
        assert sorted(codes) == [0, 2], errors  # one of them is refused, whichever came last
    for code, err in zip(codes, errors, strict=True):
        if code == 2:
            assert "another bench" in err or "another configuration" in err
            assert err.count("\n") == 1
    config = json.loads((out / "config.json").read_text())
    assert config["ordering"] == orderings[codes.index(0)]
    records = load_runs(out / "runs.jsonl")
    assert {r["config"] for r in records} == {config_digest(config)}
    keys = [(r["team"], r["seed"]) for r in records]
    assert len(keys) == len(set(keys)) == 6  # every run computed and written once


# -- pool workers -------------------------------------------------------------------------------
def test_pool_workers_exit_when_the_bench_is_killed(tmp_path):
    out = tmp_path / "bench"
    bench = start_bench(out, seeds=100, jobs=2)
    try:
        main = psutil.Process(bench.pid)
        wait_for(lambda: line_count(out / "runs.jsonl") >= 2, what="runs from the pool")
        workers = main.children(recursive=True)
        assert len(workers) >= 2
    finally:
        bench.send_signal(signal.SIGKILL)
        bench.wait()
    _, alive = psutil.wait_procs(workers, timeout=5)
    for p in alive:  # clean up before failing
        p.kill()
    assert not alive, f"{len(alive)} workers still running 5 s after the bench was killed"


# -- the configuration and the records' fingerprint ---------------------------------------------
def test_deleted_config_cannot_pass_runs_off_as_another_configuration(bench_dir, capsys):
    (bench_dir / "config.json").unlink()
    err = cli_error([*CLI_BENCH, "--ordering", "fifo", "--out", str(bench_dir)], capsys)
    assert "holds 4 runs of another configuration" in err and "config.json" in err
    assert not (bench_dir / "config.json").exists()
    assert cli_entry([*CLI_BENCH, "--jobs", "1", "--out", str(bench_dir)]) == 0
    assert "4 runs found in" in capsys.readouterr().out.replace("\n", " ")
    assert json.loads((bench_dir / "config.json").read_text())["ordering"] == "paper"


def test_records_of_another_configuration_are_never_counted(bench_dir, capsys):
    before = json.loads((bench_dir / "summary.json").read_text())
    runs = bench_dir / "runs.jsonl"
    foreign = []
    for line in runs.read_text().splitlines():
        r = json.loads(line)
        r["config"] = "0123456789abcdef"
        r["metrics"] = {k: v + 1000.0 for k, v in r["metrics"].items()}
        r["seed"] += 1  # also a seed this bench has not run yet
        foreign.append(json.dumps(r))
    with runs.open("a") as f:
        f.write("\n".join(foreign) + "\n")
    assert cli_entry([*CLI_BENCH, "--seeds", "3", "--jobs", "1", "--out", str(bench_dir)]) == 0
    text = " ".join(capsys.readouterr().out.split())  # the console wraps long lines
    assert "4 records of another configuration ignored" in text and "2 to go" in text
    after = json.loads((bench_dir / "summary.json").read_text())
    assert all(r["n_seeds"] == 3 for r in after["rows"])
    digest = json.loads((bench_dir / "config.json").read_text())
    own = [r for r in load_runs(runs) if r["config"] == config_digest(digest)]
    assert len(own) == 6 and after["rows"] == json.loads(json.dumps(summarise(own)))
    first = {r["team"]: r for r in before["rows"]}
    assert all(r["metrics"]["team_cost"]["mean"] < 0 for r in after["rows"])  # not +1000s
    assert set(first) == {r["team"] for r in after["rows"]}


def test_old_records_without_a_fingerprint_resume_under_their_config(bench_dir, capsys):
    before = json.loads((bench_dir / "summary.json").read_text())
    runs = bench_dir / "runs.jsonl"
    old = [json.loads(line) for line in runs.read_text().splitlines()]
    for r in old:
        del r["config"]
    runs.write_text("".join(json.dumps(r) + "\n" for r in old))
    assert cli_entry([*CLI_BENCH, "--jobs", "1", "--out", str(bench_dir)]) == 0
    assert "4 runs found" in capsys.readouterr().out
    assert json.loads((bench_dir / "summary.json").read_text()) == before
    (bench_dir / "config.json").unlink()  # now nothing says which configuration made them
    err = cli_error([*CLI_BENCH, "--out", str(bench_dir)], capsys)
    assert "holds 4 runs of an unknown configuration" in err and "restore config.json" in err


def test_changed_configuration_says_how_to_continue(bench_dir, capsys):
    err = cli_error([*CLI_BENCH, "--ordering", "fifo", "--out", str(bench_dir)], capsys)
    assert "holds a bench of another configuration (it differs in ordering" in err
    assert "'paper' there, 'fifo' here" in err
    assert "run it with --ordering paper; or give a new --out" in err
    assert "is out of range" not in err
    argv = ["bench", "--scenario", SCENARIO, "--teams", "regret", "--out", str(bench_dir)]
    assert "run it with --teams regret,ev" in cli_error(argv, capsys)
    with pytest.raises(ValueError, match="cannot be continued with these flags"):
        run_bench(tiny_spec(), bench_dir, jobs=1, progress=False)  # overrides: no flag


# -- a cut-off last line ------------------------------------------------------------------------
def test_cut_off_last_line_is_set_aside_before_appending(tmp_path, capsys):
    run_bench(tiny_spec(n_seeds=2), tmp_path, jobs=1, progress=False)
    runs = tmp_path / "runs.jsonl"
    data = runs.read_bytes()
    last = data[:-1].rfind(b"\n") + 1
    fragment = data[last : last + 40]
    runs.write_bytes(data[:last] + fragment)  # killed while writing the fourth record
    assert len(load_runs(runs)) == 3  # the fragment is not a record (and not an error)
    summary = run_bench(tiny_spec(n_seeds=3), tmp_path, jobs=1, progress=False)
    aside = list(tmp_path.glob("runs.jsonl.fragment-*"))
    assert len(aside) == 1 and aside[0].read_bytes() == fragment
    lines = runs.read_bytes().split(b"\n")
    assert lines[-1] == b"" and all(json.loads(line) for line in lines[:-1])
    keys = [(r["team"], r["seed"]) for r in load_runs(runs)]
    assert len(keys) == len(set(keys)) == 6 and all(r["n_seeds"] == 3 for r in summary["rows"])


# -- malformed records --------------------------------------------------------------------------
NAN_METRIC = '{"scenario": "s", "team": "regret", "seed": 0, "metrics": {"team_cost": NaN}}'


@pytest.mark.parametrize(
    ("line", "says"),
    [
        (b'{"foo": 1}', "missing: scenario, team, seed, metrics"),
        (b"[1, 2]", "this is a JSON array"),
        (b"5", "this is a JSON number"),
        (b'"a string"', "this is a JSON string"),
        (NAN_METRIC.encode(), "metrics['team_cost'] = nan is out of range: expected a finite"),
        (NAN_METRIC.replace("NaN", "-Infinity").encode(), "metrics['team_cost'] = -inf"),
        (NAN_METRIC.replace("NaN", '"12"').encode(), "metrics['team_cost'] = '12'"),
        (NAN_METRIC.replace("NaN", "true").encode(), "metrics['team_cost'] = True"),
        (NAN_METRIC.replace('"seed": 0', '"seed": -1').encode(), "seed = -1"),
        (NAN_METRIC.replace('"seed": 0', '"seed": 1.5').encode(), "seed = 1.5"),
        (b'{"scenario": 1, "team": "t", "seed": 0, "metrics": {"x": 1}}', "scenario = 1"),
        (b'{"scenario": "s", "team": "t", "seed": 0, "metrics": {}}', "metrics = '{}'"),
        (b"\x00\xff\xfe garbage \x80", "UTF-8 text"),
        (b"{not json at all", "a JSON record (Expecting property name"),
    ],
    ids=[
        "object-without-fields",
        "array",
        "number",
        "string",
        "nan-metric",
        "infinite-metric",
        "string-metric",
        "boolean-metric",
        "negative-seed",
        "fractional-seed",
        "scenario-not-a-string",
        "no-metrics",
        "binary-garbage",
        "not-json",
    ],
)
def test_malformed_record_is_reported_with_file_and_line(bench_dir, capsys, line, says):
    runs = bench_dir / "runs.jsonl"
    lines = runs.read_bytes().split(b"\n")
    runs.write_bytes(b"\n".join([lines[0], line, *lines[1:]]))
    err = cli_error([*CLI_BENCH, "--out", str(bench_dir)], capsys)
    assert f"{runs} line 2" in err and says in err, err
    assert "fix or delete the malformed line(s)" in err
    with pytest.raises(ValueError, match="line 2"):
        load_runs(runs)
    summary = json.loads((bench_dir / "summary.json").read_text())
    assert all(math.isfinite(s["mean"]) for r in summary["rows"] for s in r["metrics"].values())


def test_several_malformed_lines_are_all_named(bench_dir, capsys):
    runs = bench_dir / "runs.jsonl"
    with runs.open("ab") as f:
        f.write(b"5\n[]\n{}\n")
    err = cli_error([*CLI_BENCH, "--out", str(bench_dir)], capsys)
    assert f"{runs} line 5" in err and "(also lines 6, 7)" in err


def test_record_missing_a_metric_of_its_row_is_refused(bench_dir, capsys):
    runs = bench_dir / "runs.jsonl"
    records = [json.loads(line) for line in runs.read_text().splitlines()]
    # The last record of the row in the file: the row's first record is the reference.
    target = max(i for i, r in enumerate(records) if r["team"] == "ev")
    del records[target]["metrics"]["team_cost"]
    runs.write_text("".join(json.dumps(r) + "\n" for r in records))
    err = cli_error([*CLI_BENCH, "--out", str(bench_dir)], capsys)
    assert f"{runs} line {target + 1}: metrics = " in err and "are not those of line" in err


# -- the output directory and its files ---------------------------------------------------------
def test_out_is_a_file(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    err = cli_error([*CLI_BENCH, "--out", str(tmp_path / "f")], capsys)
    assert f"out = '{tmp_path / 'f'}' is out of range: expected a directory (it is a file)" in err


def test_out_under_a_file(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    err = cli_error([*CLI_BENCH, "--out", str(tmp_path / "f" / "sub")], capsys)
    assert "expected a directory (a part of its path is a file)" in err


def test_out_in_an_unwritable_place(capsys):
    err = cli_error([*CLI_BENCH, "--out", "/sys/regret-search-bench"], capsys)
    assert "out = '/sys/regret-search-bench' is out of range" in err
    err = cli_error([*CLI_BENCH, "--out", "/sys"], capsys)  # exists, cannot be written
    assert "out = '/sys'" in err and "bench.lock" in err


def test_runs_file_is_a_directory(tmp_path, capsys):
    (tmp_path / "runs.jsonl").mkdir()
    err = cli_error([*CLI_BENCH, "--out", str(tmp_path)], capsys)
    assert f"runs.jsonl = '{tmp_path / 'runs.jsonl'}'" in err and "it is a directory" in err


@pytest.mark.parametrize(
    ("content", "says"),
    [
        (b"[]", "a JSON object (it is a JSON array)"),
        (b"", "it is not JSON: Expecting value: line 1 column 1"),
        (b"garbage{", "it is not JSON: Expecting value: line 1 column 1"),
        (b"\xff\xfe\x00", "it is not JSON"),
    ],
    ids=["array", "empty", "garbage", "binary"],
)
def test_config_file_that_is_not_a_configuration(bench_dir, capsys, content, says):
    path = bench_dir / "config.json"
    path.write_bytes(content)
    err = cli_error([*CLI_BENCH, "--out", str(bench_dir)], capsys)
    assert f"config.json = '{path}' is out of range" in err and says in err
    assert "delete it (the runs' own fingerprints then decide)" in err
    path.unlink()  # as the message says: the records' fingerprints decide
    assert cli_entry([*CLI_BENCH, "--jobs", "1", "--out", str(bench_dir)]) == 0
    assert "4 runs found" in capsys.readouterr().out


def test_config_file_is_a_directory(tmp_path, capsys):
    (tmp_path / "config.json").mkdir()
    err = cli_error([*CLI_BENCH, "--out", str(tmp_path)], capsys)
    assert "config.json = " in err and "it is a directory" in err


def test_summary_file_is_a_directory(tmp_path, capsys):
    (tmp_path / "summary.json").mkdir()
    err = cli_error([*CLI_BENCH, "--jobs", "1", "--out", str(tmp_path)], capsys)
    assert f"out = '{tmp_path}'" in err and "summary.json" in err
    assert len(load_runs(tmp_path / "runs.jsonl")) == 4  # the runs themselves are kept


def test_ppo_on_a_scenario_without_a_policy_fails_at_validation(tmp_path, capsys):
    with pytest.raises(ValueError, match=r"team 'ppo' cannot play .*scenario = 'path_planning'"):
        BenchSpec(("high_accuracy_low_cost", "path_planning"), ("ppo", "regret"), 1)
    argv = ["bench", "--scenario", "path_planning", "--teams", "ppo", "--seeds", "1"]
    err = cli_error([*argv, "--out", str(tmp_path / "o")], capsys)
    assert "shipped ppo policy" in err and not (tmp_path / "o").exists()


def test_learned_team_without_a_policy_fails_at_validation(tmp_path, capsys):
    argv = ["bench", "--teams", f"learned:{tmp_path / 'none'}", "--seeds", "1"]
    err = cli_error([*argv, "--out", str(tmp_path / "o")], capsys)
    assert "path = " in err and "a saved policy" in err and not (tmp_path / "o").exists()
