"""The time-step mechanics of docs/model.md section 6, pinned on tiny hand-built worlds.

Every world below has priors ``q = 0.5`` and symmetric sensors ``a = d = s``, so a robot's
``p_r`` is exactly ``s`` whatever it observes. The station uses the expected-value model
with ``c_w = -30`` and ``c_H(n) = -n`` unless said otherwise, so its net advantage is
``e(n) = 30 (1 - p) - n`` and every decision of the station is known in advance:
``p = 0.6 -> 12 - n``, ``p = 0.8 -> 6 - n``, ``p = 0.9 -> 3 - n``, ``p = 1 -> -n`` (always
rejected). The lawnmower planner makes paths known: along a ``1 x W`` region it walks
right one cell per step (distance 1, travel cost ``kappa``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from regret_search_env import regret_search_v0
from regret_search_env.env.regret_search import RobotStatus
from regret_search_env.world import World

C_W = -30.0


def make_env(
    objects,
    observations,
    *,
    priors=None,
    human=None,
    sensor=(0.5, 0.5),
    station="ev",
    ordering="paper",
    human_cost=-1.0,
    service_rate=1,
    planner="lawnmower",
    kappa=-2.0,
    **overrides,
):
    """A ``parallel_env`` on a hand-made world (``objects``/``observations``: (R, H, W))."""
    objects = np.asarray(objects, dtype=bool)
    observations = np.asarray(observations, dtype=bool)
    priors = np.full(objects.shape, 0.5) if priors is None else np.asarray(priors, float)
    world = World.from_arrays(priors, objects, observations, human)
    n_robots, height, width = objects.shape
    return regret_search_v0.parallel_env(
        station=station,
        ordering=ordering,
        world=world,
        n_robots=n_robots,
        region_shape=(height, width),
        n_objects=int(objects.sum()),
        sensor=sensor,
        c_wrong=C_W,
        human_cost=human_cost,
        service_rate=service_rate,
        planner=planner,
        kappa=kappa,
        **overrides,
    )


def empty(n_robots, height, width):
    return np.zeros((n_robots, height, width), dtype=bool)


def act(env, **chosen):
    """Step with ``chosen`` actions (robot index -> action); 0 for everyone else."""
    actions = {a: 0 for a in env.agents}
    for name, a in chosen.items():
        actions[name] = a
    return env.step(actions)


def cells(env):
    return [env.robot_cell(r) for r in range(env.config.n_robots)]


def status(env):
    return [env.robot_status(r) for r in range(env.config.n_robots)]


def mask(infos, agent):
    return infos[agent]["action_mask"].tolist()


# -- section 6, rule 5: who moves when ---------------------------------------------------------
def test_R_robot_moves_in_the_same_step_and_observes_its_next_cell():
    env = make_env(empty(1, 1, 3), empty(1, 1, 3))
    obs, infos = env.reset()
    assert cells(env) == [(0, 0)] and status(env) == [RobotStatus.PENDING]
    assert mask(infos, "robot_0") == [1, 1]
    obs, _rew, *_, infos = act(env, robot_0=0)
    ev = env.history[-1]
    assert ev.accepted == [0] and ev.requests == []
    assert ev.moves == [(0, 0, 1, -2.0)]
    assert cells(env) == [(0, 1)]
    assert status(env) == [RobotStatus.PENDING]  # it observed the new cell: a new decision
    assert mask(infos, "robot_0") == [1, 1] and obs["robot_0"][3] == 1.0
    assert env.robot_path(0) == [(0, 0), (0, 1)]


def test_served_robot_spends_the_step_on_the_exchange_and_moves_in_the_next():
    env = make_env(empty(1, 1, 3), empty(1, 1, 3))
    env.reset()
    obs, rew, *_, infos = act(env, robot_0=1)
    ev = env.history[-1]
    assert ev.requests == [0] and ev.line == [0] and ev.services == [0]
    assert ev.moves == []
    assert cells(env) == [(0, 0)] and status(env) == [RobotStatus.EXCHANGE]
    assert mask(infos, "robot_0") == [1, 0]
    assert obs["robot_0"][5] == 1.0 and obs["robot_0"][3] == 0.0
    # Next step: it moves whatever action it is given (the action is ignored).
    obs, rew, *_, infos = act(env, robot_0=1)
    ev = env.history[-1]
    assert ev.moves == [(0, 0, 1, -2.0)] and ev.requests == [] and ev.accepted == []
    assert cells(env) == [(0, 1)] and status(env) == [RobotStatus.PENDING]
    assert rew["robot_0"] == -2.0


def test_rejected_robot_spends_the_step_on_the_exchange_and_moves_in_the_next():
    # p = 1: e(1) = -1 <= 0, the station turns it away; it falls back to its own detection.
    env = make_env(empty(1, 1, 3), empty(1, 1, 3), sensor=(1.0, 1.0))
    env.reset()
    _obs, rew, *_, infos = act(env, robot_0=1)
    ev = env.history[-1]
    assert ev.requests == [0] and ev.rejections == [0] and ev.line == []
    assert ev.admissions == [] and ev.services == [] and ev.moves == []
    assert [(f.robot, f.cell, f.by, f.correct) for f in ev.finalised] == [(0, 0, "rejected", True)]
    assert rew["robot_0"] == 0.0  # no c_H: it was never admitted
    assert cells(env) == [(0, 0)] and status(env) == [RobotStatus.EXCHANGE]
    assert mask(infos, "robot_0") == [1, 0]
    act(env, robot_0=1)
    assert env.history[-1].moves == [(0, 0, 1, -2.0)] and cells(env) == [(0, 1)]
    assert env.metrics()["rejections"] == 1.0 and env.metrics()["human_services"] == 0.0


def test_waiting_robot_does_not_move_at_all():
    # Three requests (all willing at positions 1-3), one service per step: the last of the
    # line waits two steps, leaves in the third and moves in the fourth.
    env = make_env(empty(3, 1, 3), empty(3, 1, 3), sensor=((0.6, 0.6), (0.7, 0.7), (0.8, 0.8)))
    env.reset()
    act(env, robot_0=1, robot_1=1, robot_2=1)
    first = env.history[-1]
    assert len(first.line) == 3 and first.services == first.line[:1]
    waiting = first.line[1:]
    assert env.line == waiting
    for r in waiting:
        assert env.robot_status(r) == RobotStatus.WAITING
    leave_step = {first.line[0]: 1}
    infos = env._infos()
    for step in (2, 3):
        # 1 for the robots whose action is masked (ignored), 0 (R) for the ones deciding.
        masked = {a: 1 for a in env.agents if mask(infos, a) == [1, 0]}
        assert {f"robot_{r}" for r in env.line} <= masked.keys()
        _, _, _, _, infos = act(env, **masked)
        ev = env.history[-1]
        assert ev.requests == []  # the masked robots' 1s were ignored
        leave_step[ev.services[0]] = step
        for r in env.line:
            assert env.robot_cell(r) == (0, 0)
            assert env.robot_status(r) == RobotStatus.WAITING
            assert mask(infos, f"robot_{r}") == [1, 0]
    assert sorted(leave_step.values()) == [1, 2, 3]
    # Every robot first moved exactly in the step after it left the line, and not before.
    act(env)
    first_move: dict[int, int] = {}
    for ev in env.history:
        for r, *_rest in ev.moves:
            first_move.setdefault(r, ev.step)
    assert first_move == {r: s + 1 for r, s in leave_step.items()}


# -- section 6, rule 2: the whole line is re-ordered ---------------------------------------------
def _overtaking_env(ordering):
    # robot 0 (p 0.8) and robot 1 (p 0.9) ask at step 1; robot 2 (p 0.6) accepts, moves, and
    # asks at step 2, when robot 1 is still waiting.
    return make_env(
        empty(3, 1, 3),
        empty(3, 1, 3),
        sensor=((0.8, 0.8), (0.9, 0.9), (0.6, 0.6)),
        ordering=ordering,
    )


def test_newcomer_with_lower_p_is_placed_ahead_of_an_earlier_waiter():
    env = _overtaking_env("paper")
    env.reset()
    assert [env.pending_p(r) for r in range(3)] == pytest.approx([0.8, 0.9, 0.6])
    act(env, robot_0=1, robot_1=1, robot_2=0)
    # Paper rule: position 2 takes the largest 0 - e(2) (robot 1, e(2) = 1 < 4).
    assert env.history[-1].line == [0, 1] and env.history[-1].overtaken == []
    assert env.line == [1]
    act(env, robot_2=1)
    ev = env.history[-1]
    assert ev.requests == [2]
    # Candidates: robot 1 (e(2) = 1) and robot 2 (e(2) = 10): robot 1 is put last.
    assert ev.line == [2, 1]
    assert ev.overtaken == [1]
    assert ev.admissions == [(2, 1)]
    assert ev.services == [2]
    assert env.line == [1]
    assert env.robot_status(1) == RobotStatus.WAITING


def test_fifo_keeps_earlier_waiters_ahead():
    env = _overtaking_env("fifo")
    env.reset()
    act(env, robot_0=1, robot_1=1, robot_2=0)
    assert env.history[-1].line == [0, 1]
    act(env, robot_2=1)
    ev = env.history[-1]
    assert ev.line == [1, 2] and ev.overtaken == [] and ev.admissions == [(2, 2)]
    assert env.line == [2]


def test_regret_station_also_reorders_the_whole_line():
    # Same story with the regret station (yg preset) and c_H(n) = -1.5 n: both robots of
    # the first step are willing; the newcomer with the lowest p goes ahead of the waiter.
    env = make_env(
        empty(3, 1, 3),
        empty(3, 1, 3),
        sensor=((0.55, 0.55), (0.6, 0.6), (0.5, 0.5)),
        station="regret",
        human_cost=-1.5,
    )
    env.reset()
    act(env, robot_0=1, robot_1=1, robot_2=0)
    first = env.history[-1]
    assert sorted(first.line) == [0, 1]
    waiter = env.line[0]
    act(env, robot_2=1)
    ev = env.history[-1]
    assert ev.line[0] == 2 and waiter in ev.line
    assert ev.overtaken == [waiter]
    assert env.line == [waiter]


# -- section 6, rules 3 and 4: service and line length ----------------------------------------
def test_human_serves_the_first_k_of_the_ordered_line_and_length_is_after_ordering():
    # Five requests, one of them (p = 1) rejected: the line holds four after ordering; k = 2.
    # e(4) = 8, 6.5, -4, 5, 3.5: M = 4 (e(5) has only four willing robots).
    sensors = ((0.6, 0.6), (0.65, 0.65), (1.0, 1.0), (0.7, 0.7), (0.75, 0.75))
    env = make_env(empty(5, 1, 4), empty(5, 1, 4), sensor=sensors, service_rate=2)
    env.reset()
    act(env, **{f"robot_{r}": 1 for r in range(5)})
    ev = env.history[-1]
    assert ev.rejections == [2]
    assert len(ev.line) == 4 and set(ev.line) == {0, 1, 3, 4}
    assert ev.services == ev.line[:2]
    assert env.line == ev.line[2:]
    assert [f.robot for f in ev.finalised if f.by == "human"] == ev.line[:2]
    m = env.metrics()
    assert m["avg_queue_length"] == 4.0  # after ordering (not 5), before service (not 2)
    assert m["human_services"] == 2.0
    act(env)  # no new request: the two waiters are served
    ev = env.history[-1]
    assert ev.line == env.history[0].line[2:] and ev.services == ev.line
    assert env.metrics()["avg_queue_length"] == (4 + 2) / 2
    act(env)  # nobody asks: an empty line counts as 0
    assert env.history[-1].line == []
    assert env.metrics()["avg_queue_length"] == pytest.approx((4 + 2 + 0) / 3)
    assert env.metrics()["human_utilization"] == pytest.approx(4 / (2 * 3))


# -- section 6, rule 6: episode end -------------------------------------------------------------
def test_terminates_when_declared_objects_reach_K():
    objects = empty(1, 1, 4)
    objects[0, 0, 2] = True
    observations = objects.copy()  # the sensor is right everywhere
    env = make_env(objects, observations)
    env.reset()
    for _step in (1, 2):
        _, _, term, trunc, _ = act(env)
        assert not any(term.values()) and not any(trunc.values()) and env.agents
    _, _, term, trunc, _ = act(env)  # declares cell 2 present: K = 1 reached
    assert term == {"robot_0": True} and trunc == {"robot_0": False}
    assert env.agents == []
    assert env.metrics()["declared"] == 1.0 and env.metrics()["cells_finalised_pct"] == 75.0


def test_declared_counts_false_alarms_towards_K():
    # docs/model.md section 6: "the team's declared objects reach K" -- a false alarm is a
    # declared object too.
    objects = empty(1, 1, 3)
    objects[0, 0, 2] = True
    observations = empty(1, 1, 3)
    observations[0, 0, 0] = True  # a false alarm on the start cell
    env = make_env(objects, observations)
    env.reset()
    _, _, term, _, _ = act(env)
    assert term["robot_0"] and env.metrics()["false_alarms"] == 1.0


def test_terminates_when_every_cell_is_finalised():
    objects = empty(2, 1, 2)
    objects[1, 0, 1] = True
    env = make_env(objects, empty(2, 1, 2))  # the object is missed: declared stays 0 < K
    env.reset()
    _, _, term, _, _ = act(env)
    assert not term["robot_0"]
    _, _, term, trunc, _ = act(env)
    assert term == {"robot_0": True, "robot_1": True}
    assert trunc == {"robot_0": False, "robot_1": False}
    assert env.metrics()["declared"] == 0.0 and env.metrics()["misses"] == 1.0
    assert status(env) == [RobotStatus.FINISHED, RobotStatus.FINISHED]


def test_truncates_at_max_steps():
    env = make_env(empty(1, 1, 5), empty(1, 1, 5), max_steps=2)
    env.reset()
    _, _, term, trunc, _ = act(env)
    assert not term["robot_0"] and not trunc["robot_0"]
    _, _, term, trunc, _ = act(env)
    assert term == {"robot_0": False} and trunc == {"robot_0": True}
    assert env.agents == [] and env.metrics()["duration_steps"] == 2.0
    with pytest.raises(RuntimeError, match="reset"):
        act(env)


def test_termination_wins_over_truncation_on_the_last_step():
    env = make_env(empty(1, 1, 2), empty(1, 1, 2), max_steps=2)
    env.reset()
    act(env)
    _, _, term, trunc, _ = act(env)
    assert term["robot_0"] and not trunc["robot_0"]


# -- masked actions -----------------------------------------------------------------------------
def _trajectory(env, seed, masked_action):
    obs, infos = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    while env.agents:
        actions = {
            a: int(rng.integers(2)) if infos[a]["action_mask"][1] else masked_action
            for a in env.agents
        }
        obs, rew, term, trunc, infos = env.step(actions)
        out.append((obs, rew, term, trunc, {a: i["action_mask"] for a, i in infos.items()}))
    events = [(e.line, e.services, e.rejections, e.admissions, e.moves) for e in env.history]
    return out, events, env.metrics()


def _same(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    return a == b


@pytest.mark.parametrize("seed", [0, 1])
def test_masked_actions_change_nothing(seed):
    env = regret_search_v0.parallel_env(
        "high_accuracy_low_cost", region_shape=(3, 3), n_objects=20, service_rate=1, horizon=3
    )
    zero = _trajectory(env, seed, 0)
    one = _trajectory(env, seed, 1)
    assert len(zero[0]) > 5
    # The masked robots really were there (waiting / leaving / finished).
    assert any(not m[1] for step in zero[0][1:] for m in step[4].values()), (
        "no masked robot in the episode"
    )
    assert _same(zero, one)


def test_finished_robot_is_done_and_its_actions_are_ignored():
    # 1 x 2 regions, k = 1. Robot 0 finishes at step 2 while robot 2 still waits.
    env = make_env(empty(3, 1, 2), empty(3, 1, 2), sensor=((0.6, 0.6), (0.8, 0.8), (0.9, 0.9)))
    env.reset()
    act(env)  # everyone accepts and moves to cell 1
    obs, rew, term, _, infos = act(env, robot_1=1, robot_2=1)
    assert env.history[-1].moves == []  # robot 0 had no unvisited cell left
    assert env.robot_status(0) == RobotStatus.FINISHED
    assert mask(infos, "robot_0") == [1, 0] and obs["robot_0"][6] == 1.0
    assert obs["robot_0"][3] == 0.0 and obs["robot_0"][0] == 0.0
    assert rew["robot_0"] == 0.0 and not term["robot_0"]
    assert len(env.line) == 1
    before = env.finalised_map(0).copy(), env.metrics()
    obs, rew, term, _, _ = act(env, robot_0=1, robot_1=1, robot_2=1)
    ev = env.history[-1]
    assert 0 not in ev.requests and 0 not in ev.line and ev.requests == []
    assert all(r != 0 for r, *_ in ev.moves)
    assert rew["robot_0"] == 0.0 and env.robot_cell(0) == (0, 1)
    assert np.array_equal(env.finalised_map(0), before[0])
    assert term["robot_0"]  # the waiter was served: every cell is final


# -- costs and rewards --------------------------------------------------------------------------
def test_hand_checked_episode_costs_and_metrics():
    # One robot, 1 x 5 region, objects at cells 1 and 4 (K = 2), k = 2.
    #   step 1: R at cell 0 (empty, reads absent: right)  0, move to 1: -2
    #   step 2: R at cell 1 (object, reads absent: miss) -30, move to 2: -2
    #   step 3: R at cell 2 (empty, reads present: false alarm) -30, move to 3: -2
    #   step 4: H at cell 3 (empty, reads present): admitted at position 1: c_H(1) = -1,
    #           served, the human says absent (right)
    #   step 5: leaves the exchange: move to 4: -2 (its action is ignored)
    #   step 6: R at cell 4 (object, reads present: right); declared = 2 = K: terminated
    objects = np.array([[[0, 1, 0, 0, 1]]], dtype=bool)
    observations = np.array([[[0, 0, 1, 1, 1]]], dtype=bool)
    env = make_env(objects, observations, service_rate=2)
    env.reset()
    plan = [0, 0, 0, 1, 1, 0]
    rewards = []
    for step, a in enumerate(plan, start=1):
        _, rew, term, trunc, _ = act(env, robot_0=a)
        rewards.append(rew["robot_0"])
        assert term["robot_0"] == (step == 6) and not trunc["robot_0"]
    assert rewards == [-2.0, -32.0, -32.0, -1.0, -2.0, 0.0]
    m = env.metrics()
    assert m["objects_found_pct"] == 50.0
    assert m["false_alarms"] == 1.0
    assert m["misses"] == 1.0
    assert m["human_services"] == 1.0
    assert m["requests"] == 1.0 and m["rejections"] == 0.0
    assert m["duration_steps"] == 6.0
    assert m["human_utilization"] == pytest.approx(1 / (2 * 6))
    assert m["avg_queue_length"] == pytest.approx(1 / 6)
    assert m["declared"] == 2.0 and m["cells_finalised_pct"] == 100.0
    assert m["team_cost"] == sum(rewards) == -69.0
    assert (m["cost_wrong"], m["cost_human"], m["cost_travel"]) == (-60.0, -1.0, -8.0)
    assert env.declared_map(0).tolist() == [[False, False, True, False, True]]


def test_human_cost_is_charged_at_admission_at_each_position():
    # A table schedule, not a slope, so the charge is looked up at the admitted position.
    # e(n) = 30 (1 - p) + c_H(n) > 0 for all three robots at all three positions.
    table = [-1.0, -4.0, -4.5]
    env = make_env(
        empty(3, 1, 2),
        empty(3, 1, 2),
        sensor=((0.6, 0.6), (0.7, 0.7), (0.8, 0.8)),
        human_cost=table,
        kappa=0.0,
        human_cost_at="admission",
    )
    env.reset()
    _, rew, *_ = act(env, robot_0=1, robot_1=1, robot_2=1)
    ev = env.history[-1]
    assert sorted(p for _, p in ev.admissions) == [1, 2, 3]
    for r, pos in ev.admissions:
        assert rew[f"robot_{r}"] == table[pos - 1]
        assert ev.line[pos - 1] == r
    assert env.metrics()["cost_human"] == sum(table)
    _, rew, *_ = act(env)  # waiters pay nothing more for staying in the line
    assert env.history[-1].line == ev.line[1:] and env.history[-1].admissions == []
    assert rew == dict.fromkeys(env.possible_agents, 0.0)
    assert env.metrics()["cost_human"] == sum(table)


def test_wrong_detection_costs_c_w_exactly_whoever_finalises_it():
    # Robot 0's cell 0 holds an object its sensor misses (R: a miss); robot 1 asks the
    # human, who is wrong at its cell 0 (a mistaken check is charged too); robot 2 is right.
    objects = empty(3, 1, 2)
    objects[0, 0, 0] = True
    objects[2, 0, 0] = True
    observations = objects.copy()
    observations[0, 0, 0] = False
    human = objects.copy()
    human[1, 0, 0] = True  # the human reports an object that is not there
    env = make_env(objects, observations, human=human, kappa=0.0, service_rate=3)
    env.reset()
    _, rew, *_ = act(env, robot_0=0, robot_1=1, robot_2=0)
    ev = env.history[-1]
    wrong = {f.robot for f in ev.finalised if not f.correct}
    assert wrong == {0, 1}
    assert rew == {"robot_0": C_W, "robot_1": C_W - 1.0, "robot_2": 0.0}
    m = env.metrics()
    assert m["cost_wrong"] == 2 * C_W and m["cost_travel"] == 0.0
    assert m["misses"] == 1.0 and m["false_alarms"] == 1.0


def test_travel_cost_is_kappa_times_distance():
    # 2 x 2 region, greedy planner, a = 0.9, d = 0.5: l_j = -(3 + 12 q_j). The diagonal cell
    # 3 has q = 0.01 and the two neighbours q = 0.9, so the robot jumps diagonally.
    priors = np.array([[[0.5, 0.9], [0.9, 0.01]]])
    for kappa in (-2.0, -0.5):
        env = make_env(
            empty(1, 2, 2),
            empty(1, 2, 2),
            priors=priors,
            sensor=(0.9, 0.5),
            planner="greedy",
            kappa=kappa,
        )
        env.reset()
        assert env.expected_cost_map(0) == pytest.approx(-(3 + 12 * priors[0]))
        _, rew, *_ = act(env)
        assert env.history[-1].moves == [(0, 0, 3, pytest.approx(kappa * math.sqrt(2)))]
        assert rew["robot_0"] == pytest.approx(kappa * math.sqrt(2))
        assert env.robot_cell(0) == (1, 1)
        _, rew, *_ = act(env)  # 3 -> 1 (lowest index of the tied neighbours): distance 1
        assert env.robot_cell(0) == (0, 1) and rew["robot_0"] == kappa
        assert env.metrics()["cost_travel"] == pytest.approx(kappa * (math.sqrt(2) + 1))


@pytest.mark.parametrize("scenario", ["high_accuracy_low_cost", "low_accuracy_high_cost"])
def test_rewards_sum_to_mission_cost_over_a_random_episode(scenario):
    env = regret_search_v0.parallel_env(scenario, region_shape=(4, 4), n_objects=30)
    _obs, infos = env.reset(seed=11)
    rng = np.random.default_rng(0)
    total = 0.0
    returns = dict.fromkeys(env.possible_agents, 0.0)
    while env.agents:
        actions = {a: int(rng.integers(2)) if infos[a]["action_mask"][1] else 0 for a in env.agents}
        _obs, rew, _term, _trunc, infos = env.step(actions)
        for a, r in rew.items():
            returns[a] += r
            total += r
    m = env.metrics()
    assert m["mission_cost"] == pytest.approx(total, abs=1e-9)
    assert m["mission_cost"] == pytest.approx(m["incurred_cost"] + m["cost_missed"])
    assert m["team_cost"] == m["incurred_cost"]
    assert m["incurred_cost"] == pytest.approx(m["cost_wrong"] + m["cost_human"] + m["cost_travel"])
    wrong = sum(not f.correct for ev in env.history for f in ev.finalised)
    assert wrong == m["false_alarms"] + m["misses"]
    assert m["cost_wrong"] == pytest.approx(C_W * wrong)
    # c_H is charged at service, at the position each robot was given when admitted.
    schedule = env.config.schedule.values(10)
    admitted: dict[int, int] = {}
    charged = 0.0
    for ev in env.history:
        admitted.update(ev.admissions)
        charged += sum(float(schedule[admitted[r] - 1]) for r in ev.services)
    assert m["cost_human"] == pytest.approx(charged)
    assert m["cost_travel"] == pytest.approx(sum(c for ev in env.history for *_, c in ev.moves))
    assert m["human_utilization"] == pytest.approx(
        m["human_services"] / (env.config.service_rate * m["duration_steps"])
    )
    assert m["avg_queue_length"] == pytest.approx(
        sum(len(ev.line) for ev in env.history) / len(env.history)
    )


# -- wrong actions get clear errors ----------------------------------------------------------------
@pytest.fixture
def two_robots():
    env = make_env(empty(2, 1, 3), empty(2, 1, 3))
    env.reset()
    return env


@pytest.mark.parametrize("bad", [2, -1, 0.5, "a", None, True, [0, 1]])
def test_out_of_range_action_is_refused(two_robots, bad):
    with pytest.raises(ValueError) as err:
        two_robots.step({"robot_0": 0, "robot_1": bad})
    msg = str(err.value)
    assert "robot_1" in msg and repr(bad) in msg
    assert "0" in msg and "1" in msg and "expected" in msg
    assert two_robots.step_count == 0  # refused before anything happened


def test_numpy_actions_are_accepted(two_robots):
    two_robots.step({"robot_0": np.int64(1), "robot_1": np.array([0])})
    assert two_robots.history[-1].requests == [0]


def test_missing_action_is_refused(two_robots):
    with pytest.raises(ValueError, match=r"robot_1.*missing.*every live agent \(0 or 1\)"):
        two_robots.step({"robot_0": 0})


def test_unknown_agent_is_refused(two_robots):
    with pytest.raises(ValueError, match=r"'robot_7'.*robot_0.*robot_1"):
        two_robots.step({"robot_0": 0, "robot_1": 0, "robot_7": 1})


def test_actions_must_be_a_dict(two_robots):
    with pytest.raises(ValueError, match="actions"):
        two_robots.step([0, 0])


def test_step_after_the_end_or_before_reset_is_refused():
    env = make_env(empty(1, 1, 1), empty(1, 1, 1))
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"robot_0": 0})
    env.reset()
    _, _, term, _, _ = act(env)
    assert term["robot_0"]
    with pytest.raises(RuntimeError, match="ended"):
        env.step({"robot_0": 0})
