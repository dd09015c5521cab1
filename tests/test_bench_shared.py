"""Several benches on one pool (``run_benches``, as ``reproduce`` runs its two).

The shared pool plays every bench's episodes and draws their figures in its workers; each
bench must still write exactly what it writes alone (records, summary, table, figures),
lock its directory before any episode runs, and stop at a problem with its files.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from regret_search_env.experiments.bench import (
    BenchSpec,
    load_runs,
    replay_figure_names,
    run_bench,
    run_benches,
)
from regret_search_env.experiments.store import DirectoryLock

RULES = ("declared", "all_cells")
FILES = ("config.json", "summary.json", "table.md", "pareto.png", "queue_timeline.png", "path.png")


def spec_of(rule: str, n_seeds: int = 2) -> BenchSpec:
    """A small bench with a multi-robot scenario and path_planning: every figure is drawn."""
    return BenchSpec(
        scenarios=("high_accuracy_low_cost", "path_planning"),
        teams=("regret", "ev"),
        n_seeds=n_seeds,
        overrides={"max_steps": 30, "stop_rule": rule},
    )


def runs_without_times(path):
    """The records of ``path`` as a sorted list, the wall time left out (it always differs)."""
    return sorted(
        json.dumps({k: v for k, v in r.items() if k != "seconds"}, sort_keys=True)
        for r in load_runs(path)
    )


def test_shared_pool_writes_what_each_bench_writes_alone(tmp_path):
    """Records, summary, table and figures (drawn in the workers) are those of one bench at a
    time in this process, byte for byte."""
    alone = [run_bench(spec_of(r), tmp_path / "alone" / r, jobs=1, progress=False) for r in RULES]
    shared = run_benches(
        [(spec_of(r), tmp_path / "shared" / r) for r in RULES], jobs=2, progress=False
    )
    assert shared == alone
    assert replay_figure_names(spec_of("declared")) == ["queue_timeline", "path"]
    for rule in RULES:
        a, b = tmp_path / "alone" / rule, tmp_path / "shared" / rule
        for name in FILES:
            assert (b / name).read_bytes() == (a / name).read_bytes(), f"{rule}/{name}"
        assert runs_without_times(b / "runs.jsonl") == runs_without_times(a / "runs.jsonl")
        assert len(load_runs(b / "runs.jsonl")) == 2 * 2 * 2


def test_shared_pool_resumes_each_bench_on_its_own(tmp_path, capsys):
    """A bench already complete and one half done: only the missing runs are played."""
    run_bench(spec_of("declared"), tmp_path / "declared", jobs=1, progress=False)
    run_bench(spec_of("all_cells", n_seeds=1), tmp_path / "all_cells", jobs=1, progress=False)
    capsys.readouterr()
    run_benches(
        [(spec_of(r), tmp_path / r) for r in RULES],
        jobs=2,
        progress=False,
        labels=[f"stop rule {r!r}" for r in RULES],
    )
    out = capsys.readouterr().out
    assert f"stop rule 'declared': {tmp_path / 'declared'}/" in out
    assert "resuming: 8 runs found" in out and "resuming: 4 runs found" in out
    assert "4 to go" in out and "0 to go" in out
    for rule in RULES:
        keys = [
            (r["team"], r["scenario"], r["seed"]) for r in load_runs(tmp_path / rule / "runs.jsonl")
        ]
        assert len(keys) == len(set(keys)) == 8  # nothing run twice
        assert (tmp_path / rule / "pareto.png").stat().st_size > 5000


def test_every_directory_is_locked_before_any_episode(tmp_path):
    """The second bench's directory is busy: refused at once, the first bench runs nothing."""
    (tmp_path / "all_cells").mkdir()
    with DirectoryLock(tmp_path / "all_cells"):
        with pytest.raises(ValueError, match=r"^out = .*another bench"):
            run_benches([(spec_of(r), tmp_path / r) for r in RULES], jobs=2, progress=False)
    assert load_runs(tmp_path / "declared" / "runs.jsonl") == []
    # Released on the refusal: the first bench's directory is free again.
    run_bench(spec_of("declared", n_seeds=1), tmp_path / "declared", jobs=1, progress=False)


def test_a_figure_that_cannot_be_written_in_a_worker_is_refused_by_name(tmp_path):
    """A problem a worker meets with ``out`` is the bench's one-line ValueError."""
    (tmp_path / "declared" / "path.png").mkdir(parents=True)
    with pytest.raises(ValueError, match=r"^out = .*declared.*path\.png"):
        run_benches([(spec_of(r), tmp_path / r) for r in RULES], jobs=2, progress=False)
    assert len(load_runs(tmp_path / "declared" / "runs.jsonl")) == 8  # the runs are kept


@pytest.mark.parametrize(("jobs", "drawn_here"), [(2, False), (1, True)])
def test_figures_are_drawn_in_the_workers(tmp_path, jobs, drawn_here):
    """With a pool the figures are drawn by its workers: this process never loads matplotlib."""
    code = (
        "import sys\n"
        "from regret_search_env.experiments.bench import BenchSpec, run_benches\n"
        "specs = [BenchSpec(('high_accuracy_low_cost',), ('regret', 'ev'), 1, "
        f"overrides={{'max_steps': 12, 'stop_rule': r}}) for r in {RULES!r}]\n"
        f"run_benches([(s, {str(tmp_path)!r} + '/' + r) for s, r in zip(specs, {RULES!r})], "
        f"jobs={jobs}, progress=False)\n"
        "print('matplotlib' in sys.modules)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    assert done.stdout.split()[-1] == str(drawn_here)
    for rule in RULES:
        assert (tmp_path / rule / "queue_timeline.png").stat().st_size > 5000
