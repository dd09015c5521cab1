"""The core package: one state, one step, observations by field name, public inspection.

The step's behaviour is pinned by tests/test_golden.py; these tests check the structure the
redesign promises: the state holds every per-robot fact with the robot on the leading axis,
the observations are filled where :data:`INDEX` says, the events are computed from the
state, and tools reach what they need through public methods (no monkeypatching; that no
module reads another's private names, and the layers, are checked by
tests/test_architecture.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from regret_search_env.agents import make_team, run_episode
from regret_search_env.core import EventLog, RobotStatus, SearchState
from regret_search_env.core.mechanics import Mechanics
from regret_search_env.env.config import ScenarioConfig
from regret_search_env.env.observation import (
    INDEX,
    STATUS_FIELDS,
    ObservationBuilder,
    ObservationLayout,
)
from regret_search_env.env.regret_search import RegretSearchEnv
from regret_search_env.world import World

SMALL = {"n_robots": 3, "region_shape": (4, 6), "n_objects": 6, "sensor": (0.6, 0.9)}


def started(**over):
    env = RegretSearchEnv(ScenarioConfig.from_scenario(**{**SMALL, **over}))
    env.reset(seed=1)
    return env


def test_state_keeps_the_robot_on_the_leading_axis():
    """Every array of the state is (R,) or (R, H W): an episode axis can go in front later."""
    env = started()
    state = env.search
    assert isinstance(state, SearchState)
    n, cells = 3, 24
    for name in ("cell", "status", "final_count"):
        assert getattr(state, name).shape == (n,), name
    for name in ("priors", "p_correct", "local_cost", "visited", "final", "declared", "belief"):
        assert getattr(state, name).shape == (n, cells), name
    for name in ("observed", "human", "objects", "p_present"):
        assert len(getattr(state, name)) == n and len(getattr(state, name)[0]) == cells, name
    assert state.n_robots == n and state.n_cells == cells


def test_counters_agree_with_the_arrays_they_count():
    """n_final, n_declared and final_count are the counts of the state's own arrays."""
    env, agent = make_team("always", "low_accuracy_high_cost", **SMALL)
    run_episode(env, agent, seed=3)
    state = env.search
    assert state.n_final == int(state.final.sum()) > 0
    assert state.n_declared == int(state.declared.sum())
    assert state.final_count.tolist() == state.final.sum(axis=1).tolist()
    assert state.returns == env.returns().tolist()
    assert sum(state.returns) == pytest.approx(env.metrics()["mission_cost"])


def test_observations_are_filled_by_field_name():
    """Each named entry holds its quantity: indices come from INDEX, not from literals."""
    env = started()
    agent = make_team("always", "low_accuracy_high_cost", **SMALL)[1]
    obs, *_ = env.step(agent.act({a: np.zeros(16, np.float32) for a in env.agents}))
    obs, *_ = env.step(dict.fromkeys(env.agents, 1))
    state, layout = env.search, env.layout
    rows = np.stack([obs[a] for a in env.possible_agents])
    for r in range(3):
        st = RobotStatus(int(state.status[r]))
        for name in ("pending", "waiting", "exchange", "finished"):
            assert rows[r, INDEX[name]] == float(st.name.lower() == name)
        c = int(state.cell[r])
        assert rows[r, INDEX["cell_prior"]] == np.float32(state.priors[r, c])
        assert rows[r, INDEX["region_progress"]] == np.float32(state.final_count[r] / 24)
        assert rows[r, INDEX["sensor_a"]] == np.float32(env.config.sensors[r, 0])
        assert rows[r, INDEX["sensor_d"]] == np.float32(env.config.sensors[r, 1])
        want = (state.line.index(r) + 1) / 3 if r in state.line else 0.0
        assert rows[r, INDEX["line_position"]] == np.float32(want)
    assert (rows[:, INDEX["line_length"]] == np.float32(len(state.line) / 3)).all()
    assert (rows[:, INDEX["elapsed"]] == np.float32(2 / env.config.max_steps)).all()
    assert (rows[:, INDEX["c_wrong"]] == np.float32(env.config.c_wrong / layout.c_scale)).all()
    cost = state.human_costs[min(len(state.line), 2)] / layout.c_scale
    assert (rows[:, INDEX["next_human_cost"]] == np.float32(cost)).all()


def test_cell_entries_follow_the_status():
    """Only a pending robot sees p and o; the status entries are one-hot; the prior always."""
    env = started()
    state = env.search
    builder = ObservationBuilder(env.layout, state, env.config.c_wrong, env.config.sensors)
    observed = state.world.observations.reshape(state.p_correct.shape)
    for status in RobotStatus:
        state.status[:] = int(status)
        rows = builder.build()
        for r in range(3):
            c = int(state.cell[r])
            pending = status == RobotStatus.PENDING
            want_p = np.float32(state.p_correct[r, c]) if pending else 0.0
            assert rows[r, INDEX["p_correct"]] == want_p
            assert rows[r, INDEX["observed_present"]] == float(pending and observed[r, c])
            assert rows[r, INDEX["cell_prior"]] == np.float32(state.priors[r, c])
            hot = [rows[r, INDEX[name]] for name in STATUS_FIELDS]
            assert hot == [float(i == int(status)) for i in range(len(STATUS_FIELDS))]


def test_event_log_reads_line_p_from_the_state():
    """line_p is p_r of each line robot's cell, built when the events are read."""
    env, agent = make_team("always", "high_accuracy_low_cost")
    run_episode(env, agent, seed=0, max_steps=30)
    assert isinstance(env.history, EventLog)
    seen = 0
    p = env.search.p_correct
    cells = [env.config.start_index] * env.config.n_robots  # during the step's ordering
    for ev in env.history:
        for robot, value in zip(ev.line, ev.line_p, strict=True):
            assert value == float(p[robot, cells[robot]])
            seen += 1
        for r, _from, to, _cost in ev.moves:
            cells[r] = to
    assert seen > 0


def test_mechanics_runs_without_the_wrapper():
    """The core steps a state on its own; the wrapper adds only dicts, spaces and rendering."""
    cfg = ScenarioConfig.from_scenario(**SMALL)
    env = RegretSearchEnv(cfg)
    env.reset(seed=4)
    world = env.world
    assert isinstance(world, World)
    mech = Mechanics(cfg, env.station_model, "paper", env.planner, env.layout.c_scale)
    state = SearchState.start(
        world, cfg.sensors, cfg.c_wrong, cfg.start_index, cfg.n_objects,
        cfg.schedule.values(3), None,
    )  # fmt: skip
    log = mech.reset(state)
    while env.agents:
        _, rew, *_ = env.step(dict.fromkeys(env.agents, 1))
        rewards, status = mech.step(state, [1, 1, 1], log)
        assert rewards == list(rew.values())
        assert status == env.search.status.tolist()
    assert log == env.history and state.done


def test_reference_keyword_is_accepted_and_ignored():
    """reference=True is a documented no-op (one step): the same episode."""
    a = started()
    b = RegretSearchEnv(ScenarioConfig.from_scenario(**SMALL), reference=True)
    b.reset(seed=1)
    for env in (a, b):
        while env.agents:
            env.step(dict.fromkeys(env.agents, 1))
    assert a.metrics() == b.metrics() and a.history == b.history


def test_public_inspection_for_the_tools():
    """path_cells, distances, local_costs, planner_memo, planned_paths, plan_hook."""
    env = started()
    calls = []
    env.plan_hook = lambda r, cell, unvisited, cost: calls.append((r, cell, unvisited.sum()))
    env.step(dict.fromkeys(env.agents, 0))
    assert [r for r, *_ in calls] == [0, 1, 2] and all(n == 23 for *_, n in calls)
    path = env.path_cells(0)
    assert path[0] == env.config.start_index and len(path) == 2
    path.append(99)  # a copy
    assert len(env.path_cells(0)) == 2
    d = env.distances()
    assert d[0, 0] == 0.0 and d[0, 1] == 1.0
    cost = env.local_costs(1)
    assert cost.shape == (24,) and np.array_equal(cost, env.expected_cost_map(1).ravel())
    cost[:] = 0.0
    assert env.local_costs(1).any()
    memo = env.planner_memo
    assert memo is not None and memo.work()["calls"] > 0
    assert len(env.planned_paths()) == 3
    with pytest.raises(ValueError, match="plan_hook"):
        env.plan_hook = 3  # type: ignore[assignment]
    env.plan_hook = None
    with pytest.raises(ValueError, match="robot"):
        env.local_costs(3)


def test_inspection_before_reset_says_call_reset():
    env = RegretSearchEnv(ScenarioConfig.from_scenario(**SMALL))
    for call in (lambda: env.path_cells(0), lambda: env.local_costs(0), env.returns):
        with pytest.raises(RuntimeError, match=r"call reset\(\) before"):
            call()


def test_layout_is_built_from_the_config_alone():
    """ObservationLayout takes public configuration values (no env, no import cycle)."""
    layout = ObservationLayout.for_config(ScenarioConfig.from_scenario(**SMALL))
    assert layout.size == 16 and layout.n_robots == 3
