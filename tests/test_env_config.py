"""Scenario configuration: the docs/model.md section 8 presets and the refusal of invalid values."""

from __future__ import annotations

import re

import numpy as np
import pytest

from regret_search_env import regret_search_v0
from regret_search_env.decision.models import DecisionModel
from regret_search_env.decision.schedules import LinearHumanCost
from regret_search_env.env.config import SCENARIOS, ScenarioConfig
from regret_search_env.env.regret_search import RegretSearchEnv
from regret_search_env.world import World

# -- docs/model.md section 8 ------------------------------------------------------------
# | name | R | region | K | priors | a, d | c_w | c_H(n) | k | planner |
SPEC_TABLE = {
    "high_accuracy_low_cost": (10, (10, 10), 100, (0.0, 0.2), (0.7, 0.7), -30, -1.5, 3, 10),
    "low_accuracy_high_cost": (10, (10, 10), 100, (0.0, 0.2), (0.5, 0.5), -30, -10.0, 3, 10),
    "path_planning": (1, (20, 20), 40, (0.0, 0.2), (0.7, 0.9), -30, -1.5, 3, 50),
}


@pytest.mark.parametrize("name", list(SPEC_TABLE))
def test_scenarios_match_the_spec_table(name):
    r, region, k, priors, sensor, c_w, slope, rate, horizon = SPEC_TABLE[name]
    cfg = SCENARIOS[name]
    assert cfg == ScenarioConfig.from_scenario(name)
    assert cfg.name == name
    assert cfg.n_robots == r
    assert cfg.region_shape == region
    assert cfg.n_objects == k
    assert cfg.prior_range == priors
    assert cfg.sensor == sensor
    assert np.array_equal(cfg.sensors, np.tile(sensor, (r, 1)))
    assert cfg.c_wrong == c_w
    assert isinstance(cfg.schedule, LinearHumanCost) and cfg.schedule.slope == slope
    assert np.allclose(cfg.schedule.values(r), slope * np.arange(1, r + 1))
    assert cfg.cost_range == abs(c_w)  # c_range default |c_w| (docs/model.md section 3)
    assert cfg.service_rate == rate
    assert cfg.planner == "dp" and cfg.horizon == horizon and cfg.kappa == -2.0
    # "All scenarios" line of the section.
    assert cfg.start_cell == (0, 0) and cfg.start_index == 0
    assert cfg.human_accuracy == 1.0
    assert cfg.max_steps == 20 * region[0] * region[1]
    assert cfg.layout == ((2, 5) if r == 10 else (1, 1))
    # The model's three, and the library's own human-in-the-model scenario (tests/test_fatigue.py).
    assert set(SCENARIOS) == set(SPEC_TABLE) | {"fatigue"}


def test_overrides_replace_only_the_named_field():
    cfg = ScenarioConfig.from_scenario("low_accuracy_high_cost", human_cost=-5.0, horizon=3)
    assert cfg.schedule.slope == -5.0 and cfg.horizon == 3
    assert cfg.sensor == (0.5, 0.5) and cfg.n_robots == 10 and cfg.name == "low_accuracy_high_cost"
    env = regret_search_v0.parallel_env("low_accuracy_high_cost", human_cost=-5.0, horizon=3)
    assert env.config == cfg
    assert SCENARIOS["low_accuracy_high_cost"].schedule.slope == -10.0  # presets untouched


def test_derived_defaults_follow_the_overridden_fields():
    # max_steps = 20 x the cells of one region, and the layout follows the robot count,
    # also when the scenario's region or team is overridden (unless they are given).
    cfg = ScenarioConfig.from_scenario("high_accuracy_low_cost", region_shape=(3, 4), n_objects=5)
    assert cfg.max_steps == 20 * 12
    big = ScenarioConfig.from_scenario("high_accuracy_low_cost", n_robots=12)
    assert big.layout[0] * big.layout[1] >= 12
    two = ScenarioConfig.from_scenario("path_planning", n_robots=2, n_objects=4)
    assert two.layout == (1, 2)
    fixed = ScenarioConfig.from_scenario("path_planning", max_steps=7, layout=(1, 3))
    again = fixed.replace(region_shape=(3, 3), n_objects=1)
    assert again.max_steps == 7 and again.layout == (1, 3)  # explicit values stay
    assert ScenarioConfig(n_robots=1, region_shape=(2, 2), n_objects=1).max_steps == 80


def test_per_robot_sensors():
    cfg = ScenarioConfig(
        n_robots=2, region_shape=(2, 2), n_objects=1, sensor=((0.6, 0.7), (0.8, 0.9))
    )
    assert cfg.sensors.tolist() == [[0.6, 0.7], [0.8, 0.9]]


def test_table_schedule_is_accepted():
    cfg = ScenarioConfig(n_robots=3, region_shape=(2, 2), n_objects=1, human_cost=[-1, -4, -4.5])
    assert cfg.schedule.values(3).tolist() == [-1.0, -4.0, -4.5]


# -- invalid values ---------------------------------------------------------------------------
def _refused(match_field, value, allowed, call):
    with pytest.raises(ValueError) as err:
        call()
    msg = str(err.value)
    assert match_field in msg, msg
    assert value in msg, msg
    assert "expected" in msg and re.search(allowed, msg), msg
    return msg


# (overrides, field named, value shown, pattern of the allowed range)
INVALID_FIELDS = [
    # probabilities outside [0, 1]
    ({"prior_range": (-0.1, 0.2)}, "prior_range", "-0.1", r"\[0, 1\]"),
    ({"prior_range": (0.0, 1.5)}, "prior_range", "1.5", r"\[0, 1\]"),
    ({"prior_range": (0.3, 0.2)}, "prior_range", "(0.3, 0.2)", r"low <= high"),
    ({"prior_range": (0.1,)}, "prior_range", "(0.1,)", r"pair"),
    ({"sensor": (1.2, 0.5)}, "sensor", "1.2", r"\[0, 1\]"),
    ({"sensor": (0.5, -0.1)}, "sensor", "-0.1", r"\[0, 1\]"),
    ({"sensor": ((0.5, 0.5),) * 3}, "sensor", "(0.5, 0.5)", r"10 pairs, each in \[0, 1\]"),
    ({"human_accuracy": 1.1}, "human_accuracy", "1.1", r"\[0, 1\]"),
    ({"human_accuracy": -0.2}, "human_accuracy", "-0.2", r"\[0, 1\]"),
    ({"human_accuracy": float("nan")}, "human_accuracy", "nan", r"\[0, 1\]"),
    # non-negative c_w
    ({"c_wrong": 0.0}, "c_wrong", "0.0", r"\[-1e\+12, 0\)"),
    ({"c_wrong": 5}, "c_wrong", "5", r"\[-1e\+12, 0\)"),
    # finite extremes that overflowed to -inf (issue 4): refused with their range
    ({"c_wrong": -1e308}, "c_wrong", "-1e+308", r"\[-1e\+12, 0\)"),
    ({"kappa": -1e308}, "kappa", "-1e+308", r"\[-1e\+12, 0\]"),
    ({"human_cost": -1e308}, "human_cost", "-1e+308", r">= -1e\+11 with n_robots = 10"),
    ({"human_cost": [-1.0] + [-1e13 * i for i in range(1, 10)]}, "human_cost", "-1", r">= -1e\+12"),
    ({"c_range": 1e300}, "c_range", "1e+300", r"\(0, 1e\+12\]"),
    # sizes whose memory has no bound (issue 3)
    ({"horizon": 10**9}, "horizon", "1000000000", r"\[1, 1000\]"),
    ({"n_robots": 10**9}, "n_robots", "1000000000", r"under 4 GiB.* need about [0-9.e+]+ GiB"),
    ({"region_shape": (3000, 3000), "n_robots": 1}, "region_shape", "(3000, 3000)", r"4 GiB"),
    ({"n_robots": 300, "region_shape": (100, 100), "horizon": 100}, "horizon", "100", "GiB"),
    ({"c_wrong": float("-inf")}, "c_wrong", "-inf", r"finite"),
    # non-decreasing c_H
    ({"human_cost": 0.0}, "human_cost", "0.0", r"\(-inf, 0\)"),
    ({"human_cost": 1.5}, "human_cost", "1.5", r"\(-inf, 0\)"),
    ({"human_cost": [-1.0] * 10}, "human_cost", "-1.0", r"strictly decreasing"),
    ({"human_cost": [float(i) for i in range(-10, 0)]}, "human_cost", "-10", "strictly decr"),
    ({"human_cost": [-1.0, -2.0, -3.0]}, "human_cost", "[-1.0, -2.0, -3.0]", r"n_robots = 10"),
    ({"human_cost": [2.0, 1.0, 0.5]}, "human_cost", "array([2. ", r"<= 0"),
    ({"human_cost": lambda n: -np.ones(n.shape)}, "human_cost", "-1.0", r"strictly decr"),
    ({"human_cost": "steep"}, "human_cost", "'steep'", r"slope"),
    ({"c_range": 0.0}, "c_range", "0.0", r"\(0, 1e\+12\]"),
    # K larger than the cells
    ({"n_objects": 1001}, "n_objects", "1001", r"\[0, 1000\]"),
    ({"n_objects": -1}, "n_objects", "-1", r"\[0, 1000\]"),
    ({"prior_range": (0.0, 0.0)}, "n_objects", "100", r"0 when prior_range = \(0, 0\)"),
    # non-positive sizes
    ({"n_robots": 0}, "n_robots", "0", r"\[1, inf\]"),
    ({"n_robots": -3}, "n_robots", "-3", r"\[1, inf\]"),
    ({"n_robots": 2.5}, "n_robots", "2.5", r"integer"),
    ({"region_shape": (0, 3)}, "region_shape", "0", r"\[1, inf\]"),
    ({"region_shape": (3, -1)}, "region_shape", "-1", r"\[1, inf\]"),
    ({"region_shape": (3,)}, "region_shape", "(3,)", r"pair of integers >= 1"),
    ({"service_rate": 0}, "service_rate", "0", r"\[1, inf\]"),
    ({"horizon": 0}, "horizon", "0", r"\[1, 1000\]"),
    ({"max_steps": 0}, "max_steps", "0", r"\[1, inf\]"),
    ({"max_steps": -5}, "max_steps", "-5", r"\[1, inf\]"),
    # positive kappa
    ({"kappa": 0.5}, "kappa", "0.5", r"\[-1e\+12, 0\]"),
    # start cell outside the region
    ({"start_cell": (10, 0)}, "start_cell", "(10, 0)", r"inside the region 10 x 10"),
    ({"start_cell": (0, 10)}, "start_cell", "(0, 10)", r"inside the region 10 x 10"),
    ({"start_cell": (0, -1)}, "start_cell", "-1", r"\[0, inf\]"),
    # unknown planner, layout too small
    ({"planner": "astar"}, "planner", "'astar'", r"'dp', 'greedy', 'lawnmower'"),
    ({"layout": (2, 4)}, "layout", "(2, 4)", r"rows \* cols >= n_robots = 10"),
    ({"layout": (0, 20)}, "layout", "0", r"\[1, inf\]"),
    # unknown override
    ({"speed": 3}, "override", "'speed'", r"a field of ScenarioConfig: n_robots, "),
]


@pytest.mark.parametrize(
    ("overrides", "name", "value", "allowed"),
    INVALID_FIELDS,
    ids=[f"{next(iter(c[0]))}-{i}" for i, c in enumerate(INVALID_FIELDS)],
)
def test_invalid_field_is_refused_with_a_named_message(overrides, name, value, allowed):
    _refused(name, value, allowed, lambda: ScenarioConfig.from_scenario(**overrides))
    # The same through the PettingZoo entry points, and when building a config directly.
    _refused(name, value, allowed, lambda: regret_search_v0.parallel_env(**overrides))
    if name != "override":
        _refused(name, value, allowed, lambda: ScenarioConfig(**overrides))


@pytest.mark.parametrize(
    ("kwargs", "name", "value", "allowed"),
    [
        ({"scenario": "foo"}, "scenario", "'foo'", r"'high_accuracy_low_cost', "),
        ({"station": "oracle"}, "station", "'oracle'", r"'regret', 'ev'"),
        ({"ordering": "lifo"}, "ordering", "'lifo'", r"'paper', 'optimal', .*'fifo'"),
        ({"render_mode": "rgb"}, "render_mode", "'rgb'", r"'ansi', 'rgb_array', 'human'"),
        ({"regret_preset": "nobody"}, "preset", "'nobody'", r"one of .*'yg'"),
    ],
)
def test_invalid_argument_is_refused_with_a_named_message(kwargs, name, value, allowed):
    _refused(name, value, allowed, lambda: regret_search_v0.parallel_env(**kwargs))
    _refused(name, value, allowed, lambda: regret_search_v0.env(**kwargs))


def test_orderings_the_station_refuses_are_refused_by_the_env_too():
    # brute_force enumerates every line: refused above 8 robots (the line can hold R).
    _refused(
        "ordering",
        "'brute_force'",
        r"n_robots <= 8 \(n_robots = 10\)",
        lambda: regret_search_v0.parallel_env(ordering="brute_force"),
    )
    env = regret_search_v0.parallel_env(ordering="brute_force", n_robots=3, n_objects=30)
    env.reset(seed=0)
    env.step(dict.fromkeys(env.agents, 1))  # small enough: it runs

    class Custom(DecisionModel):  # a model without the structure "sorted" relies on
        def _net_advantage(self, p, c_h, c_w, c_range):
            return c_h - (1.0 - p) ** 2 * c_w

    _refused(
        "ordering",
        "'sorted'",
        r"RegretModel or ExpectedValueModel",
        lambda: regret_search_v0.parallel_env(ordering="sorted", station=Custom()),
    )
    regret_search_v0.parallel_env(ordering="paper", station=Custom())  # other orderings: fine


def test_config_must_be_a_scenario_config():
    _refused(
        "config", "{'n_robots': 2}", "ScenarioConfig", lambda: RegretSearchEnv({"n_robots": 2})
    )


def _world(n_robots, height, width):
    shape = (n_robots, height, width)
    return World.from_arrays(np.full(shape, 0.5), np.zeros(shape, bool), np.zeros(shape, bool))


@pytest.mark.parametrize(
    ("world", "value"),
    [
        (_world(2, 2, 2), "2 robots x (2, 2)"),  # robot count differs
        (_world(3, 2, 3), "3 robots x (2, 3)"),  # region shape differs
        (_world(3, 3, 2), "3 robots x (3, 2)"),  # transposed
    ],
)
def test_world_of_the_wrong_shape_is_refused(world, value):
    msg = _refused(
        "world",
        value,
        r"3 robots x \(2, 2\) as configured",
        lambda: regret_search_v0.parallel_env(
            world=world, n_robots=3, region_shape=(2, 2), n_objects=0
        ),
    )
    assert msg.startswith("world = ")


def test_world_must_be_a_world():
    _refused(
        "world",
        "'flat'",
        "World",
        lambda: regret_search_v0.parallel_env(
            world="flat", n_robots=3, region_shape=(2, 2), n_objects=0
        ),
    )


def test_matching_world_is_used_at_every_reset():
    world = _world(3, 2, 2)
    env = regret_search_v0.parallel_env(world=world, n_robots=3, region_shape=(2, 2), n_objects=0)
    env.reset(seed=0)
    assert env.world is world
    env.reset(seed=1)
    assert env.world is world
