"""The learning signal both trainers share (regret_search_env.training.common), written once:
the mission cost or the trade-off ``found - lambda * workload``, the team's or the robot's own."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np
import pytest

from regret_search_env.env.config import SCENARIOS, ScenarioConfig
from regret_search_env.env.multi_objective import OBJECTIVE_INDEX, OBJECTIVES, MORegretSearchEnv
from regret_search_env.env.regret_search import RegretSearchEnv
from regret_search_env.training.common import (
    TRAIN_SEED_OFFSET,
    TradeoffRewards,
    resolve_credit,
    reward_scale,
    shape_rewards,
    signal_name,
    signal_scale,
    tradeoff_rewards,
    training_env,
)
from regret_search_env.world import World

COMMON = "regret_search_env.training.common"
TRAINING = Path(__file__).resolve().parents[1] / "regret_search_env" / "training"


def test_team_reward_is_the_mean_of_each_copy():
    # two copies of three robots, env-major (SuperSuit's slot order)
    rewards = np.array([-1.0, -2.0, -6.0, 0.0, 0.0, -3.0], dtype=np.float32)
    shaped = shape_rewards(rewards, 3, team=True, scale=0.5)
    assert shaped.dtype == np.float32
    np.testing.assert_array_equal(shaped, [-1.5, -1.5, -1.5, -0.5, -0.5, -0.5])


def test_own_reward_is_only_scaled():
    rewards = [-1.0, -2.0, -6.0]
    shaped = shape_rewards(rewards, 3, team=False, scale=0.25)
    assert shaped.dtype == np.float64
    np.testing.assert_array_equal(shaped, [-0.25, -0.5, -1.5])


def test_a_copy_that_does_not_divide_the_slots_is_refused():
    with pytest.raises(ValueError):
        shape_rewards([1.0, 2.0, 3.0], 2, team=True, scale=1.0)


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_reward_scale_makes_a_wrong_declaration_cost_one(scenario):
    config = SCENARIOS[scenario]
    assert reward_scale(config) * abs(config.c_wrong) == pytest.approx(1.0)
    assert reward_scale(config) > 0


def test_both_trainers_take_the_signal_from_common():
    """Neither trainer computes the team mean, the scale or the seed offset itself."""
    for name in ("sb3.py", "rllib.py"):
        source = (TRAINING / name).read_text()
        tree = ast.parse(source)
        imported = {
            alias.name
            for node in ast.walk(tree)
            if isinstance(node, ast.ImportFrom)
            and node.module == "regret_search_env.training.common"
            for alias in node.names
        }
        want = {"signal_scale", "shape_rewards", "training_env", "TRAIN_SEED_OFFSET"}
        assert want <= imported, name
        assert "c_wrong" not in source, name
        literals = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)}
        assert TRAIN_SEED_OFFSET not in literals, name
        assert not re.search(r"\.mean\(|sum\(rewards", source), name
        # ... nor the trade-off: no entry of the reward vector is read there
        assert "OBJECTIVE_INDEX" not in source and "mo_parallel_env" not in source, name
        assert not {"found", "services"} & literals, name


# -- the trade-off signal --------------------------------------------------------------------
CW = -30.0


def hand_built_env() -> MORegretSearchEnv:
    """Two regions of one row of three cells, visited left to right; the human is right.

    Robot 0's cells 0 and 2 hold objects, robot 1's cell 1; robot 0 always asks the human,
    robot 1 always accepts its (right) readings. ``K`` is the world's three objects.
    """
    objects = np.array([[[True, False, True]], [[False, True, False]]])
    observed = np.array([[[False, False, False]], [[False, True, False]]])
    world = World.from_arrays(np.full(objects.shape, 0.3), objects, observed)
    config = ScenarioConfig(
        n_robots=2, region_shape=(1, 3), n_objects=0, sensor=(0.7, 0.7), c_wrong=CW,
        human_cost=-2.0, planner="lawnmower", kappa=-1.0,
    )  # fmt: skip
    return MORegretSearchEnv(config, station="ev", world=world)


@pytest.mark.parametrize("weight", [0.0, 0.5, 2.0])
def test_tradeoff_signal_on_a_hand_built_episode(weight):
    env = TradeoffRewards(hand_built_env(), weight)
    env.reset(seed=0)
    script = {"robot_0": 1, "robot_1": 0}
    returns = {"robot_0": 0.0, "robot_1": 0.0}
    team = np.zeros(2)
    while env.agents:
        _, rew, *_ = env.step({a: script[a] for a in env.agents})
        for a, x in rew.items():
            assert isinstance(x, float)
            returns[a] += x
        team += shape_rewards([rew["robot_0"], rew["robot_1"]], 2, team=True, scale=1.0)
    m = env.metrics()
    assert m["objects_found_pct"] == 100.0 and m["human_services"] == 3.0  # the premise
    # Robot 0: two objects found through three checks of the human; robot 1: one, none.
    assert returns == {"robot_0": pytest.approx(2.0 - weight * 3.0), "robot_1": 1.0}
    # The team's credit: each robot gets the mean, the team's total over two.
    np.testing.assert_allclose(team, [(3.0 - weight * 3.0) / 2] * 2)


def test_tradeoff_rewards_of_vectors():
    vec = np.zeros((2, 3, len(OBJECTIVES)), dtype=np.float32)
    vec[0, 1, OBJECTIVE_INDEX["found"]] = 1.0
    vec[1, 2, OBJECTIVE_INDEX["services"]] = -1.0
    vec[1, 2, OBJECTIVE_INDEX["human_cost"]] = -15.0  # costs are not in the signal
    out = tradeoff_rewards(vec, 0.25)
    assert out.shape == (2, 3) and out.dtype == np.float64
    np.testing.assert_array_equal(out, [[0.0, 1.0, 0.0], [0.0, 0.0, -0.25]])


def test_training_env_is_the_mission_cost_without_a_weight():
    plain = training_env("low_accuracy_high_cost", station="ev")
    assert type(plain) is RegretSearchEnv and plain.config.reward == "mission"
    tradeoff = training_env("low_accuracy_high_cost", station="ev", workload_weight=1.5)
    assert isinstance(tradeoff, TradeoffRewards) and tradeoff.workload_weight == 1.5
    assert isinstance(tradeoff.unwrapped, MORegretSearchEnv)
    assert tradeoff.observation_space("robot_0") == plain.observation_space("robot_0")
    assert signal_scale(plain.config, None) == reward_scale(plain.config)
    assert signal_scale(plain.config, 1.5) == 1.0
    assert signal_name(None) == "mission cost"
    assert signal_name(1.5) == "found - 1.5 * services"


def test_tradeoff_env_rewards_are_the_vectors_signal_step_by_step():
    tradeoff = training_env("high_accuracy_low_cost", workload_weight=0.5)
    mo = training_env("high_accuracy_low_cost", workload_weight=0.5).unwrapped
    tradeoff.reset(seed=8)
    mo.reset(seed=8)
    rng = np.random.default_rng(8)
    while mo.agents:
        actions = {a: int(rng.integers(2)) for a in mo.agents}
        _, rew, *_ = tradeoff.step(actions)
        _, vec, *_ = mo.step(actions)
        for a in mo.possible_agents:
            assert rew[a] == float(tradeoff_rewards(vec[a], 0.5))
    assert not tradeoff.agents


def test_reward_is_a_deprecated_name_of_credit():
    with pytest.warns(FutureWarning, match="credit="):
        assert resolve_credit("team", "own") == "own"
    with pytest.warns(FutureWarning), pytest.raises(ValueError, match="reward = 'team'"):
        resolve_credit("own", "team")
    assert resolve_credit("own", None) == "own"


@pytest.mark.slow
@pytest.mark.parametrize("credit", ["team", "own"])
def test_rllib_env_wrapper_trains_on_the_tradeoff_signal(credit):
    """RLlib's env (no Ray started): the signal of the trade-off env, shaped by the credit."""
    pytest.importorskip("ray.rllib")
    from regret_search_env.training.rllib import TeamRewardPettingZooEnv

    config = {"scenario": "high_accuracy_low_cost", "station": "regret", "ordering": "paper"}
    config |= {"regret_preset": None, "workload_weight": 0.5}
    wrapped = TeamRewardPettingZooEnv({**config, "credit": credit})
    assert wrapped.scale == 1.0  # the trade-off is counted in objects: not scaled
    reference = training_env(**config)
    wrapped.reset(seed=6)
    reference.reset(seed=6)
    rng = np.random.default_rng(6)
    agents = list(reference.possible_agents)
    steps = 0
    while reference.agents:
        actions = {a: int(rng.integers(2)) for a in reference.agents}
        _, rew, *_ = wrapped.step(actions)
        _, signal, *_ = reference.step(actions)
        want = shape_rewards([signal[a] for a in agents], 10, team=credit == "team", scale=1.0)
        assert [rew[a] for a in agents] == pytest.approx(want.tolist(), abs=1e-12)
        steps += 1
    assert steps > 1
