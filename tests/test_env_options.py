"""The accounting and mechanics options of ScenarioConfig (docs/model.md sections 3, 6, 7).

Each option defaults to today's behaviour (the golden digests pin that); these tests check
what each alternative does, on hand-built worlds where every cost is known in advance.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from regret_search_env.agents import make_team
from regret_search_env.env.config import ScenarioConfig
from regret_search_env.env.regret_search import RegretSearchEnv
from regret_search_env.world import World

CW = -30.0


def line_world(objects: list[list[bool]], observed: list[list[bool]]) -> World:
    """A world of ``R`` regions of one row; the human is always right."""
    obj = np.array(objects, dtype=bool)[:, None, :]
    obs = np.array(observed, dtype=bool)[:, None, :]
    return World.from_arrays(np.full(obj.shape, 0.3), obj, obs)


def env_of(world: World, **over: Any) -> RegretSearchEnv:
    """An environment on ``world`` with a lawnmower planner (cells visited left to right)."""
    r, h, w = world.n_robots, *world.region_shape
    fields: dict[str, Any] = dict(
        n_robots=r, region_shape=(h, w), n_objects=0, sensor=(0.7, 0.7), c_wrong=CW,
        human_cost=-2.0, planner="lawnmower", kappa=-1.0,
    )  # fmt: skip
    fields.update(over)
    return RegretSearchEnv(ScenarioConfig(**fields), station="ev", world=world)


def run(env: RegretSearchEnv, act: Any = 0) -> tuple[list[float], dict[str, float]]:
    """Play one episode (every pending robot takes ``act``); the returns and metrics."""
    env.reset(seed=0)
    returns = [0.0] * env.config.n_robots
    while env.agents:
        _, rew, _, _, _ = env.step({a: act for a in env.agents})
        for a, x in rew.items():
            returns[int(a.split("_")[1])] += x
    return returns, env.metrics()


# -- 1. mission cost -------------------------------------------------------------------------
def test_end_charge_is_c_w_per_unfound_object_per_robot_on_truncation() -> None:
    # Robot 0 misses the object of cell 0 (finalised absent: a wrong detection), cell 1 is
    # right, then the episode is truncated with objects in cells 2 and 3 never finalised.
    world = line_world(
        [[True, False, True, True], [False, False, False, True]],
        [[False, False, True, True], [False, False, False, True]],
    )
    for reward in ("incurred", "mission"):
        env = env_of(world, max_steps=2, reward=reward)
        returns, m = run(env)
        assert env.search is not None and env.search.truncated
        # The miss in finalised cell 0 is charged once, as a wrong detection, not again.
        assert env.search.end_charges == (2 * CW, CW)
        assert m["cost_missed"] == 3 * CW
        assert m["cost_wrong"] == CW
        assert m["incurred_cost"] == m["team_cost"] == CW + 2 * -1.0 * 2
        assert m["mission_cost"] == m["incurred_cost"] + 3 * CW
        target = m["mission_cost"] if reward == "mission" else m["incurred_cost"]
        assert sum(returns) == pytest.approx(target, rel=1e-12)
        travel = -1.0 * 2  # two moves of one cell each
        expected = [CW + travel, travel]
        if reward == "mission":
            expected = [CW + travel + 2 * CW, travel + CW]
        assert returns == pytest.approx(expected, rel=1e-12)


def test_end_charge_on_termination_by_declared_objects() -> None:
    # Two false alarms in step 1 reach K = 2 declared: the episode terminates with both
    # objects (cell 3 of each region) never finalised.
    world = line_world(
        [[False, False, False, True], [False, False, False, True]],
        [[True, False, False, True], [True, False, False, True]],
    )
    env = env_of(world, reward="mission")
    returns, m = run(env)
    assert env.search is not None and env.search.terminated and m["duration_steps"] == 1
    assert env.search.end_charges == (CW, CW)
    assert m["mission_cost"] == m["incurred_cost"] + 2 * CW
    # The final step's reward carries the charge: false alarm, one move, the end charge.
    assert returns == [CW - 1.0 + CW, CW - 1.0 + CW]


def test_no_end_charge_when_every_object_cell_is_final() -> None:
    world = line_world([[True, False]], [[True, False]])
    returns, m = run(env_of(world, reward="mission"))
    assert m["cost_missed"] == 0.0
    assert m["mission_cost"] == m["incurred_cost"] == sum(returns)


def test_end_charge_is_zero_during_the_episode() -> None:
    world = line_world([[False, False, True]], [[False, False, True]])
    env = env_of(world, reward="mission")
    env.reset(seed=0)
    _, rew, *_ = env.step({"robot_0": 0})
    assert env.agents and rew["robot_0"] == -1.0
    assert env.metrics()["cost_missed"] == 0.0
    assert env.metrics()["mission_cost"] == env.metrics()["incurred_cost"]


@pytest.mark.parametrize("reward", ["incurred", "mission"])
def test_rewards_sum_to_the_chosen_cost_on_a_paper_scenario(reward: str) -> None:
    env, agent = make_team("never", "low_accuracy_high_cost", seed=3, reward=reward)
    agent.reset(3)
    obs, _ = env.reset(seed=3)
    total = 0.0
    while env.agents:
        obs, rew, *_ = env.step(agent.act(obs))
        total += sum(rew.values())
    m = env.metrics()
    # "never" stops at K declared (false alarms included) with objects left unfound.
    assert m["mission_cost"] < m["incurred_cost"]
    key = "mission_cost" if reward == "mission" else "incurred_cost"
    assert total == pytest.approx(m[key], rel=1e-9)


def test_reward_option_is_validated_by_name() -> None:
    with pytest.raises(ValueError, match="reward.*'incurred', 'mission'"):
        ScenarioConfig(reward="total")
    with pytest.raises(ValueError, match="reward"):
        ScenarioConfig(reward=None)  # type: ignore[arg-type]


def test_options_at_their_defaults_leave_to_dict_unchanged() -> None:
    d = ScenarioConfig().to_dict()
    assert "reward" not in d
    assert ScenarioConfig(reward="mission").to_dict()["reward"] == "mission"
