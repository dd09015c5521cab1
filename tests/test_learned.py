"""Learned baselines: SB3 (PPO, DQN) and RLlib training, LearnedAgent, the shipped policies.

Kept small: a few thousand robot-steps per algorithm, one RLlib iteration with a tiny batch
on a local Ray with no remote env runners.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from gymnasium import spaces

from regret_search_env.agents import make_team, run_episode
from regret_search_env.agents.learned import (
    POLICIES_DIR,
    POLICY_FORMAT,
    RAW_FORMAT,
    LearnedAgent,
    check_compatible,
    policy_digest,
    read_metadata,
    shipped_policy,
)
from regret_search_env.env.observation import OBSERVATION_VERSION
from regret_search_env.regret_search_v0 import parallel_env

PAPER_SCENARIOS = ("high_accuracy_low_cost", "low_accuracy_high_cost")
SMALL_PPO = {"n_steps": 32, "batch_size": 64, "n_epochs": 1}
SMALL_DQN = {"learning_starts": 200, "batch_size": 32, "buffer_size": 5_000}

pytestmark = pytest.mark.slow


def _observations(scenario, seeds=(0, 1)):
    """Every robot's observation over episodes of the ``random`` team (float32, (N, 16))."""
    obs = []
    for seed in seeds:
        env, agent = make_team("random", scenario, seed=seed)
        o, _ = env.reset(seed=seed)
        while env.agents:
            obs.extend(o.values())
            o, *_ = env.step(agent.act(o))
    return np.array(obs, dtype=np.float32)


def _episode_actions(env, agent, seed):
    """Every action ``agent`` takes in one episode of ``env`` from ``seed``."""
    observations, _ = env.reset(seed=seed)
    taken = []
    while env.agents:
        actions = agent.act(observations)
        taken.append(actions)
        observations, *_ = env.step(actions)
    return taken, env.metrics()


class _ModelAgent:
    """The in-memory SB3 model acting for every robot (before it is saved and loaded)."""

    def __init__(self, model):
        self.model = model

    def act(self, observations):
        names = list(observations)
        obs = np.stack([observations[a] for a in names])
        actions, _ = self.model.predict(obs, deterministic=True)
        pending = obs[:, 3] > 0.5
        return {a: int(x) if p else 0 for a, x, p in zip(names, actions, pending, strict=True)}


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory):
    from regret_search_env.training.sb3 import train

    out = tmp_path_factory.mktemp("ppo")
    model = train(
        "ppo",
        "high_accuracy_low_cost",
        "regret",
        2_000,
        0,
        out,
        n_envs=2,
        checkpoint_freq=1_000,
        progress_bar=False,
        hyper=SMALL_PPO,
    )
    return out, model


def test_ppo_trains_and_saves(ppo_run):
    out, model = ppo_run
    assert model.num_timesteps >= 2_000
    assert (out / "model.zip").is_file() and (out / "policy.npz").is_file()
    assert list((out / "checkpoints").glob("ppo_*_steps.zip")), "no periodic checkpoint"
    meta = read_metadata(out)
    assert meta["format"] == POLICY_FORMAT
    assert [layer["outputs"] for layer in meta["network"]["layers"]] == [64, 64, 2]
    assert meta["backend"] == "sb3" and meta["algo"] == "ppo"
    assert meta["scenario"] == "high_accuracy_low_cost" and meta["station"] == "regret"
    assert meta["observation"]["version"] == OBSERVATION_VERSION
    assert meta["observation"]["shape"] == [16]
    assert meta["action_space"] == {"type": "Discrete", "n": 2}
    assert {"stable-baselines3", "torch", "supersuit", "regret-search-env"} <= set(
        meta["libraries"]
    )
    assert meta["training_seconds"] > 0 and meta["timesteps"] >= 2_000


def test_dqn_trains_and_saves(tmp_path):
    from regret_search_env.training.sb3 import train

    model = train(
        "dqn",
        "low_accuracy_high_cost",
        "ev",
        2_000,
        1,
        tmp_path,
        n_envs=1,
        checkpoint_freq=0,
        progress_bar=False,
        hyper=SMALL_DQN,
    )
    assert model.num_timesteps >= 2_000
    agent = LearnedAgent.load(tmp_path / "model.zip")  # the directory's safe policy
    assert read_metadata(tmp_path)["algo"] == "dqn"
    assert read_metadata(tmp_path)["network"]["output"] == "q_values"
    # The numpy network acts as SB3's Q-network (greedy) on real observations.
    obs = _observations("low_accuracy_high_cost")
    sb3_actions, _ = model.predict(obs, deterministic=True)
    assert (agent.action_probabilities(obs).argmax(axis=1) == sb3_actions).all()
    env, agent = make_team(f"learned:{tmp_path}", "low_accuracy_high_cost")
    assert env.station_model.name == "ev"
    run_episode(env, agent, seed=0)


def test_saved_model_round_trips_and_acts_identically(ppo_run):
    out, model = ppo_run
    env = parallel_env("high_accuracy_low_cost", station="regret")
    before, m_before = _episode_actions(env, _ModelAgent(model), seed=5)
    agent = LearnedAgent.load(out, env)
    after, m_after = _episode_actions(env, agent, seed=5)
    assert before == after
    assert m_before == m_after
    # Deterministic by default: the same again, and the same through the team name.
    env2, team_agent = make_team(f"learned:{out}", "high_accuracy_low_cost")
    again, _ = _episode_actions(env2, team_agent, seed=5)
    assert again == after


def test_stochastic_agent_is_reproducible_by_seed(ppo_run):
    out, _ = ppo_run
    env = parallel_env("high_accuracy_low_cost", station="regret")
    agent = LearnedAgent.load(out, env, deterministic=False)
    agent.reset(3)
    first, _ = _episode_actions(env, agent, seed=1)
    agent.reset(3)
    second, _ = _episode_actions(env, agent, seed=1)
    assert first == second


def test_mismatched_layout_version_is_refused(ppo_run, tmp_path):
    out, _ = ppo_run
    copy = tmp_path / "old"
    shutil.copytree(out, copy)
    meta = json.loads((copy / "metadata.json").read_text())
    meta["observation"]["version"] = OBSERVATION_VERSION + 1
    (copy / "metadata.json").write_text(json.dumps(meta))
    env = parallel_env("high_accuracy_low_cost")
    with pytest.raises(ValueError, match="observation layout version"):
        LearnedAgent.load(copy, env)
    with pytest.raises(ValueError, match="observation layout version"):
        make_team(f"learned:{copy}", "high_accuracy_low_cost")


class _OtherEnv:
    """An env with another observation shape and action space."""

    possible_agents = ("robot_0",)

    def observation_space(self, agent):
        return spaces.Box(-1.0, 1.0, shape=(17,), dtype=np.float32)

    def action_space(self, agent):
        return spaces.Discrete(3)


def test_mismatched_shape_and_action_space_are_refused(ppo_run):
    out, _ = ppo_run
    with pytest.raises(ValueError) as err:
        LearnedAgent.load(out, _OtherEnv())
    message = str(err.value)
    assert "observation shape: [16] vs [17]" in message
    assert "action space" in message and "'n': 2" in message and "'n': 3" in message


def _as_raw(policy, copy):
    """A copy of ``policy`` as 0.1 wrote it: the SB3 model and metadata, no policy.npz."""
    shutil.copytree(policy, copy)
    (copy / "policy.npz").unlink()
    meta = json.loads((copy / "metadata.json").read_text())
    meta.pop("network")
    meta["format"] = RAW_FORMAT
    (copy / "metadata.json").write_text(json.dumps(meta))
    return copy


@pytest.mark.parametrize("raw", [False, True], ids=["safe", "raw-trusted"])
def test_model_spaces_are_checked_not_only_the_metadata(ppo_run, tmp_path, raw):
    out, _ = ppo_run
    copy = _as_raw(out, tmp_path / "forged") if raw else shutil.copytree(out, tmp_path / "forged")
    meta = json.loads((copy / "metadata.json").read_text())
    # The metadata claims the other env's layout; the saved model still has 16 inputs.
    meta["observation"].update(shape=[17], low=[-1.0] * 17, high=[1.0] * 17)
    meta["action_space"] = {"type": "Discrete", "n": 3}
    (copy / "metadata.json").write_text(json.dumps(meta))
    match = (
        r"the model in .* does not match .*observation shape"
        if raw
        else r"network.layers\[0\].inputs = 16 .*observation.shape = \[17\]"
    )
    with pytest.raises(ValueError, match=match):
        LearnedAgent.load(copy, _OtherEnv(), trusted=raw)


def test_the_trusted_opt_in_loads_a_raw_sb3_model_we_wrote(ppo_run, tmp_path):
    out, _ = ppo_run
    raw = _as_raw(out, tmp_path / "raw")
    with pytest.raises(ValueError, match="trust-policy-file"):
        LearnedAgent.load(raw)
    env = parallel_env("high_accuracy_low_cost", station="regret")
    trusted, _ = _episode_actions(env, LearnedAgent.load(raw, env, trusted=True), seed=4)
    safe, _ = _episode_actions(env, LearnedAgent.load(out, env), seed=4)
    assert trusted == safe
    env, agent = make_team(f"learned:{raw}", "high_accuracy_low_cost", trusted=True)
    assert run_episode(env, agent, seed=0)["duration_steps"] > 0


def test_compatibility_message_names_every_difference():
    env = parallel_env("high_accuracy_low_cost")
    meta = json.loads(json.dumps(read_metadata(shipped_policy("high_accuracy_low_cost"))))
    check_compatible(meta, env)  # the shipped policy fits
    meta["observation"]["version"] = OBSERVATION_VERSION + 1
    meta["observation"]["shape"] = [20]
    meta["observation"]["fields"][2] = "cell_posterior"
    meta["action_space"] = {"type": "MultiBinary"}
    with pytest.raises(ValueError) as err:
        check_compatible(meta, env)
    message = str(err.value)
    assert f"observation layout version (OBSERVATION_VERSION): {OBSERVATION_VERSION + 1}" in message
    assert "observation shape: [20] vs [16]" in message
    assert "observation fields: entry 2 is 'cell_posterior' vs 'cell_prior'" in message
    assert "action space: {'type': 'MultiBinary'} vs {'type': 'Discrete', 'n': 2}" in message


@pytest.mark.parametrize("scenario", PAPER_SCENARIOS)
def test_shipped_policies_load_and_run_an_episode(scenario):
    path = shipped_policy(scenario)
    assert path.parent == POLICIES_DIR
    meta = read_metadata(path)
    assert meta["scenario"] == scenario and meta["algo"] == "ppo"
    env, agent = make_team("ppo", scenario)
    assert agent.name == "ppo" and env.station_model.name == meta["station"]
    metrics = run_episode(env, agent, seed=0)
    assert metrics["duration_steps"] > 0


def test_no_shipped_policy_is_refused_with_the_available_ones():
    with pytest.raises(ValueError, match="shipped ppo policy"):
        make_team("ppo", "path_planning")


def test_rllib_one_iteration_checkpoint_loads_as_an_agent(tmp_path):
    pytest.importorskip("ray.rllib")
    from regret_search_env.training.rllib import train_rllib

    out = train_rllib(
        "high_accuracy_low_cost",
        "regret",
        1,
        0,
        tmp_path,
        num_env_runners=0,
        train_batch_size=50,
        minibatch_size=50,
        num_epochs=1,
        num_cpus=1,
        log=None,
    )
    meta = read_metadata(out)
    assert meta["backend"] == "rllib" and meta["hyperparameters"]["iterations"] == 1
    assert meta["timesteps"] >= 500  # 50 env steps of 10 robots
    env = parallel_env("high_accuracy_low_cost", station="regret")
    agent = LearnedAgent.load(out, env)
    first, _ = _episode_actions(env, agent, seed=2)
    second, _ = _episode_actions(env, agent, seed=2)
    assert first == second
    env, agent = make_team(f"learned:{out}", "high_accuracy_low_cost")
    assert run_episode(env, agent, seed=0)["duration_steps"] > 0
    # The safe policy (numpy) is the checkpoint's RLModule: same probabilities.
    assert meta["format"] == POLICY_FORMAT and (out / "checkpoint").is_dir()
    obs = _observations("high_accuracy_low_cost", seeds=(0,))
    safe = LearnedAgent.load(out).action_probabilities(obs)
    raw = _as_raw(out, tmp_path / "raw_rllib")
    trusted = LearnedAgent.load(raw, trusted=True).action_probabilities(obs)
    assert (safe.argmax(axis=1) == trusted.argmax(axis=1)).all()
    assert np.abs(safe - trusted).max() < 1e-6


def test_cli_train_and_run_with_a_learned_team(tmp_path, capsys):
    from regret_search_env.cli import main

    out = tmp_path / "cli"
    argv = ["train", "--algo", "ppo", "--scenario", "low_accuracy_high_cost", "--station", "ev"]
    argv += ["--timesteps", "500", "--n-envs", "1", "--out", str(out), "--no-progress"]
    argv += ["--checkpoint-freq", "0"]
    assert main(argv) == 0
    assert (out / "model.zip").is_file() and (out / "policy.npz").is_file()
    with pytest.raises(ValueError, match=r"out \(--out\) = .*--overwrite"):
        main(argv)  # an existing policy is not replaced silently
    assert main([*argv, "--overwrite"]) == 0
    assert main(["run", "--scenario", "low_accuracy_high_cost", "--team", f"learned:{out}"]) == 0
    assert main(["run", "--scenario", "high_accuracy_low_cost", "--team", "ppo"]) == 0
    assert "team_cost" in capsys.readouterr().out


def test_bench_accepts_learned_teams(tmp_path):
    from regret_search_env.experiments.bench import BenchSpec, run_bench

    spec = BenchSpec(scenarios=("low_accuracy_high_cost",), teams=("ppo", "never"), n_seeds=2)
    summary = run_bench(spec, tmp_path, jobs=1, progress=False)
    teams = {r["team"] for r in summary["rows"]}
    assert teams == {"ppo", "never"}
    config = json.loads((tmp_path / "config.json").read_text())
    shipped = policy_digest(shipped_policy("low_accuracy_high_cost"))
    assert config["policies"] == {"ppo/low_accuracy_high_cost": shipped}


def test_bench_refuses_to_mix_runs_of_a_policy_retrained_in_place(ppo_run, tmp_path):
    from regret_search_env.experiments.bench import BenchSpec, run_bench

    out, _ = ppo_run
    policy = tmp_path / "policy"
    shutil.copytree(out, policy)
    spec = BenchSpec(
        scenarios=("high_accuracy_low_cost",),
        teams=(f"learned:{policy}",),
        n_seeds=1,
        overrides={"max_steps": 10},
    )
    results = tmp_path / "results"
    run_bench(spec, results, jobs=1, progress=False)
    before = policy_digest(policy)
    run_bench(spec, results, jobs=1, progress=False)  # unchanged: resumes
    # SB3's model.zip beside the policy is not the policy: it does not change the digest.
    (policy / "model.zip").write_bytes((policy / "model.zip").read_bytes() + b"retrained")
    assert policy_digest(policy) == before
    run_bench(spec, results, jobs=1, progress=False)
    retrained = policy / "policy.npz"
    with np.load(retrained, allow_pickle=False) as z:
        weights = {k: z[k] for k in z.files}
    weights["b0"] = weights["b0"] + 1.0
    np.savez(retrained, **weights)
    assert policy_digest(policy) != before
    with pytest.raises(ValueError, match=r"out = .*differs in policies"):
        run_bench(spec, results, jobs=1, progress=False)


def test_policies_readme_gives_the_train_command_of_each_shipped_policy():
    readme = (POLICIES_DIR / "README.md").read_text()
    for scenario in PAPER_SCENARIOS:
        meta = read_metadata(shipped_policy(scenario))
        assert meta["command"] in readme
    assert Path(POLICIES_DIR / "README.md").is_file()
