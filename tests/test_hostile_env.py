"""The environment refuses what it cannot do: one clear error, before anything is allocated.

Issue points covered: sizes whose memory has no bound (``layout``, ``n_robots``,
``region_shape``, ``horizon``) are refused with the field and an estimate; inspection
methods before ``reset()`` raise :class:`ResetNeededError`; robot ids out of range (``-1``
included) and bad seeds are refused by name; finite extremes are refused by range or run
without a warning, inf or NaN.
"""

from __future__ import annotations

import math
import re

import gymnasium
import numpy as np
import pytest

from regret_search_env import regret_search_v0
from regret_search_env.env.config import (
    MEMORY_LIMIT_BYTES,
    ScenarioConfig,
    estimate_memory,
)
from regret_search_env.env.regret_search import MAX_SEED, RegretSearchEnv, ResetNeededError
from regret_search_env.human import FatigueModel

SMALL = {"n_robots": 3, "region_shape": (3, 4), "n_objects": 4, "horizon": 3}


def play(env, seed=0, steps=400):
    """A whole episode with the 'ask the human' action; checks every number is finite."""
    env.reset(seed=seed)
    for _ in range(steps):
        if not env.agents:
            break
        obs, rewards, *_ = env.step(dict.fromkeys(env.agents, 1))
        assert all(np.isfinite(o).all() for o in obs.values())
        assert all(math.isfinite(r) for r in rewards.values())
    assert all(math.isfinite(v) for v in env.metrics().values())
    return env


def test_a_huge_layout_is_refused_before_render_allocates():
    """layout = (1000, 1000) is refused up front, before render() allocates its frame."""
    env = regret_search_v0.parallel_env(layout=(1000, 1000))  # no frame: nothing to fear
    assert env.config.layout == (1000, 1000)
    with pytest.raises(ValueError, match=r"layout = \(1000, 1000\) .*4 GiB.*frame 2\d\d GiB"):
        regret_search_v0.parallel_env(layout=(1000, 1000), render_mode="rgb_array")
    # A derived layout is charged to n_robots, the field the user set.
    with pytest.raises(ValueError, match=r"^n_robots = 100000 .*frame"):
        regret_search_v0.parallel_env(
            n_robots=100_000, region_shape=(1, 1), n_objects=1, render_mode="human"
        )


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"n_robots": 10**9}, "n_robots"),
        ({"n_robots": 10**18, "region_shape": (1, 1), "n_objects": 0}, "n_robots"),
        ({"n_robots": 1, "region_shape": (5000, 5000), "n_objects": 1}, "region_shape"),
        ({"n_robots": 1, "region_shape": (1, 10**9), "n_objects": 1}, "region_shape"),
        ({"n_robots": 100, "region_shape": (100, 100), "horizon": 200}, "horizon"),
    ],
)
def test_sizes_over_the_memory_limit_are_refused_at_once(overrides, field):
    """Refused by name, with the estimate, in milliseconds (10**9 robots hung)."""
    with pytest.raises(ValueError) as err:
        ScenarioConfig.from_scenario(**overrides)
    msg = str(err.value)
    assert msg.startswith(f"{field} = "), msg
    assert re.search(r"need about [0-9.e+]+ GiB", msg), msg


def test_the_estimate_is_an_upper_bound_within_a_small_factor():
    """estimate_memory against tracemalloc for one 200 x 200 robot."""
    import tracemalloc

    cfg = ScenarioConfig.from_scenario(n_robots=1, region_shape=(200, 200), n_objects=10)
    tracemalloc.start()
    try:
        env = RegretSearchEnv(cfg)
        env.reset(seed=0)
        env.step(dict.fromkeys(env.agents, 0))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    parts = estimate_memory(1, (200, 200), cfg.layout, cfg.horizon, cfg.max_steps)
    per_episode = parts["robots"] + parts["cells"] + parts["planner"]
    assert 0.5 * peak <= per_episode <= 4 * peak  # not off by an order of magnitude
    assert peak <= sum(parts.values()) < MEMORY_LIMIT_BYTES


def test_a_horizon_beyond_the_cells_is_accepted_up_to_the_bound():
    """h > H W is not equivalent to h = H W (revisits), so it is kept, up to MAX_HORIZON."""
    env = regret_search_v0.parallel_env(**{**SMALL, "horizon": 1000})
    play(env)
    with pytest.raises(ValueError, match=r"horizon = 1001 .*\[1, 1000\]"):
        regret_search_v0.parallel_env(**{**SMALL, "horizon": 1001})


@pytest.mark.parametrize(
    "call",
    [
        lambda env: env.state(),
        lambda env: env.line,
        lambda env: env.step_count,
        lambda env: env.robot_cell(0),
        lambda env: env.robot_status(0),
        lambda env: env.robot_path(0),
        lambda env: env.pending_p(0),
        lambda env: env.planned_path(0),
        lambda env: env.belief_map(0),
        lambda env: env.expected_cost_map(0),
        lambda env: env.finalised_map(0),
        lambda env: env.declared_map(0),
        lambda env: env.metrics(),
    ],
)
def test_inspection_before_reset_says_call_reset(call):
    """Inspection before reset() raises ResetNeededError (Gymnasium's ResetNeeded)."""
    env = regret_search_v0.parallel_env(**SMALL)
    with pytest.raises(ResetNeededError, match=r"^call reset\(\) before "):
        call(env)
    assert issubclass(ResetNeededError, gymnasium.error.ResetNeeded)
    assert issubclass(ResetNeededError, RuntimeError)
    env.reset(seed=0)
    call(env)  # and works after it


def test_render_before_reset_says_call_reset():
    env = regret_search_v0.parallel_env(**SMALL, render_mode="ansi")
    with pytest.raises(RuntimeError, match=r"call reset\(\) before render\(\)"):
        env.render()


@pytest.mark.parametrize("robot", [-1, 3, 10**20, 1.0, True, "0", None, np.float64(0.0)])
@pytest.mark.parametrize(
    "method",
    ["robot_cell", "robot_status", "robot_path", "pending_p", "planned_path", "belief_map"],
)
def test_robot_ids_out_of_range_are_refused(robot, method):
    """A robot id out of range (robot_cell(-1) included) is refused, naming `robot`."""
    env = regret_search_v0.parallel_env(**SMALL)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"^robot = .* expected an integer in \[0, 2\]"):
        getattr(env, method)(robot)
    assert getattr(env, method)(np.int64(2)) is not None


@pytest.mark.parametrize(
    "seed", [-1, 2**63, 2**64, 10**30, 1.5, 3.0, True, "7", [1, 2], np.float32(1.0)]
)
def test_bad_seeds_name_seed_and_its_range(seed):
    """A bad seed is refused with a message naming `seed` and [0, 2**63 - 1]."""
    env = regret_search_v0.parallel_env(**SMALL)
    with pytest.raises(ValueError, match=rf"^seed = .* expected an integer in \[0, {MAX_SEED}\]"):
        env.reset(seed=seed)


def test_good_seeds_are_the_same_episode():
    """A numpy integer seed and the largest seed work; equal seeds give equal worlds."""
    a = regret_search_v0.parallel_env(**SMALL)
    b = regret_search_v0.parallel_env(**SMALL)
    a.reset(seed=np.int64(5))
    b.reset(seed=5)
    assert a.unwrapped.world == b.unwrapped.world
    a.reset(seed=MAX_SEED)
    with pytest.raises(ValueError, match="options"):
        a.reset(seed=1, options=["fast"])


@pytest.mark.parametrize(
    "overrides",
    [
        {"kappa": -1e12},
        {"c_wrong": -1e12},
        {"human_cost": -1e11},
        {"human_cost": [-1e-300 * (i + 1) for i in range(3)]},
        {"c_range": 1e12},
        {"c_range": 1e-300},
        {"c_wrong": -1e-300, "human_cost": -1e-300},
        {"kappa": -1e12, "c_wrong": -1e12, "human_cost": -1e11, "c_range": 5e-324},
        {"human_cost": None, "fatigue": FatigueModel(-1e-3, -3e11, 0.5)},
    ],
)
@pytest.mark.parametrize("station", ["regret", "ev"])
def test_extremes_inside_the_ranges_run_without_inf_nan_or_warning(overrides, station):
    """Finite extremes at the edges of the documented ranges play whole episodes cleanly."""
    env = regret_search_v0.parallel_env(**{**SMALL, **overrides}, station=station)
    play(env)
    play(env, seed=1)


def test_a_fatigue_slope_that_would_overflow_is_refused():
    with pytest.raises(ValueError, match=r"^fatigue.tired_slope = -1e\+308 .*>= -1e\+12"):
        ScenarioConfig.from_scenario(human_cost=None, fatigue=FatigueModel(-1.5, -1e308, 0.1))


def test_a_linear_schedule_that_would_overflow_is_refused_by_name():
    """c_H(n) = -1e308 n overflowed to -inf with a RuntimeWarning."""
    from regret_search_env.decision.schedules import LinearHumanCost

    schedule = LinearHumanCost(-1e308)
    with pytest.raises(ValueError, match=r"^human_cost slope = -1e\+308 .*c_H\(10\)"):
        schedule.values(10)
    with pytest.raises(ValueError, match=r"^human_cost slope = -1e\+308 .*c_H\(3\)"):
        schedule(np.array([1, 3]))
    assert schedule.values(1)[0] == -1e308  # c_H(1) itself is finite


@pytest.mark.parametrize("c_range", [None, 5e-324, 1e-300, 1.0, 1e300, 1e308])
def test_decision_models_stay_finite_at_finite_extremes(c_range):
    """The station's net advantage e(n) is finite for every finite cost, however large."""
    from regret_search_env.decision import ExpectedValueModel, RegretModel

    p = np.array([0.0, 1e-300, 0.3, 1.0 - 1e-16, 1.0])
    extremes = [-1e308, -1e300, -1e12, -1.0, -1e-300, -5e-324]
    for model in (RegretModel.preset("calibrated"), RegretModel.preset("yg"), ExpectedValueModel()):
        for c_h in extremes:
            for c_w in extremes:
                e = model.net_advantage(p, c_h, c_w, c_range)
                assert np.isfinite(e).all(), (model, c_h, c_w, c_range, e)


@pytest.mark.parametrize(
    "overrides",
    [
        {"kappa": -1e12, "c_wrong": -1e12, "human_cost": -1e11, "horizon": 1000},
        {"c_wrong": -1e-300, "human_cost": -1e-300, "kappa": -1e-300, "c_range": 1e12},
    ],
)
def test_the_step_moves_as_the_numpy_dp_at_the_extremes(overrides):
    """At the edges of the ranges every move is the numpy reference DP's choice.

    The first case is beyond the kernel's overflow guard (the numpy DP plans), the second
    inside it (the kernel plans); ``plan_hook`` records the planner's inputs.
    """
    cfg = ScenarioConfig.from_scenario(**{**SMALL, **overrides})
    env = RegretSearchEnv(cfg)
    calls = []
    env.plan_hook = lambda r, cell, unvisited, cost: calls.append((r, cell, unvisited, cost))
    play(env)
    moves = [(r, a, b) for ev in env.history for r, a, b, _ in ev.moves]
    want = []
    for r, cell, unvisited, cost in calls:
        nxt = env.planner.reference_next_cell(cell, unvisited, cost)
        if nxt is not None:
            want.append((r, cell, nxt))
    assert calls and moves == want


def test_planner_costs_whose_sums_would_overflow_are_refused():
    """A 1000-step look-ahead over costs of -1e307 overflowed with a RuntimeWarning."""
    from regret_search_env.planning import DPPlanner

    planner = DPPlanner((3, 3), 1000, -1e12)
    unvisited = np.ones(9, dtype=bool)
    for call in (
        lambda cost: planner.next_cell(0, unvisited, cost),
        lambda cost: planner.reference_next_cell(0, unvisited, cost),
        lambda cost: planner.plan(0, unvisited, cost),
        lambda cost: planner.values(unvisited, cost),
    ):
        with pytest.raises(ValueError, match=r"^local_cost = .*<= 1e306"):
            call(np.full(9, -1e307))
        call(np.full(9, -1e300))  # 1001 * 1e300 is still finite: planned, no warning


@pytest.mark.parametrize(
    ("n_robots", "region_shape", "field"),
    [(10**9, (10, 10), "n_robots"), (1, (10**5, 10**5), "region_shape")],
)
def test_a_world_too_large_to_draw_is_refused_before_drawing(n_robots, region_shape, field):
    """World.generate on its own (no config in front of it) also checks the memory first."""
    from regret_search_env.world import World

    with pytest.raises(ValueError, match=rf"^{field} = .*under 4 GiB to draw.* GiB"):
        World.generate(
            np.random.default_rng(0),
            n_robots=n_robots,
            region_shape=region_shape,
            n_objects=1,
            prior_range=(0.1, 0.2),
            sensors=np.full((min(n_robots, 2), 2), 0.7),
        )


def test_step_before_reset_or_after_the_end_says_call_reset():
    env = RegretSearchEnv(ScenarioConfig.from_scenario(**SMALL, max_steps=1))
    with pytest.raises(ResetNeededError, match=r"call reset\(\) first"):
        env.step({})
    env.reset(seed=0)
    env.step(dict.fromkeys(env.agents, 0))  # max_steps = 1: the episode ends
    with pytest.raises(ResetNeededError, match="ended"):
        env.step({})


@pytest.mark.parametrize(
    "value", [b"x", bytearray(b"ab"), ["a", "b"], [[1.0, 2.0], [3.0]], [-1.0, None]]
)
def test_a_human_cost_that_is_no_sequence_of_numbers_is_refused_by_name(value):
    """Bytes are a Sequence and strings convert badly: both once escaped as numpy's words."""
    from regret_search_env import regret_search_v0

    with pytest.raises(ValueError, match=r"^human_cost = "):
        regret_search_v0.parallel_env(human_cost=value)
