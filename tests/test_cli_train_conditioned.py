"""regret-search train --workload-weight-range and fold-weight: a conditioned policy by CLI."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3", reason="needs the rl extra (stable-baselines3)")

from regret_search_env.cli.main import cli_entry as main


def test_train_a_range_then_fold_a_weight_and_play_it(tmp_path: Path, capsys) -> None:
    """The CLI trains a weight-conditioned policy, folds one weight and plays the result."""
    src, folded = tmp_path / "conditioned", tmp_path / "at_0.2"
    argv = ["train", "--scenario", "high_accuracy_low_cost", "--station", "ev",
            "--workload-weight-range", "0,0.38", "--timesteps", "256", "--n-envs", "1",
            "--checkpoint-freq", "0", "--no-progress", "--out", str(src)]  # fmt: skip
    assert main(argv) == 0
    meta = json.loads((src / "metadata.json").read_text())
    assert meta["conditioned"]["range"] == [0.0, 0.38]
    assert "--workload-weight-range 0,0.38" in meta["command"]
    assert "fold-weight" in capsys.readouterr().out
    assert main(["fold-weight", str(src), "--weight", "0.2", "--out", str(folded)]) == 0
    folded_meta = json.loads((folded / "metadata.json").read_text())
    assert folded_meta["workload_weight"] == 0.2
    assert folded_meta["observation"]["shape"] == [meta["observation"]["shape"][0] - 1]
    team = f"learned:{folded}"
    assert main(["run", "--team", team, "--scenario", "high_accuracy_low_cost", "--seed", "3"]) == 0


@pytest.mark.parametrize(
    ("argv", "flag", "allowed"),
    [
        (["--workload-weight-range", "0.3,0.1"], "--workload-weight-range", "0 <= LO < HI"),
        (["--workload-weight-range", "a,b"], "--workload-weight-range", "two numbers"),
        (
            ["--workload-weight-range", "0,1", "--workload-weight", "0.2"],
            "--workload-weight-range",
            "not given with --workload-weight",
        ),
        (
            ["--workload-weight-range", "0,1", "--reward", "mission"],
            "--workload-weight-range",
            "none with --reward mission",
        ),
        (
            ["--workload-weight-range", "0,1", "--backend", "rllib"],
            "--workload-weight-range",
            "not given with --backend rllib",
        ),
    ],
)
def test_bad_ranges_are_refused_by_name(tmp_path: Path, capsys, argv, flag, allowed) -> None:
    """A bad range or a clash ends in one line naming the flag, before any training."""
    assert main(["train", "--out", str(tmp_path / "p"), *argv]) == 2
    err = capsys.readouterr().err
    assert flag in err and allowed in err
    assert not (tmp_path / "p").exists()


def test_fold_weight_refuses_a_weight_outside_the_range_and_an_existing_policy(
    tmp_path: Path, capsys
) -> None:
    """fold-weight: the weight inside the training range; no silent overwrite."""
    src = tmp_path / "conditioned"
    argv = ["train", "--scenario", "high_accuracy_low_cost", "--station", "ev",
            "--workload-weight-range", "0,0.38", "--timesteps", "256", "--n-envs", "1",
            "--checkpoint-freq", "0", "--no-progress", "--out", str(src)]  # fmt: skip
    assert main(argv) == 0
    capsys.readouterr()
    assert main(["fold-weight", str(src), "--weight", "0.5", "--out", str(tmp_path / "f")]) == 2
    assert "0.38" in capsys.readouterr().err
    assert main(["fold-weight", str(src), "--weight", "0.1", "--out", str(tmp_path / "f")]) == 0
    assert main(["fold-weight", str(src), "--weight", "0.1", "--out", str(tmp_path / "f")]) == 2
    assert "--overwrite" in capsys.readouterr().err
    flags = ["--weight", "0.1", "--out", str(tmp_path / "f"), "--overwrite"]
    assert main(["fold-weight", str(src), *flags]) == 0
    assert (
        main(["fold-weight", str(tmp_path / "f"), "--weight", "0.1", "--out", str(tmp_path / "g")])
        == 2
    )
    assert "weight-conditioned" in capsys.readouterr().err
