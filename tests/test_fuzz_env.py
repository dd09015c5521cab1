"""Fuzzing ``parallel_env(**overrides)``, ``reset`` and ``step`` with valid and invalid values.

Every outcome must be a valid episode or a ``ValueError``/``TypeError`` whose message names
the field (or the argument) at fault: no other exception, no warning (the suite turns
warnings into errors), no NaN or inf in observations, rewards or metrics, observations
inside their declared space. Small sizes keep each example fast; ``derandomize`` and no
example database keep the run the same on every machine.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from regret_search_env import regret_search_v0
from regret_search_env.human import FatigueModel

NASTY_FLOATS = st.sampled_from(
    [float("nan"), float("inf"), -float("inf"), -1e308, 1e308, -1e13, -1e12, -1e-300, 0.0, 5e-324]
)
WRONG_TYPES = st.sampled_from(["3", None, b"x", [1], {"a": 1}, True, 2.5, object()])


def pair(strategy: st.SearchStrategy) -> st.SearchStrategy:
    return st.tuples(strategy, strategy)


def malformed_pair(strategy: st.SearchStrategy) -> st.SearchStrategy:
    """Pairs of wrong length, or no pair at all."""
    return st.one_of(
        st.tuples(strategy), st.tuples(strategy, strategy, strategy), st.just(()), WRONG_TYPES
    )


def bad_reals(lo: float, hi: float) -> st.SearchStrategy:
    """Floats just outside ``[lo, hi]``, NaN, infinities, huge finite values, wrong types."""
    return st.one_of(
        st.sampled_from([lo - 1.0, hi + 1.0]) if math.isfinite(lo + hi) else NASTY_FLOATS,
        NASTY_FLOATS,
        WRONG_TYPES,
    )


#: field -> (valid values, mostly invalid values); "valid" may still be refused in
#: combination (more objects than cells, a start cell outside a smaller region...).
FIELDS: dict[str, tuple[st.SearchStrategy, st.SearchStrategy]] = {
    "n_robots": (st.integers(1, 4), st.one_of(st.integers(-2, 0), st.just(10**12), WRONG_TYPES)),
    "region_shape": (
        pair(st.integers(1, 4)),
        st.one_of(pair(st.sampled_from([0, -1, 10**7])), malformed_pair(st.integers(1, 3))),
    ),
    "layout": (
        st.one_of(st.none(), pair(st.integers(1, 4))),
        st.one_of(pair(st.sampled_from([0, 1000, 10**6])), malformed_pair(st.integers(1, 3))),
    ),
    "n_objects": (st.integers(0, 4), st.one_of(st.integers(-2, -1), st.just(10**6), WRONG_TYPES)),
    "prior_range": (
        st.tuples(st.floats(0.0, 0.3), st.floats(0.3, 1.0)),
        st.one_of(pair(bad_reals(0.0, 1.0)), malformed_pair(st.floats(0, 1))),
    ),
    "sensor": (
        pair(st.floats(0.0, 1.0)),
        st.one_of(pair(bad_reals(0.0, 1.0)), st.lists(pair(st.floats(0, 1)), max_size=3)),
    ),
    "c_wrong": (
        st.one_of(st.floats(-1e12, -1e-300), st.sampled_from([-1e12, -30.0, -1e-300])),
        bad_reals(-1e12, 0.0),
    ),
    "human_cost": (
        st.one_of(
            st.floats(-1e10, -1e-300),
            st.lists(st.floats(1e-3, 1e10), min_size=10, max_size=12).map(
                lambda steps: [float(c) for c in -np.cumsum(steps)]  # strictly decreasing
            ),
        ),
        st.one_of(
            bad_reals(-1e11, 0.0), st.lists(st.floats(-1e14, 1.0), max_size=6), st.just("steep")
        ),
    ),
    "c_range": (st.one_of(st.none(), st.floats(1e-300, 1e12)), bad_reals(0.0, 1e12)),
    "service_rate": (st.integers(1, 4), st.one_of(st.integers(-1, 0), WRONG_TYPES)),
    "human_accuracy": (st.floats(0.0, 1.0), bad_reals(0.0, 1.0)),
    "planner": (
        st.sampled_from(["dp", "greedy", "lawnmower"]),
        st.sampled_from(["astar", None, 1, "DP"]),
    ),
    "horizon": (
        st.one_of(st.integers(1, 6), st.just(1000)),
        st.one_of(st.sampled_from([0, -1, 1001, 10**9]), WRONG_TYPES),
    ),
    "kappa": (st.one_of(st.floats(-1e12, 0.0), st.just(-1e12)), bad_reals(-1e12, 0.0)),
    "start_cell": (pair(st.integers(0, 3)), st.one_of(pair(st.integers(-2, -1)), WRONG_TYPES)),
    "max_steps": (
        st.one_of(st.none(), st.integers(1, 60), st.just(10**15)),
        st.one_of(st.integers(-1, 0), WRONG_TYPES),
    ),
    "fatigue": (
        st.builds(
            FatigueModel,
            fresh_slope=st.floats(-5.0, -0.5),
            tired_slope=st.floats(-50.0, -5.0),
            rate=st.floats(0.01, 1.0),
        ),
        st.sampled_from(["tired", 0.5]),
    ),
    # The accounting and mechanics options (docs/model.md sections 3, 6, 7).
    "reward": (st.sampled_from(["incurred", "mission"]), st.sampled_from(["total", None, 1])),
    "human_cost_at": (
        st.sampled_from(["admission", "service"]),
        st.sampled_from(["request", "", b"service"]),
    ),
    "stop_rule": (st.sampled_from(["declared", "all_cells"]), st.sampled_from(["K", 0, None])),
    "decision_p": (
        st.sampled_from(["posterior", "prior_predictive"]),
        st.sampled_from(["prior", 0.5, None]),
    ),
    "exchange": (st.sampled_from(["next_step", "same_step"]), st.sampled_from(["now", 1])),
    "revisits": (st.booleans(), st.sampled_from(["no", 0, None, 1.0])),
}
CALL_ARGS = {
    "station": st.sampled_from(["regret", "ev", "regret", "ev", "oracle", 3]),
    "ordering": st.sampled_from(["paper", "fifo", "optimal", "sorted", "brute_force", "lifo"]),
    "render_mode": st.sampled_from([None, "ansi", "ansi", "rgb", 7]),
}
SEEDS = st.one_of(
    st.none(),
    st.integers(0, 10**6),
    st.integers(0, 10**6),
    st.integers(0, 10**6),
    st.sampled_from([-1, 2**63, 2**64, 1.5, "7", True, np.int64(3)]),
)


def names_a_field(err: Exception, names: set[str]) -> bool:
    """Whether the error's message names one of ``names`` (its field or argument)."""
    msg = str(err)
    return any(name in msg for name in names)


def check_numbers(env, obs, rewards=None) -> None:
    for agent, o in obs.items():
        space = env.observation_space(agent)
        assert np.isfinite(o).all(), (agent, o)
        assert space.contains(o), (agent, o, space)
    if rewards is not None:
        assert all(math.isfinite(r) for r in rewards.values()), rewards
    metrics = env.metrics()
    assert all(math.isfinite(v) for v in metrics.values()), metrics


def bad_action(draw, env):
    """Actions that must be refused, and what the message must name."""
    agents = list(env.agents)
    kind = draw(st.integers(0, 4))
    good = dict.fromkeys(agents, 0)
    if kind == 0:
        return {**good, agents[draw(st.integers(0, len(agents) - 1))]: draw(
            st.sampled_from([2, -1, 10**20, "1", None, 0.5, [0]])
        )}  # fmt: skip
    if kind == 1:
        good.pop(agents[draw(st.integers(0, len(agents) - 1))])
        return good
    if kind == 2:
        return {**good, "robot_99": 0}
    if kind == 3:
        return [0] * len(agents)
    return "go"


@settings(
    max_examples=800,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(st.data())
def test_fuzz_parallel_env_reset_and_step(data):
    keys = data.draw(st.sets(st.sampled_from(sorted(FIELDS)), max_size=6), label="fields")
    overrides = {}
    for k in sorted(keys):
        valid, invalid = FIELDS[k]
        overrides[k] = data.draw(invalid if data.draw(st.integers(0, 9)) == 7 else valid, label=k)
    if overrides.get("fatigue") is not None and data.draw(st.integers(0, 9)) != 7:
        overrides["human_cost"] = None  # derived from the fatigue model
    if data.draw(st.integers(0, 19)) == 13:
        overrides["speed"] = 3  # not a field: refused as an unknown override
    call = {
        k: data.draw(v, label=k) for k, v in CALL_ARGS.items() if data.draw(st.integers(0, 5)) == 3
    }
    # Keep the default 10 robots' sizes small unless the example sets them.
    overrides.setdefault("region_shape", (2, 3))
    overrides.setdefault("n_objects", 2)
    overrides.setdefault("horizon", 3)
    try:
        env = regret_search_v0.parallel_env(**call, **overrides)
    except (ValueError, TypeError) as err:
        assert names_a_field(err, set(overrides) | set(call) | {"override"}), (err, overrides)
        event("refused at construction: " + str(err).split(" ")[0])
        return
    names = set(overrides) | {"seed", "n_objects"}
    seed = data.draw(SEEDS, label="seed")
    try:
        obs, infos = env.reset(seed=seed)
    except (ValueError, TypeError) as err:
        assert names_a_field(err, names), (err, overrides, seed)
        event("refused at reset")
        return
    assert seed is None or (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool))
    check_numbers(env, obs)
    if seed is None:  # an unseeded world: replay a seeded one, so the example is reproducible
        obs, infos = env.reset(seed=0)
    check_numbers(env, obs)
    event("episode played")
    n = env.config.n_robots
    for _ in range(data.draw(st.integers(1, 40), label="steps")):
        if not env.agents:
            break
        probe = data.draw(st.integers(-2, n + 1), label="robot")
        if 0 <= probe < n:
            env.robot_cell(probe)
            env.planned_path(probe)
        else:
            try:
                env.robot_cell(probe)
            except ValueError as err:
                assert "robot" in str(err)
            else:
                raise AssertionError(f"robot_cell({probe}) accepted with {n} robots")
        if data.draw(st.integers(0, 4)) == 3:
            t = env.step_count
            try:
                env.step(bad_action(data.draw, env))
            except (ValueError, TypeError) as err:
                assert "actions" in str(err), err
            else:
                raise AssertionError("an invalid action was accepted")
            assert env.step_count == t  # a refused step changes nothing
        actions = {
            a: data.draw(st.integers(0, int(infos[a]["action_mask"][1])), label="action")
            for a in env.agents
        }
        obs, rewards, _, _, infos = env.step(actions)
        check_numbers(env, obs, rewards)
        if env.render_mode == "ansi":
            assert isinstance(env.render(), str)
    check_numbers(env, obs)
