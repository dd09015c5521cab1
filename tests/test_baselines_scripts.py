"""The readable scripts of ``baselines/`` run as documented, tiny, each in a fresh process.

They are not part of the installed package: they are run as files (``python baselines/X.py``)
with the checkout on ``PYTHONPATH``, as a reader of the repository runs them.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from regret_search_env.agents.learned import LearnedAgent, read_metadata

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "baselines"


def _run(script: str, *args: str, cwd: Path, warnings_are_errors: bool = True):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    flags = ["-W", "error"] if warnings_are_errors else []
    return subprocess.run(
        [sys.executable, *flags, str(SCRIPTS / script), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=300,
    )


def _table_rows(stdout: str) -> dict[str, list[float]]:
    """``{team: [numbers...]}`` of the table's rows: the lines after its ``team`` header."""
    rows, inside = {}, False
    for line in stdout.splitlines():
        if line.startswith("team "):
            inside = True
        elif not line.strip():
            inside = False
        elif inside:
            match = re.match(r"(\S+(?: \(this run\))?)\s+(-?\d.*)$", line)
            assert match, line
            rows[match[1]] = [float(x) for x in re.findall(r"-?\d+(?:\.\d+)?", match[2])]
    return rows


def test_scripts_are_not_a_package():
    """``baselines/`` holds scripts, not an importable package (the wheel leaves it out)."""
    assert not (SCRIPTS / "__init__.py").exists()
    assert {p.name for p in SCRIPTS.glob("*.py")} == {
        "benchmark.py",
        "observation_check.py",
        "ppo_cleanrl.py",
        "ppo_sb3.py",
        "ppo_rllib.py",
    }
    for path in SCRIPTS.glob("*.py"):
        text = path.read_text()
        assert text.startswith('"""') and f"python baselines/{path.name}" in text, path.name
        assert 'if __name__ == "__main__":' in text, path.name


def test_benchmark_prints_paired_intervals(tmp_path):
    out = tmp_path / "bench"
    proc = _run(
        "benchmark.py",
        *("--seeds", "3", "--max-steps", "12", "--jobs", "1", "--out", str(out)),
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr
    assert "high_accuracy_low_cost: 3 paired seeds" in proc.stdout
    rows = _table_rows(proc.stdout)
    assert set(rows) == {"regret", "ev", "always", "never", "random"}
    assert len(rows["ev"]) == 9  # three metrics, each mean [lo, hi]; the reference: no diff
    for team in ("regret", "always", "never"):
        mean, lo, hi = rows[team][:3]
        assert lo <= mean <= hi
        d_mean, d_lo, d_hi = rows[team][9:12]
        assert d_lo <= d_mean <= d_hi
    # never asking the human costs more mission cost than the expected-value team, on every seed
    assert rows["never"][11] < 0
    assert (out / "runs.jsonl").read_text().count("\n") == 3 * 5  # resumable results kept


def test_benchmark_refuses_a_bad_team(tmp_path):
    proc = _run("benchmark.py", "--teams", "nobody", "--seeds", "2", cwd=tmp_path)
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    assert proc.stderr.startswith("benchmark.py: error: team = 'nobody'")
    assert proc.stderr.count("\n") == 1


@pytest.mark.slow
def test_ppo_sb3_trains_saves_and_evaluates(tmp_path):
    out = tmp_path / "policy"
    proc = _run(
        "ppo_sb3.py",
        *("--timesteps", "256", "--n-envs", "1", "--n-steps", "32", "--eval-seeds", "2"),
        *("--out", str(out)),
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr
    rows = _table_rows(proc.stdout)
    assert set(rows) == {"ppo (this run)", "ev", "regret"}
    agent = LearnedAgent.load(out)
    assert agent is not None and read_metadata(out)["backend"] == "sb3"
    assert read_metadata(out)["reward"] == "team"
    assert read_metadata(out)["command"].startswith("python baselines/ppo_sb3.py --timesteps 256")


@pytest.mark.slow
def test_ppo_cleanrl_trains_on_the_batched_simulator_saves_and_evaluates(tmp_path):
    """The CleanRL-style script: torch PPO on RobotVectorEnv, a safe policy, a paired table.

    Through SuperSuit's copies (``--engine supersuit``) it sees the same experience, so it
    writes the very same weights.
    """
    pytest.importorskip("torch")
    pytest.importorskip("supersuit")
    out = tmp_path / "policy"
    args = ("--timesteps", "4096", "--n-envs", "2", "--eval-seeds", "2")
    proc = _run("ppo_cleanrl.py", *args, "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr
    assert "PPO on 20 robot slots (2 episodes x 10 robots): 2 updates of 2,560" in proc.stdout
    assert re.search(r"update 2/2: reward per robot-step -?[\d.]+, \d+ episodes", proc.stdout)
    assert set(_table_rows(proc.stdout)) == {"ppo (this run)", "ev", "regret"}
    meta = read_metadata(out)
    assert meta["backend"] == "torch" and meta["timesteps"] == 5_120
    assert meta["command"].startswith("python baselines/ppo_cleanrl.py --timesteps 4096")
    agent = LearnedAgent.load(out)
    assert agent.metadata["network"]["output"] == "logits"
    other = tmp_path / "supersuit"
    proc = _run("ppo_cleanrl.py", *args, "--engine", "supersuit", "--out", str(other), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (other / "policy.npz").read_bytes() == (out / "policy.npz").read_bytes()


@pytest.mark.slow
def test_ppo_rllib_trains_saves_and_evaluates(tmp_path):
    pytest.importorskip("ray.rllib")
    out = tmp_path / "policy"
    proc = _run(
        "ppo_rllib.py",
        *("--timesteps", "100", "--train-batch-size", "50", "--eval-seeds", "2"),
        *("--out", str(out)),
        cwd=tmp_path,
        warnings_are_errors=False,  # Ray logs its own deprecation notes
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert "iteration 1:" in proc.stdout
    assert set(_table_rows(proc.stdout)) >= {"ppo (this run)", "ev", "regret"}
    assert read_metadata(out)["backend"] == "rllib"
    LearnedAgent.load(out)


@pytest.mark.slow
def test_observation_check_trains_each_variant_pairs_them_and_resumes(tmp_path, capsys):
    """The richer-observation check: a table paired to ``base``; a rerun trains nothing."""
    pytest.importorskip("stable_baselines3")
    out = tmp_path / "check.json"
    args = (
        *("--recipe", "defaults", "--timesteps", "2560", "--train-seeds", "1", "--eval-seeds", "2"),
        *("--scenario", "high_accuracy_low_cost", "--variants", "base,both", "--out", str(out)),
    )
    proc = _run("observation_check.py", *args, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr
    assert proc.stdout.count("robot-steps in") == 2
    rows = [line for line in proc.stdout.splitlines() if line.startswith("| `high")]
    assert [row.split("|")[2].strip() for row in rows] == ["base", "both"]
    assert rows[0].split("|")[6].strip() == "-" and "[" in rows[1].split("|")[6]
    saved = json.loads(out.read_text())["high_accuracy_low_cost"]
    assert set(saved) == {"base", "both"} and len(saved["both"]["0"]["episodes"]) == 2
    # In this process: the rerun trains nothing; a bad option; files not its results.
    spec = importlib.util.spec_from_file_location(
        "observation_check", SCRIPTS / "observation_check.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    capsys.readouterr()
    assert module.main(list(args)) == 0
    again = capsys.readouterr().out
    assert "robot-steps in" not in again and again.count("| `high") == 2
    with pytest.raises(SystemExit) as exc:
        module.parse_args(["--variants", "base,nope"])
    assert exc.value.code == 2
    text = out.read_text()
    for broken in (text[: len(text) // 2], "[]", text.replace('"episodes"', '"runs"', 1)):
        out.write_text(broken)
        with pytest.raises(SystemExit, match=f"--out {re.escape(str(out))} is not this check"):
            module.load_results(out)
        assert out.read_text() == broken  # left as it was
