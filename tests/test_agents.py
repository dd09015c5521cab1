"""Layer 4: analytic agents act from observations exactly as their models do from the state."""

import numpy as np
import pytest

from regret_search_env.agents import (
    TEAMS,
    AlwaysRequestAgent,
    ExpectedValueAgent,
    NeverRequestAgent,
    RandomAgent,
    RegretAgent,
    make_team,
    run_episode,
)
from regret_search_env.decision import DEFAULT_PRESET, ExpectedValueModel, RegretModel
from regret_search_env.env.regret_search import RobotStatus
from regret_search_env.regret_search_v0 import parallel_env

SCENARIOS = ["high_accuracy_low_cost", "low_accuracy_high_cost"]


def internal_choice(env, model, r):
    """What ``model`` decides for robot ``r`` from the env's internal state."""
    base = env.unwrapped
    cfg = base.config
    n = len(base.line) + 1
    c_h = cfg.schedule.values(cfg.n_robots)[min(n, cfg.n_robots) - 1]
    return bool(model.prefers_human(base.pending_p(r), c_h, cfg.c_wrong, cfg.cost_range))


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize(
    ("agent_cls", "model"),
    [(RegretAgent, RegretModel.preset(DEFAULT_PRESET)), (ExpectedValueAgent, ExpectedValueModel())],
)
def test_agent_choices_match_the_model_on_internal_state(scenario, agent_cls, model):
    env = parallel_env(scenario, station="regret" if agent_cls is RegretAgent else "ev")
    agent = agent_cls.for_env(env)
    checked = 0
    for seed in range(2):
        obs, _ = env.reset(seed=seed)
        while env.agents:
            actions = agent.act(obs)
            for r, name in enumerate(env.possible_agents):
                if env.robot_status(r) == RobotStatus.PENDING:
                    assert actions[name] == int(internal_choice(env, model, r))
                    checked += 1
                else:
                    assert actions[name] == 0
            obs, *_ = env.step(actions)
    assert checked > 200


def test_regret_agent_uses_the_env_model_unless_given_another():
    custom = RegretModel(0.6, 1.8, 0.4, 1.0, 0.6)
    env = parallel_env(station=custom)
    assert RegretAgent.for_env(env).model is custom
    other = RegretModel.preset("yg")
    assert RegretAgent.for_env(env, model=other).model is other
    default = RegretModel.preset(DEFAULT_PRESET)
    assert RegretAgent.for_env(parallel_env(station="ev")).model == default


def test_simple_baselines():
    env = parallel_env()
    obs, _ = env.reset(seed=0)
    assert set(AlwaysRequestAgent.for_env(env).act(obs).values()) == {1}
    assert set(NeverRequestAgent.for_env(env).act(obs).values()) == {0}
    a = RandomAgent.for_env(env, seed=3)
    b = RandomAgent.for_env(env, seed=3)
    assert [a.act(obs) for _ in range(5)] == [b.act(obs) for _ in range(5)]
    with pytest.raises(ValueError, match=r"^p_request = 1.5"):
        RandomAgent.for_env(env, p_request=1.5)


def test_agents_ignore_robots_that_are_not_pending():
    env = parallel_env()
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step(AlwaysRequestAgent.for_env(env).act(obs))
    acts = AlwaysRequestAgent.for_env(env).act(obs)
    for r, name in enumerate(env.possible_agents):
        assert acts[name] == int(env.robot_status(r) == RobotStatus.PENDING)


@pytest.mark.parametrize("team", list(TEAMS))
def test_teams_are_reproducible(team):
    env, agent = make_team(team, "low_accuracy_high_cost", seed=5)
    first = run_episode(env, agent, seed=11)
    env2, agent2 = make_team(team, "low_accuracy_high_cost", seed=5)
    assert run_episode(env2, agent2, seed=11) == first
    assert first["duration_steps"] > 0


def test_team_stations():
    assert make_team("regret")[0].station_model == RegretModel.preset(DEFAULT_PRESET)
    assert make_team("regret", regret_preset="yg")[0].station_model == RegretModel.preset("yg")
    for team in ("ev", "always", "never", "random"):
        assert isinstance(make_team(team)[0].station_model, ExpectedValueModel)


def test_paired_worlds_across_teams():
    worlds = [make_team(t)[0] for t in ("regret", "ev")]
    for env in worlds:
        env.reset(seed=42)
    assert worlds[0].world == worlds[1].world


def test_unknown_team_is_refused():
    with pytest.raises(ValueError, match=r"^team = 'greedy' .*'regret'"):
        make_team("greedy")


def test_act_on_empty_observations():
    env = parallel_env()
    assert RegretAgent.for_env(env).act({}) == {}
    assert np.isfinite(env.reset(seed=0)[0]["robot_0"]).all()
