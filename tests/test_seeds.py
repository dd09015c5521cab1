"""The seed ranges: no world that tuned the preset or a policy reports a result."""

from __future__ import annotations

import json

import pytest

from regret_search_env.cli import main
from regret_search_env.decision.presets import shipped_calibration
from regret_search_env.experiments.bench import BenchSpec
from regret_search_env.experiments.calibrate import calibrate
from regret_search_env.experiments.seeds import (
    CALIBRATION_SEEDS,
    EVALUATION_SEEDS,
    SEED_RANGES,
    TRAINING_SEEDS,
    check_evaluation_seeds,
    evaluation_seeds,
)
from regret_search_env.training.common import MAX_N_ENVS, MAX_SEED, TRAIN_SEED_OFFSET


def test_the_ranges_are_disjoint_and_ordered() -> None:
    for i, a in enumerate(SEED_RANGES):
        assert a.start < a.stop
        for b in SEED_RANGES[i + 1 :]:
            assert not a.overlaps(b) and not b.overlaps(a)
    assert not EVALUATION_SEEDS.overlaps(CALIBRATION_SEEDS)
    assert not EVALUATION_SEEDS.overlaps(TRAINING_SEEDS)
    # overlaps() itself can say yes
    assert CALIBRATION_SEEDS.overlaps(CALIBRATION_SEEDS)


def test_training_seeds_stay_in_the_training_range() -> None:
    assert TRAIN_SEED_OFFSET == TRAINING_SEEDS.start
    assert TRAIN_SEED_OFFSET + 0 in TRAINING_SEEDS
    assert TRAIN_SEED_OFFSET + MAX_SEED + MAX_N_ENVS - 1 in TRAINING_SEEDS


def test_the_shipped_calibration_used_calibration_seeds_only() -> None:
    cal = shipped_calibration()
    used = cal["search"]["seeds"] + cal["verification"]["seeds"]
    assert used and all(s in CALIBRATION_SEEDS for s in used)
    assert not any(s in EVALUATION_SEEDS for s in used)


def test_calibrate_refuses_verification_seeds_outside_the_calibration_range(tmp_path) -> None:
    with pytest.raises(ValueError, match=r"--verify-seeds = 9999 .*\[2, 9992\]"):
        calibrate(search_seeds=8, verify_seeds=9999, out=tmp_path / "c.json")


def test_bench_runs_evaluation_seeds_by_default_and_refuses_others() -> None:
    spec = BenchSpec(("high_accuracy_low_cost",), ("ev",), n_seeds=3)
    assert list(spec.seeds()) == [10_000, 10_001, 10_002]
    assert {t["seed"] for t in spec.tasks()} == set(evaluation_seeds(3))
    for first in (0, 9_999, 999_999, 2_000_000):
        with pytest.raises(ValueError, match=r"--first-seed .*evaluation seeds \[10000, 1000000\)"):
            BenchSpec(("high_accuracy_low_cost",), ("ev",), n_seeds=2, first_seed=first)
    assert BenchSpec(("high_accuracy_low_cost",), ("ev",), 2, first_seed=999_998).seeds()[-1] == (
        999_999
    )


def test_check_evaluation_seeds_edges() -> None:
    assert check_evaluation_seeds(10_000, 1) == range(10_000, 10_001)
    with pytest.raises(ValueError, match="--first-seed"):
        check_evaluation_seeds(-1, 1)
    with pytest.raises(ValueError, match="seeds"):
        check_evaluation_seeds(10_000, 0)


def test_cli_refuses_a_calibration_seed_in_one_line(capsys, tmp_path) -> None:
    from regret_search_env.cli import cli_entry

    argv = ["bench", "--seeds", "2", "--first-seed", "0", "--out", str(tmp_path / "b")]
    assert cli_entry(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--first-seed = 0" in err and "calibration seeds" in err
    assert not (tmp_path / "b").exists()


def test_bench_summary_records_its_seeds(tmp_path) -> None:
    argv = ["bench", "--seeds", "2", "--first-seed", "20000", "--jobs", "1"]
    assert main([*argv, "--teams", "never", "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["seeds"] == {
        "first": 20_000, "count": 2, "name": "evaluation", "start": 10_000, "stop": 1_000_000
    }  # fmt: skip
    seeds = {
        json.loads(line)["seed"] for line in (tmp_path / "runs.jsonl").read_text().splitlines()
    }
    assert seeds == {20_000, 20_001}
