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
    with pytest.raises(ValueError, match=r"reward.*'mission', 'incurred'"):
        ScenarioConfig(reward="total")
    with pytest.raises(ValueError, match="reward"):
        ScenarioConfig(reward=None)  # type: ignore[arg-type]


def test_defaults_are_the_specified_accounting_and_every_option_is_recorded() -> None:
    """Mission-cost rewards and ``c_H`` at service by default; ``to_dict`` names every option.

    Result files record the accounting they were made under, so a bench directory made under
    other options has another fingerprint and cannot be resumed into (or mixed with) this one.
    """
    cfg = ScenarioConfig()
    assert (cfg.reward, cfg.human_cost_at, cfg.stop_rule) == ("mission", "service", "declared")
    assert (cfg.decision_p, cfg.exchange, cfg.revisits) == ("posterior", "next_step", True)
    d = cfg.to_dict()
    for name in ("reward", "human_cost_at", "stop_rule", "decision_p", "exchange", "revisits"):
        assert d[name] == getattr(cfg, name)
    assert ScenarioConfig(reward="incurred").to_dict()["reward"] == "incurred"
    assert d != ScenarioConfig(human_cost_at="admission").to_dict()


# -- 2. when c_H is charged ------------------------------------------------------------------
def overtaking_world() -> World:
    """Four robots on 1 x 3 regions, built so that a waiter is overtaken and rejected.

    Step 1: robots 0 (``p = 0.5``) and 1 (``p ~ 0.83``) ask; the EV station keeps both
    (``c_H(n) = -2 n``: both willing at position 2), robot 0 at 1 is served, robot 1 waits.
    Step 2: robots 2 and 3 (``p = 0.5``) ask; only two robots are willing at position 3, so
    the line keeps two, the newcomers, and robot 1 is turned away. Step 3: the last of them
    is served and the fourth object declared ends the episode.
    """
    q = np.full((4, 1, 3), 0.01)
    obj = np.zeros((4, 1, 3), dtype=bool)
    q[0, 0, 0], q[1, 0, 0], q[2, 0, 1], q[3, 0, 1] = 0.3, 0.6766, 0.3, 0.3
    obj[0, 0, 0] = obj[1, 0, 0] = obj[2, 0, 1] = obj[3, 0, 1] = True
    return World.from_arrays(q, obj, obj.copy())


def play_script(env: RegretSearchEnv, script: list[list[int]]) -> list[list[float]]:
    """Play ``script[t][r]`` (then 0s); every step's rewards by robot."""
    env.reset(seed=0)
    out = []
    while env.agents:
        acts = script[len(out)] if len(out) < len(script) else [0] * env.config.n_robots
        _, rew, *_ = env.step({f"robot_{r}": a for r, a in enumerate(acts)})
        out.append([rew[f"robot_{r}"] for r in range(env.config.n_robots)])
    return out


def human_part(env: RegretSearchEnv, rewards: list[list[float]]) -> list[list[float]]:
    """Each step's rewards less the travel and wrong-detection costs of the events."""
    out = [list(row) for row in rewards]
    for t, ev in enumerate(env.history):
        for r, _, _, cost in ev.moves:
            out[t][r] -= cost
        for f in ev.finalised:
            if not f.correct:
                out[t][f.robot] -= CW
    return out


@pytest.mark.parametrize("at", ["admission", "service"])
def test_human_cost_at_admission_or_service(at: str) -> None:
    env = env_of(overtaking_world(), human_cost_at=at, service_rate=1)
    rewards = play_script(env, [[1, 1, 0, 0], [0, 0, 1, 1]])
    h = env.history
    assert env.search is not None
    ps = env.search.p_correct[:, 0]
    assert ps[0] == pytest.approx(0.5) and 0.8 < ps[1] < 0.8667  # the line's preconditions
    assert h[0].admissions == [(0, 1), (1, 2)] and h[0].services == [0]
    assert h[1].rejections == [1] and h[1].line in ([2, 3], [3, 2])
    first, second = h[1].line
    assert sorted(h[1].admissions) == sorted([(first, 1), (second, 2)])
    assert h[1].services == [first] and h[2].services == [second]
    assert len(h) == 3 and env.search.terminated
    paid = human_part(env, rewards)
    expected = [[0.0] * 4 for _ in range(3)]
    if at == "admission":
        expected[0][0], expected[0][1] = -2.0, -4.0  # robot 1 keeps c_H(2) though rejected
        expected[1][first], expected[1][second] = -2.0, -4.0
    else:
        expected[0][0] = -2.0  # served in step 1 at position 1; robot 1 pays nothing
        expected[1][first] = -2.0
        expected[2][second] = -4.0  # its admission position 2, though served from 1
    np.testing.assert_allclose(paid, expected, rtol=0, atol=1e-12)
    assert env.metrics()["cost_human"] == sum(map(sum, expected))


def test_human_cost_at_is_validated_by_name() -> None:
    with pytest.raises(ValueError, match=r"human_cost_at.*'service', 'admission'"):
        ScenarioConfig(human_cost_at="request")


# -- 3. stop rule ----------------------------------------------------------------------------
def test_all_cells_runs_on_past_k_declared() -> None:
    # Two false alarms in step 1 reach K = 2; under "all_cells" the robots search on.
    world = line_world(
        [[False, False, False, True], [False, False, False, True]],
        [[True, False, False, True], [True, False, False, True]],
    )
    env = env_of(world, reward="mission")
    _, declared = run(env)
    assert declared["duration_steps"] == 1 and declared["cells_finalised_pct"] == 25.0
    env = env_of(world, reward="mission", stop_rule="all_cells")
    _, m = run(env)
    assert env.search is not None and env.search.terminated
    assert m["duration_steps"] == 4 and m["cells_finalised_pct"] == 100.0
    assert m["objects_found_pct"] == 100.0 and m["cost_missed"] == 0.0
    # Truncation at max_steps still applies.
    env = env_of(world, stop_rule="all_cells", max_steps=3)
    _, m = run(env)
    assert env.search is not None and env.search.truncated and not env.search.terminated
    assert m["duration_steps"] == 3 and m["cost_missed"] == 2 * CW


def test_all_cells_on_a_paper_scenario_finalises_every_cell() -> None:
    env, agent = make_team("never", "low_accuracy_high_cost", seed=1)
    agent.reset(1)
    m_declared = run_agent(env, agent, 1)
    env, agent = make_team("never", "low_accuracy_high_cost", seed=1, stop_rule="all_cells")
    agent.reset(1)
    m = run_agent(env, agent, 1)
    assert m_declared["cells_finalised_pct"] < 100.0 == m["cells_finalised_pct"]
    assert m["duration_steps"] > m_declared["duration_steps"]


def run_agent(env: RegretSearchEnv, agent: Any, seed: int) -> dict[str, float]:
    obs, _ = env.reset(seed=seed)
    while env.agents:
        obs, *_ = env.step(agent.act(obs))
    return env.metrics()


def test_stop_rule_is_validated_by_name() -> None:
    with pytest.raises(ValueError, match=r"stop_rule.*'declared', 'all_cells'"):
        ScenarioConfig.from_scenario("path_planning", stop_rule="K")


# -- 4. decision probability -----------------------------------------------------------------
def test_prior_predictive_p_is_what_the_decisions_use() -> None:
    from regret_search_env.beliefs import detection_accuracy
    from regret_search_env.env.observation import INDEX

    seen = {}
    for decision_p in ("posterior", "prior_predictive"):
        env, agent = make_team("ev", "low_accuracy_high_cost", seed=5, decision_p=decision_p)
        obs, _ = env.reset(seed=5)
        agent.reset(5)
        state = env.search
        assert state is not None and env.world is not None
        cfg = env.config
        n = cfg.n_robots
        a, d = cfg.sensors[:, 0:1], cfg.sensors[:, 1:2]
        pbar = detection_accuracy(env.world.priors.reshape(n, -1), a, d)
        asked = 0
        for _ in range(30):
            if not env.agents:
                break
            actions = agent.act(obs)
            length = round(float(obs["robot_0"][INDEX["line_length"]]) * n)
            for r in range(n):
                o = obs[f"robot_{r}"]
                if o[INDEX["pending"]] != 1.0:
                    continue
                cell = int(state.cell[r])
                p = float(o[INDEX["p_correct"]])
                if decision_p == "prior_predictive":
                    assert p == np.float32(pbar[r, cell])
                # The EV robot asks iff c_H(L + 1) - (1 - p) c_w > 0, with the p it observed.
                c_h = cfg.schedule.values(n)[min(length, n - 1)]
                e = c_h - (1.0 - float(state.p_correct[r, cell])) * cfg.c_wrong
                assert actions[f"robot_{r}"] == int(e > 0)
                asked += actions[f"robot_{r}"]
            obs, *_ = env.step(actions)
            line = env.history[-1].line
            if decision_p == "prior_predictive":  # the line's robots have not moved
                assert env.history[-1].line_p == [float(pbar[r, state.cell[r]]) for r in line]
        assert asked > 0
        seen[decision_p] = (env.metrics()["human_services"], env.metrics()["requests"])
    assert seen["posterior"] != seen["prior_predictive"]


def test_decision_p_is_validated_by_name() -> None:
    with pytest.raises(ValueError, match=r"decision_p.*'posterior', 'prior_predictive'"):
        ScenarioConfig(decision_p="prior")


# -- 5. exchange -----------------------------------------------------------------------------
@pytest.mark.parametrize("exchange", ["next_step", "same_step"])
def test_exchange_moves_served_and_rejected_robots_now_or_next(exchange: str) -> None:
    env = env_of(overtaking_world(), service_rate=1, exchange=exchange)
    play_script(env, [[1, 1, 0, 0], [0, 0, 1, 1]])
    h = env.history
    assert h[0].services == [0] and h[1].rejections == [1]  # as in the human-cost test

    def moved(t: int) -> set[int]:
        return {r for r, *_ in h[t].moves}

    if exchange == "next_step":
        assert 0 not in moved(0) and 0 in moved(1)  # served in step 1, moves in step 2
        assert 0 not in h[1].accepted  # in EXCHANGE during step 2: no decision
        assert 1 not in moved(1) and 1 in moved(2)  # rejected in step 2, moves in step 3
    else:
        assert 0 in moved(0) and 0 in h[1].accepted  # moved, so it decided in step 2
        assert 1 in moved(1)
        assert h[2].services[0] in moved(2)  # the last service moves in its step too
    # Either way a robot moves at most once per step, and every robot's path is distinct.
    for ev in h:
        robots = [r for r, *_ in ev.moves]
        assert len(robots) == len(set(robots))
    for r in range(4):
        assert len(set(env.path_cells(r))) == len(env.path_cells(r))


def test_same_step_exchange_on_a_paper_scenario_never_leaves_a_robot_in_exchange() -> None:
    from regret_search_env.core.state import RobotStatus

    env, agent = make_team("regret", "high_accuracy_low_cost", seed=2, exchange="same_step")
    obs, _ = env.reset(seed=2)
    agent.reset(2)
    while env.agents:
        obs, *_ = env.step(agent.act(obs))
        assert RobotStatus.EXCHANGE not in env.search.status  # type: ignore[union-attr]
    assert env.metrics()["human_services"] > 0


def test_exchange_is_validated_by_name() -> None:
    with pytest.raises(ValueError, match=r"exchange.*'next_step', 'same_step'"):
        ScenarioConfig(exchange=1)  # type: ignore[arg-type]


# -- 6. DP without revisits ------------------------------------------------------------------
def exact_distinct(planner: Any, cur: int, mask: np.ndarray, cost: np.ndarray) -> float:
    """The best ``h``-step plan of distinct unvisited cells, by enumeration (small cases)."""
    from itertools import permutations

    cells = [int(c) for c in np.flatnonzero(mask) if c != cur]
    best = -np.inf
    for plan in permutations(cells, min(planner.horizon, len(cells))):
        value, here = 0.0, cur
        for c in plan:
            value += float(planner.transition_costs(here, c)[0, 0]) + cost[c]
            here = c
        best = max(best, value)
    return best


def test_distinct_look_ahead_is_exact_for_horizon_two_and_plans_distinct_cells() -> None:
    from regret_search_env.planning import DPPlanner

    rng = np.random.default_rng(7)
    for trial in range(30):
        h = 2 if trial < 20 else 4
        planner = DPPlanner((3, 3), h, -2.0, revisits=False)
        mask = rng.random(9) < 0.8
        cur = int(rng.integers(9))
        mask[cur] = False
        cost = -30.0 * rng.random(9)
        value, plan = planner._distinct_rollout(cur, mask, cost)
        assert len(plan) == len(set(plan)) == min(h, int(mask.sum()))
        assert cur not in plan and all(mask[c] for c in plan)
        assert planner.plan(cur, mask, cost) == plan
        assert planner.next_cell(cur, mask, cost) == (plan[0] if plan else None)
        exact = exact_distinct(planner, cur, mask, cost)
        if h == 2:
            assert value == pytest.approx(exact, rel=1e-12, abs=1e-12)
        else:
            assert value <= exact + 1e-9  # a lower bound: the rollout is one distinct plan


def test_revisiting_look_ahead_bounces_where_the_distinct_one_does_not() -> None:
    from regret_search_env.planning import DPPlanner

    # Two cheap neighbours and far expensive cells: the recursion as written plans to bounce.
    cost = np.full(9, -20.0)
    cost[[1, 3]] = -1.0
    mask = np.ones(9, dtype=bool)
    mask[0] = False
    with_revisits = DPPlanner((3, 3), 4, -2.0).plan(0, mask, cost)
    assert len(set(with_revisits)) < len(with_revisits)
    distinct = DPPlanner((3, 3), 4, -2.0, revisits=False).plan(0, mask, cost)
    assert len(set(distinct)) == len(distinct) == 4


def test_distinct_look_ahead_on_path_planning_compared() -> None:
    """Both look-aheads on a path_planning world: plans, paths and the section 9 measures."""
    from regret_search_env.experiments.bench import episode_extras
    from regret_search_env.planning import DPPlanner

    out = {}
    for revisits in (True, False):
        env, agent = make_team("ev", "path_planning", seed=0, horizon=8, revisits=revisits)
        agent.reset(0)
        obs, _ = env.reset(seed=0)
        if revisits:  # the first plan, before any move, under both look-aheads
            mask, cost = ~env.search.visited[0], env.search.local_cost[0]  # type: ignore[union-attr]
            cur = int(env.search.cell[0])  # type: ignore[union-attr]
            rev = DPPlanner((20, 20), 8, -2.0)
            dis = DPPlanner((20, 20), 8, -2.0, revisits=False)
            plan_dis = dis.plan(cur, mask, cost)
            assert len(set(plan_dis)) == len(plan_dis) == 8
            value_rev = rev.values(mask, cost)[8, cur]
            assert dis._distinct_rollout(cur, mask, cost)[0] <= value_rev + 1e-9
        while env.agents:
            obs, *_ = env.step(agent.act(obs))
        path = env.path_cells(0)
        assert len(path) == len(set(path))  # the walked path never repeats a cell
        if not revisits:
            assert env.mechanics.memo is None  # the numpy rollout, not the compiled kernel
        out[revisits] = (env.metrics(), path, episode_extras(env))
    assert out[True][1] != out[False][1]  # the look-ahead changes the path
    for _, _, extras in out.values():  # the path_planning claim holds under both
        assert extras["path_step_distance"] < extras["path_random_distance"]
        assert extras["path_early_cost_gain"] > 0.0


def test_revisits_is_validated_by_name() -> None:
    from regret_search_env.planning import DPPlanner, make_planner

    for bad in ("no", 0, None):
        with pytest.raises(ValueError, match="revisits"):
            ScenarioConfig(revisits=bad)  # type: ignore[arg-type]
        with pytest.raises(ValueError, match="revisits"):
            DPPlanner((2, 2), 2, -1.0, revisits=bad)  # type: ignore[arg-type]
        with pytest.raises(ValueError, match="revisits"):
            make_planner("dp", (2, 2), 2, -1.0, revisits=bad)  # type: ignore[arg-type]
    # A region whose rollout tables would not fit in memory is refused, by name.
    with pytest.raises(ValueError, match=r"revisits.*GiB"):
        ScenarioConfig(n_robots=1, region_shape=(120, 120), revisits=False)
    with pytest.raises(ValueError, match=r"revisits.*GiB"):
        DPPlanner((120, 120), 2, -1.0, revisits=False)
    assert ScenarioConfig(n_robots=1, region_shape=(120, 120), planner="greedy", revisits=False)
    assert ScenarioConfig().to_dict()["revisits"] is True
    assert ScenarioConfig(revisits=False).to_dict()["revisits"] is False


# -- the options with the compiled pieces -----------------------------------------------------
@pytest.mark.parametrize(
    "over",
    [
        {"decision_p": "prior_predictive"},
        {"exchange": "same_step", "human_cost_at": "service"},
        {"decision_p": "prior_predictive", "exchange": "same_step", "stop_rule": "all_cells"},
    ],
)
def test_compiled_line_kernel_and_numpy_path_agree_under_the_options(over: dict) -> None:
    from regret_search_env.decision.models import RegretModel
    from regret_search_env.station import HAVE_LINE_KERNEL

    class Subclass(RegretModel):  # overrides the net advantage: the station takes numpy
        def _net_advantage(self, *args):
            return super()._net_advantage(*args)

    base = RegretModel.preset("calibrated")
    sub = Subclass(**{f: getattr(base, f) for f in ("alpha1", "alpha2", "alpha3", "beta1",
                                                     "beta2", "gamma0", "gamma1")})  # fmt: skip
    out = []
    for station in (base, sub):
        env = RegretSearchEnv(
            ScenarioConfig.from_scenario("high_accuracy_low_cost", **over), station=station
        )
        assert env.mechanics._line_method == (0 if station is base and HAVE_LINE_KERNEL else -1)
        env.reset(seed=4)
        rng = np.random.default_rng(0)
        while env.agents:
            env.step({a: int(rng.integers(2)) for a in env.agents})
        out.append(([(e.line, e.rejections, e.services) for e in env.history], env.metrics()))
    assert out[0] == out[1]
    assert out[0][1]["human_services"] > 0  # the station had lines to order
