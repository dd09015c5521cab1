"""The safe policy format: the shipped policies act as the SB3 models they were written from.

``tests/data/sb3/`` keeps the two SB3 ``model.zip`` files that ``regret-search train`` wrote
beside the shipped policies (the package ships ``policy.npz`` + ``metadata.json`` only); they
are our own files, read here with the trusted opt-in.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import tomllib

from regret_search_env.agents import make_team
from regret_search_env.agents.learned import (
    POLICIES_DIR,
    POLICY_FORMAT,
    RAW_FORMAT,
    LearnedAgent,
    MlpPolicy,
    export_policy,
    policy_digest,
    policy_files,
    read_metadata,
    shipped_policy,
)
from regret_search_env.regret_search_v0 import parallel_env

ROOT = Path(__file__).resolve().parents[1]
PAPER_SCENARIOS = ("high_accuracy_low_cost", "low_accuracy_high_cost")


def raw_policy(scenario: str, directory: Path) -> Path:
    """The 0.1 shipped policy of ``scenario``: SB3's model.zip and its raw metadata."""
    directory.mkdir(parents=True)
    shutil.copy(ROOT / "tests" / "data" / "sb3" / f"ppo_{scenario}.zip", directory / "model.zip")
    meta = read_metadata(shipped_policy(scenario))
    for key in ("network", "converted_from"):
        meta.pop(key, None)
    meta["format"] = RAW_FORMAT
    (directory / "metadata.json").write_text(json.dumps(meta))
    return directory


def episode_observations(scenario: str, seeds=(0, 1)) -> np.ndarray:
    """Every robot's observation at every step of episodes of several teams."""
    obs = []
    for team in ("ppo", "regret", "ev", "random"):
        for seed in seeds:
            env, agent = make_team(team, scenario, seed=seed)
            o, _ = env.reset(seed=seed)
            agent.reset(seed)
            while env.agents:
                obs.extend(o.values())
                o, *_ = env.step(agent.act(o))
    return np.array(obs, dtype=np.float32)


def random_observations(scenario: str, n: int, seed: int = 0) -> np.ndarray:
    """``n`` observations drawn uniformly inside the observation space's bounds."""
    env = parallel_env(scenario)
    space = env.observation_space(env.possible_agents[0])
    rng = np.random.default_rng(seed)
    return rng.uniform(space.low, space.high, size=(n, space.shape[0])).astype(np.float32)


@pytest.mark.parametrize("scenario", PAPER_SCENARIOS)
def test_shipped_policies_act_as_the_sb3_models_they_came_from(scenario, tmp_path):
    pytest.importorskip("stable_baselines3")
    sb3 = LearnedAgent.load(raw_policy(scenario, tmp_path / "raw"), trusted=True)
    safe = LearnedAgent.load(shipped_policy(scenario))
    assert isinstance(safe._probs, MlpPolicy)
    for obs in (episode_observations(scenario), random_observations(scenario, 2_000)):
        assert len(obs) >= 1_000
        p_sb3, p_safe = sb3.action_probabilities(obs), safe.action_probabilities(obs)
        assert (p_sb3.argmax(axis=1) == p_safe.argmax(axis=1)).all()
        assert np.abs(p_sb3 - p_safe).max() < 1e-6
    assert safe.act({"robot_0": obs[0]}) == sb3.act({"robot_0": obs[0]})


def test_the_shipped_policies_are_the_safe_files_only():
    for scenario in PAPER_SCENARIOS:
        path = shipped_policy(scenario)
        assert sorted(p.name for p in path.iterdir()) == ["metadata.json", "policy.npz"]
        meta = read_metadata(path)
        assert meta["format"] == POLICY_FORMAT and meta["command"].startswith("regret-search")
        assert policy_files(path) == [path / "metadata.json", path / "policy.npz"]
    package_data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "**/*.npz" in package_data["package-data"]["regret_search_env"]
    assert not list(POLICIES_DIR.rglob("*.zip")) and not list(POLICIES_DIR.rglob("*.pkl"))


def test_convert_policy_makes_the_shipped_policy_from_the_sb3_model(tmp_path):
    pytest.importorskip("stable_baselines3")
    from regret_search_env.cli import main

    scenario = "low_accuracy_high_cost"
    raw = raw_policy(scenario, tmp_path / "raw")
    out = tmp_path / "safe"
    assert main(["convert-policy", str(raw), "--out", str(out), "--trust-policy-file"]) == 0
    shipped = shipped_policy(scenario)
    assert (out / "policy.npz").read_bytes() == (shipped / "policy.npz").read_bytes()
    converted, meta = read_metadata(out), read_metadata(shipped)
    assert converted.pop("converted_from") == {
        "file": "model.zip",
        "policy_digest": policy_digest(raw),
    }
    meta.pop("converted_from", None)
    assert converted == meta
    with pytest.raises(ValueError, match=r"out = .*overwrite"):
        export_policy(raw, out, trusted=True)
    with pytest.raises(ValueError, match=r"trusted = False .*executes code"):
        export_policy(raw, tmp_path / "other")


def test_the_ppo_team_runs_without_torch_or_stable_baselines3():
    prelude = "import sys\nfor m in ('torch', 'stable_baselines3', 'ray'): sys.modules[m] = None"
    code = f"{prelude}\nfrom regret_search_env.cli import cli_entry\nraise SystemExit(cli_entry(["
    code += "'run', '--team', 'ppo', '--scenario', 'low_accuracy_high_cost']))"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stderr
    assert "team_cost" in proc.stdout and proc.stderr == ""


def test_a_raw_policy_needs_the_rl_extra_said_in_one_line(tmp_path):
    pytest.importorskip("stable_baselines3")
    raw = raw_policy("high_accuracy_low_cost", tmp_path / "raw")
    prelude = "import sys\nsys.modules['stable_baselines3'] = None"
    code = f"{prelude}\nfrom regret_search_env.cli import cli_entry\nraise SystemExit(cli_entry("
    code += f"['run', '--team', 'learned:{raw}', '--trust-policy-file']))"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "regret-search: error: a raw Stable-Baselines3 model needs the rl extra "
        "(stable_baselines3 is missing): pip install 'regret-search-env[rl]'"
    ]
