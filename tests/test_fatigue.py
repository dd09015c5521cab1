"""A human who tires: the fatigue model wired into the configuration, env and agents."""

from __future__ import annotations

import json

import numpy as np
import pytest

from regret_search_env import regret_search_v0
from regret_search_env.agents import make_team, run_episode
from regret_search_env.decision import DEFAULT_PRESET, ExpectedValueModel, RegretModel
from regret_search_env.env.config import SCENARIOS, ScenarioConfig
from regret_search_env.env.observation import INDEX, OBSERVATION_FIELDS
from regret_search_env.human import FatigueModel


# -- configuration ---------------------------------------------------------------------------
def test_fatigue_scenario_is_high_accuracy_low_cost_with_a_tiring_human():
    fat, fresh = SCENARIOS["fatigue"], SCENARIOS["high_accuracy_low_cost"]
    assert fat.fatigue == FatigueModel(fresh_slope=-1.5, tired_slope=-10.0, rate=0.02)
    assert fat.fatigue.tired_slope == SCENARIOS["low_accuracy_high_cost"].schedule.slope
    assert fat.schedule.slope == fresh.schedule.slope == -1.5  # derived from the fatigue
    same = ScenarioConfig.from_scenario("high_accuracy_low_cost", fatigue=fat.fatigue)
    assert same == fat  # nothing else differs (name does not count)
    json.dumps(fat.to_dict())  # result files can record it
    assert fat.to_dict()["fatigue"]["tired_slope"] == -10.0


def test_human_cost_follows_the_fatigue_model_or_is_refused():
    cfg = ScenarioConfig.from_scenario("fatigue", fatigue=FatigueModel(-3.0, -6.0, initial=0.5))
    assert cfg.schedule.slope == -4.5  # re-derived: the starting slope
    with pytest.raises(ValueError, match=r"human_cost = .*starting slope -3"):
        ScenarioConfig.from_scenario("high_accuracy_low_cost", fatigue=FatigueModel(-3.0))
    with pytest.raises(ValueError, match=r"human_cost = None .*fatigue model"):
        ScenarioConfig.from_scenario("fatigue", fatigue=None)
    with pytest.raises(ValueError, match=r"fatigue = 0.5 .*FatigueModel"):
        ScenarioConfig.from_scenario("fatigue", fatigue=0.5)
    with pytest.raises(ValueError, match=r"fatigue.rate = 0.0 .*\(0, 1\]"):
        FatigueModel(rate=0.0)


# -- the environment -------------------------------------------------------------------------
def _episode(team: str, seed: int, **overrides):
    env, agent = make_team(team, "fatigue", seed=seed, **overrides)
    run_episode(env, agent, seed=seed)
    return env


def test_fatigue_is_the_ewma_of_the_busy_fraction_and_prices_admissions():
    env = _episode("regret", 0)
    model, k = env.config.fatigue, env.config.service_rate
    f = model.start()
    human = 0.0
    for ev in env.history:
        for _robot, pos in ev.admissions:  # charged at the fatigue of the step's start
            human += model.slope(f) * pos
        f = model.update(f, len(ev.services) / k)
        assert ev.fatigue == f
    assert env.fatigue == f and 0.3 < f < 1.0  # the human did tire
    metrics = env.metrics()
    assert metrics["cost_human"] == pytest.approx(human, rel=1e-12)
    assert metrics["fatigue_final"] == f
    fs = [ev.fatigue for ev in env.history]
    assert metrics["fatigue_mean"] == pytest.approx(np.mean(fs))
    assert np.array_equal(env.human_costs, model.costs(f, env.config.n_robots))


def test_reset_gives_a_fresh_human_and_the_same_trajectory():
    env, agent = make_team("ev", "fatigue", seed=1)
    first = run_episode(env, agent, seed=1)
    assert env.fatigue > 0.1
    obs, _ = env.reset(seed=1)
    assert env.fatigue == 0.0 and obs["robot_0"][INDEX["fatigue"]] == 0.0
    assert np.array_equal(env.human_costs, -1.5 * np.arange(1, 11))
    assert run_episode(env, agent, seed=1) == first


def test_observation_holds_fatigue_and_the_costs_of_this_step():
    env = regret_search_v0.parallel_env("fatigue")
    layout = env.unwrapped.layout
    assert layout.size == len(OBSERVATION_FIELDS) + 1
    assert layout.c_scale == 100.0  # |c_H(10)| of the exhausted human, not |c_w| = 30
    _, agent = make_team("regret", "fatigue")
    obs, _ = env.reset(seed=2)
    checked = 0
    while env.agents:
        base = env.unwrapped
        for o in obs.values():
            assert o[INDEX["fatigue"]] == base.fatigue  # float32-exact
            length = len(base.line)
            want = base.human_costs[min(length, 9)] / layout.c_scale
            assert o[INDEX["next_human_cost"]] == np.float32(want)
        stack = np.stack(list(obs.values()))
        lengths = np.array([len(base.line)] * len(obs))
        assert np.array_equal(layout.human_cost_at(stack), base.human_costs[np.minimum(lengths, 9)])
        checked += 1
        obs, *_ = env.step(agent.act(obs))
    assert checked > 50


@pytest.mark.parametrize("team", ["regret", "ev"])
def test_agents_decide_with_the_costs_the_env_charges(team):
    """From observations alone, exactly the model's choice at the env's current c_H(L + 1)."""
    env = regret_search_v0.parallel_env("fatigue")
    _, agent = make_team(team, "fatigue")
    model = RegretModel.preset(DEFAULT_PRESET) if team == "regret" else ExpectedValueModel()
    cfg = env.unwrapped.config
    decisions = flips = 0
    for seed in range(2):
        obs, _ = env.reset(seed=seed)
        while env.agents:
            base = env.unwrapped
            actions = agent.act(obs)
            costs = base.human_costs
            fresh = cfg.fatigue.costs(0.0, cfg.n_robots)
            for i, a in enumerate(env.agents):
                if base.robot_status(i) != 0:
                    continue
                p = base.pending_p(i)
                c_h = costs[min(len(base.line), cfg.n_robots - 1)]
                want = model.prefers_human(p, c_h, cfg.c_wrong, cfg.cost_range)
                assert actions[a] == int(want)
                decisions += 1
                c_fresh = fresh[min(len(base.line), cfg.n_robots - 1)]
                flips += want != model.prefers_human(p, c_fresh, cfg.c_wrong, cfg.cost_range)
            obs, *_ = env.step(actions)
    assert decisions > 200
    assert flips > 0  # fatigue changed some decisions


def test_without_fatigue_nothing_changes():
    env = regret_search_v0.parallel_env("high_accuracy_low_cost")
    assert env.unwrapped.layout.size == len(OBSERVATION_FIELDS)
    env.reset(seed=0)
    env.step({a: 1 for a in env.agents})
    assert env.unwrapped.fatigue is None and env.unwrapped.history[-1].fatigue is None
    assert "fatigue_mean" not in env.unwrapped.metrics()


def test_a_tired_human_is_asked_less_by_expected_value():
    """The slope moves from fresh to tired: EV robots request the human less as f grows."""
    fresh = _episode("ev", 3, fatigue=FatigueModel(rate=1e-9))  # effectively never tires
    tired = _episode("ev", 3, fatigue=FatigueModel(initial=1.0, rate=1e-9))
    assert tired.config.schedule.slope == -10.0
    assert tired.metrics()["requests"] < 0.5 * fresh.metrics()["requests"]


def test_policies_of_the_paper_layout_are_refused_with_fatigue():
    from regret_search_env.agents.learned import check_compatible, read_metadata, shipped_policy

    meta = read_metadata(shipped_policy("high_accuracy_low_cost"))
    check_compatible(meta, regret_search_v0.parallel_env("high_accuracy_low_cost"))
    with pytest.raises(ValueError) as err:
        check_compatible(meta, regret_search_v0.parallel_env("fatigue"))
    message = str(err.value)
    assert "observation shape: [16] vs [17]" in message and "fatigue" in message


def test_renderings_show_the_fatigue():
    env = regret_search_v0.parallel_env("fatigue", render_mode="ansi")
    _, infos = env.reset(seed=0)
    for _ in range(20):
        _, _, _, _, infos = env.step({a: int(infos[a]["action_mask"][1]) for a in env.agents})
    base = env.unwrapped
    text = env.render()
    assert f"human fatigue {base.fatigue:.2f}  c_H(n) = {base.human_costs[0]:.2f} n" in text
    assert base.fatigue > 0.1
    plain = regret_search_v0.parallel_env("high_accuracy_low_cost", render_mode="ansi")
    plain.reset(seed=0)
    assert "fatigue" not in plain.render()


def test_configurations_without_fatigue_describe_themselves_as_before():
    """No ``fatigue`` key without a model: result directories of earlier runs still resume."""
    assert "fatigue" not in SCENARIOS["high_accuracy_low_cost"].to_dict()
    assert SCENARIOS["fatigue"].to_dict()["fatigue"]["rate"] == 0.02
