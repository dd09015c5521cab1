"""Tests of regret_search_env.planning: the DP against brute force, baselines, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from regret_search_env.planning import (
    PLANNER_NAMES,
    TIE_RTOL,
    DPPlanner,
    GreedyPlanner,
    LawnmowerPlanner,
    Planner,
    make_planner,
    region_distances,
)

SMALL_SHAPES = [(1, 1), (1, 2), (2, 2), (1, 5), (2, 3), (3, 2), (3, 3)]


def enumerate_plans(dist, kappa, unvisited, cost, current, horizon):
    """Yield (summed cost, sequence) for every admissible plan of the model's DP.

    A plan is j_1 .. j_h with every j_t in A and j_t != j_(t-1) (j_0 = current); it ends
    early only when no admissible cell is left.
    """
    cells = [int(j) for j in np.flatnonzero(unvisited)]

    def extend(here, left, total, seq):
        moves = [j for j in cells if j != here]
        if left == 0 or not moves:
            yield total, seq
            return
        for j in moves:
            yield from extend(j, left - 1, total + kappa * dist[here, j] + cost[j], (*seq, j))

    yield from extend(current, horizon, 0.0, ())


def brute_force_values(dist, kappa, unvisited, cost, current, horizon):
    """Best summed cost of the plans starting with each first move (-inf if not admissible)."""
    best = np.full(len(cost), -np.inf)
    for total, seq in enumerate_plans(dist, kappa, unvisited, cost, current, horizon):
        if seq:
            best[seq[0]] = max(best[seq[0]], total)
    return best


def dp_first_move_values(planner, current, unvisited, cost):
    """The DP's value of each first move: c_ij + l_j + V_(h-1)(j) over admissible j."""
    values = planner.values(unvisited, cost)
    q = planner.transition_cost[current] + cost + values[planner.horizon - 1]
    admissible = unvisited.copy()
    admissible[current] = False
    return np.where(admissible, q, -np.inf)


def check_choice_against(want, choice):
    """Assert the planner's choice is the lowest-indexed optimal first move of ``want``.

    ``want`` holds brute-force values. Values within 1e-11 (relative) of the best are ties
    (rounding noise of different summation orders); if some value lies in the ambiguous
    band between 1e-11 and 1e-7 below the best, only optimality is asserted.
    """
    if np.isinf(want).all():
        assert choice is None
        return
    best = want.max()
    scale = max(1.0, abs(best))
    tied = np.flatnonzero(want >= best - 1e-11 * scale)
    close = np.flatnonzero(want >= best - 1e-7 * scale)
    assert choice is not None
    assert want[choice] >= best - 1e-7 * scale
    if len(close) == len(tied):
        assert choice == tied[0]


def random_case(seed, shape, integer_costs=False):
    """A random current cell, unvisited set and local-cost vector for a region."""
    rng = np.random.default_rng(seed)
    n = shape[0] * shape[1]
    current = int(rng.integers(n))
    unvisited = rng.random(n) < rng.uniform(0.2, 1.0)
    if integer_costs:
        cost = -rng.integers(0, 4, size=n).astype(float)
    else:
        cost = -30.0 * rng.uniform(0.0, 1.0, size=n)
    return current, unvisited, cost


def test_region_distances():
    """Euclidean distances between row-major cell centres."""
    d = region_distances((2, 3))
    assert d.shape == (6, 6)
    assert d.dtype == np.float64
    assert np.array_equal(d, d.T)
    assert (np.diag(d) == 0).all()
    assert d[0, 1] == 1.0
    assert d[0, 3] == 1.0  # cell 3 is (1, 0)
    assert d[0, 5] == pytest.approx(math.sqrt(5.0))  # (0, 0) to (1, 2)
    assert d[2, 3] == pytest.approx(math.sqrt(5.0))  # (0, 2) to (1, 0)
    assert region_distances((1, 1)).shape == (1, 1)


@settings(deadline=None)
@given(
    shape=st.sampled_from(SMALL_SHAPES),
    seed=st.integers(0, 2**32 - 1),
    horizon=st.integers(1, 4),
    kappa=st.sampled_from([0.0, -0.3, -2.0, -7.5]),
)
def test_dp_matches_exhaustive_enumeration(shape, seed, horizon, kappa):
    """The DP's first-move values and choice equal those of enumerating every plan."""
    current, unvisited, cost = random_case(seed, shape)
    planner = DPPlanner(shape, horizon, kappa)
    dist = region_distances(shape)
    want = brute_force_values(dist, kappa, unvisited, cost, current, horizon)
    got = dp_first_move_values(planner, current, unvisited, cost)
    assert np.array_equal(np.isinf(got), np.isinf(want))
    finite = np.isfinite(want)
    assert np.allclose(got[finite], want[finite], rtol=1e-12, atol=1e-9)
    choice = planner.next_cell(current, unvisited, cost)
    check_choice_against(want, choice)
    if not finite.any():
        assert planner.plan(current, unvisited, cost) == []
        return
    best = want.max()
    # The read-out plan starts with the choice and achieves the optimum.
    path = planner.plan(current, unvisited, cost)
    assert path[0] == choice
    assert len(path) <= horizon
    here, total = current, 0.0
    for j in path:
        assert unvisited[j]
        assert j != here
        total += kappa * dist[here, j] + cost[j]
        here = j
    assert total == pytest.approx(best, rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_dp_matches_exhaustive_enumeration_on_a_full_3x3_region(seed):
    """Largest brute-force case: every cell but the current one unvisited, h = 4."""
    shape, horizon, kappa = (3, 3), 4, -2.0
    current, _, cost = random_case(seed, shape)
    unvisited = np.ones(9, bool)
    unvisited[current] = False
    planner = DPPlanner(shape, horizon, kappa)
    want = brute_force_values(region_distances(shape), kappa, unvisited, cost, current, horizon)
    got = dp_first_move_values(planner, current, unvisited, cost)
    assert np.allclose(got, want, rtol=1e-12, atol=1e-9)
    check_choice_against(want, planner.next_cell(current, unvisited, cost))


@settings(deadline=None)
@given(
    shape=st.sampled_from([(1, 3), (1, 4), (1, 6), (2, 3), (3, 3)]),
    seed=st.integers(0, 2**32 - 1),
    horizon=st.integers(1, 4),
    kappa=st.sampled_from([0.0, -1.0, -3.0]),
)
def test_dp_breaks_exact_ties_by_lowest_index(shape, seed, horizon, kappa):
    """With integer costs (and integer distances on a line, or kappa = 0), ties are exact.

    The DP must then pick the lowest-indexed first move among the optimal ones.
    """
    if shape[0] > 1 and kappa != 0.0:
        kappa = 0.0  # keep sums exact: diagonal distances are irrational
    current, unvisited, cost = random_case(seed, shape, integer_costs=True)
    planner = DPPlanner(shape, horizon, kappa)
    want = brute_force_values(region_distances(shape), kappa, unvisited, cost, current, horizon)
    choice = planner.next_cell(current, unvisited, cost)
    if np.isinf(want).all():
        assert choice is None
    else:
        assert choice == int(np.flatnonzero(want == want.max())[0])


def test_tie_break_example():
    """Two equally good cells at equal distance: the lower index wins, whatever the side."""
    planner = DPPlanner((1, 3), 1, -2.0)
    assert planner.next_cell(1, np.array([True, False, True]), np.array([-5.0, 0.0, -5.0])) == 0
    assert planner.next_cell(1, np.array([True, False, True]), np.array([-5.0, 0.0, -4.0])) == 2


def test_ties_up_to_rounding_go_to_the_lowest_index():
    """Plans equal in exact arithmetic but not in floats still tie (TIE_RTOL).

    From the centre of a 3 x 3 region with only cells 5 and 7 left, the 4-step plans
    5, 7, 5, 7 and 7, 5, 7, 5 cost the same; summed in floating point the second comes out
    one ulp higher with these costs. The tie must go to cell 5. With h = 3 the plans differ
    (cell 7 is cheaper), and 7 wins.
    """
    unvisited = np.zeros(9, bool)
    unvisited[[5, 7]] = True
    cost = np.zeros(9)
    cost[5], cost[7] = -6.73, -3.43
    planner = DPPlanner((3, 3), 4, -2.0)
    raw = dp_first_move_values(planner, 4, unvisited, cost)
    assert raw[7] > raw[5]  # the rounding this test is about
    assert raw[7] - raw[5] < 1e-12
    assert planner.next_cell(4, unvisited, cost) == 5
    assert planner.plan(4, unvisited, cost) == [5, 7, 5, 7]
    assert DPPlanner((3, 3), 3, -2.0).next_cell(4, unvisited, cost) == 7
    assert TIE_RTOL == 1e-9


def test_dp_plan_may_revisit_cells_as_the_spec_writes_it():
    """The model's DP does not remember the plan's own cells: it bounces between cheap ones."""
    planner = DPPlanner((1, 4), 4, -1.0)
    unvisited = np.array([False, True, True, True])
    cost = np.array([0.0, -1.0, -1.0, -20.0])
    assert planner.plan(0, unvisited, cost) == [1, 2, 1, 2]
    values = planner.values(unvisited, cost)
    assert values[4, 0] == pytest.approx(4 * -2.0)


def test_dp_plan_ends_early_when_no_cell_is_left():
    """With one unvisited cell the plan is that cell; with none, next_cell is None."""
    planner = DPPlanner((2, 2), 5, -2.0)
    cost = np.full(4, -3.0)
    only = np.array([False, False, True, False])
    assert planner.next_cell(0, only, cost) == 2
    assert planner.plan(0, only, cost) == [2]
    assert planner.values(only, cost)[5, 0] == pytest.approx(-2.0 * math.sqrt(1.0) - 3.0)
    none = np.zeros(4, bool)
    assert planner.next_cell(0, none, cost) is None
    assert planner.plan(0, none, cost) == []
    assert (planner.values(none, cost) == 0.0).all()
    itself = np.array([True, False, False, False])  # only the current cell is "unvisited"
    assert planner.next_cell(0, itself, cost) is None
    assert planner.plan(0, itself, cost) == []


def test_dp_values_recursion():
    """V_0 = 0 and V_1(i) = max over admissible j of c_ij + l_j."""
    shape = (2, 3)
    _, unvisited, cost = random_case(3, shape)
    unvisited[:] = True
    planner = DPPlanner(shape, 3, -2.0)
    values = planner.values(unvisited, cost)
    assert values.shape == (4, 6)
    assert (values[0] == 0.0).all()
    gain = -2.0 * region_distances(shape) + cost[None, :]
    np.fill_diagonal(gain, -np.inf)
    assert np.allclose(values[1], gain.max(axis=1))
    assert np.allclose(values[2], (gain + values[1][None, :]).max(axis=1))


@pytest.mark.parametrize("planner_name", ["dp", "greedy", "lawnmower"])
def test_receding_horizon_walk_visits_every_cell_once(planner_name):
    """Moving until None from the top-left visits each other cell exactly once."""
    shape = (4, 5)
    planner = make_planner(planner_name, shape, 6, -2.0)
    _, _, cost = random_case(17, shape)
    unvisited = np.ones(20, bool)
    current, visited = 0, [0]
    unvisited[0] = False
    while (nxt := planner.next_cell(current, unvisited, cost)) is not None:
        assert unvisited[nxt]
        unvisited[nxt] = False
        visited.append(nxt)
        current = nxt
    assert sorted(visited) == list(range(20))


@settings(deadline=None)
@given(
    shape=st.sampled_from([*SMALL_SHAPES, (4, 5)]),
    seed=st.integers(0, 2**32 - 1),
    kappa=st.floats(-5.0, 0.0),
)
def test_greedy_is_dp_with_horizon_one(shape, seed, kappa):
    """GreedyPlanner equals DPPlanner(h = 1) and maximises c_ij + l_j directly."""
    current, unvisited, cost = random_case(seed, shape)
    greedy = GreedyPlanner(shape, kappa)
    dp1 = DPPlanner(shape, 1, kappa)
    assert greedy.horizon == 1
    choice = greedy.next_cell(current, unvisited, cost)
    assert choice == dp1.next_cell(current, unvisited, cost)
    assert greedy.plan(current, unvisited, cost) == dp1.plan(current, unvisited, cost)
    gain = kappa * region_distances(shape)[current] + cost
    admissible = unvisited.copy()
    admissible[current] = False
    if not admissible.any():
        assert choice is None
    else:
        assert choice == int(np.argmax(np.where(admissible, gain, -np.inf)))
        assert greedy.plan(current, unvisited, cost) == [choice]


def test_lawnmower_sweep_order():
    """Row 0 left to right, row 1 right to left, and so on."""
    planner = LawnmowerPlanner((3, 4))
    assert list(planner.order) == [0, 1, 2, 3, 7, 6, 5, 4, 8, 9, 10, 11]
    everything = np.ones(12, bool)
    cost = np.zeros(12)
    assert planner.plan(0, everything, cost) == [1, 2, 3, 7, 6, 5, 4, 8, 9, 10, 11]
    assert planner.next_cell(3, everything, cost) == 0  # the first unvisited, not the nearest
    assert LawnmowerPlanner((1, 1)).next_cell(0, np.ones(1, bool), np.zeros(1)) is None


@settings(deadline=None)
@given(shape=st.sampled_from([*SMALL_SHAPES, (4, 5)]), seed=st.integers(0, 2**32 - 1))
def test_lawnmower_ignores_costs_and_takes_the_first_unvisited(shape, seed):
    """The next cell is the first unvisited cell (not current) in the sweep order."""
    current, unvisited, cost = random_case(seed, shape)
    planner = LawnmowerPlanner(shape)
    remaining = [c for c in planner.order if unvisited[c] and c != current]
    assert planner.plan(current, unvisited, cost) == remaining
    assert planner.next_cell(current, unvisited, cost) == (remaining[0] if remaining else None)
    assert planner.next_cell(current, unvisited, -cost) == planner.next_cell(
        current, unvisited, cost
    )


def tradeoff_map():
    """A 20 x 20 local-cost map: moderately cheap cells nearby, a cheaper cluster far away."""
    cost = np.full((20, 20), -10.0)
    cost[1:4, 1:4] = -4.0  # near the start (0, 0)
    cost[16:19, 16:19] = -1.0  # far away, cheaper
    cost[16, 16] = -0.5  # the cheapest cell, index 336
    near = {r * 20 + c for r in range(1, 4) for c in range(1, 4)}
    return cost.ravel(), near


@pytest.mark.parametrize("horizon", [1, 5, 10])
def test_dp_trades_local_cost_against_distance(horizon):
    """With kappa = -2 the robot first sweeps the nearby cheap cells, one step apart."""
    cost, near = tradeoff_map()
    planner = DPPlanner((20, 20), horizon, -2.0)
    dist = region_distances((20, 20))
    unvisited = np.ones(400, bool)
    unvisited[0] = False
    current, walk = 0, []
    for _ in range(8):
        current = planner.next_cell(current, unvisited, cost)
        unvisited[current] = False
        walk.append(current)
    assert set(walk) <= near
    steps = [dist[i, j] for i, j in zip([0, *walk[:-1]], walk, strict=True)]
    assert max(steps) <= math.sqrt(2.0) + 1e-12


@pytest.mark.parametrize("horizon", [1, 9, 10, 50])
def test_dp_without_travel_cost_goes_straight_to_the_cheapest_cell(horizon):
    """With kappa = 0 distance is free: the first move is the cheapest cell, far away."""
    cost, _ = tradeoff_map()
    unvisited = np.ones(400, bool)
    unvisited[0] = False
    assert DPPlanner((20, 20), horizon, 0.0).next_cell(0, unvisited, cost) == 336


def test_make_planner():
    """make_planner builds each planner kind with its parameters."""
    assert PLANNER_NAMES == ("dp", "greedy", "lawnmower")
    dp = make_planner("dp", (3, 4), 7, -1.5)
    assert isinstance(dp, DPPlanner)
    assert (dp.horizon, dp.kappa, dp.region_shape, dp.n_cells) == (7, -1.5, (3, 4), 12)
    greedy = make_planner("greedy", [3, 4], 7, -1.5)
    assert isinstance(greedy, GreedyPlanner)
    assert greedy.horizon == 1
    assert greedy.kappa == -1.5
    lawn = make_planner("lawnmower", (3, 4), 7, -1.5)
    assert isinstance(lawn, LawnmowerPlanner)
    assert all(isinstance(p, Planner) for p in (dp, greedy, lawn))
    assert isinstance(make_planner("dp", (2, 2), np.int64(2), np.float64(-1.0)), DPPlanner)


@pytest.mark.parametrize(
    ("args", "name"),
    [
        (("astar", (3, 3), 2, -2.0), "name"),
        (("DP", (3, 3), 2, -2.0), "name"),
        ((None, (3, 3), 2, -2.0), "name"),
        (("dp", (0, 3), 2, -2.0), "region_shape"),
        (("dp", (3,), 2, -2.0), "region_shape"),
        (("dp", (3, 2.5), 2, -2.0), "region_shape"),
        (("dp", 9, 2, -2.0), "region_shape"),
        (("dp", (3, 3), 0, -2.0), "horizon"),
        (("dp", (3, 3), -1, -2.0), "horizon"),
        (("dp", (3, 3), 2.0, -2.0), "horizon"),
        (("dp", (3, 3), True, -2.0), "horizon"),
        (("dp", (3, 3), 2, 0.5), "kappa"),
        (("dp", (3, 3), 2, np.nan), "kappa"),
        (("dp", (3, 3), 2, -np.inf), "kappa"),
        (("dp", (3, 3), 2, "-2"), "kappa"),
        (("lawnmower", (3, 3), 0, -2.0), "horizon"),
        (("greedy", (3, 3), 2, 1.0), "kappa"),
    ],
)
def test_make_planner_validation(args, name):
    """Invalid configurations raise ValueError naming the argument."""
    with pytest.raises(ValueError, match=name):
        make_planner(*args)


@pytest.mark.parametrize(
    ("factory", "name"),
    [
        (lambda: DPPlanner((3, 3), 0, -1.0), "horizon"),
        (lambda: DPPlanner((3, 3), 2, 1e-9), "kappa"),
        (lambda: DPPlanner((-1, 3), 2, -1.0), "region_shape"),
        (lambda: GreedyPlanner((3, 3), 3.0), "kappa"),
        (lambda: LawnmowerPlanner((3, 0)), "region_shape"),
        (lambda: region_distances((2, 0)), "region_shape"),
        (lambda: region_distances("23"), "region_shape"),
    ],
)
def test_constructor_validation(factory, name):
    """Constructors and region_distances refuse bad parameters by name."""
    with pytest.raises(ValueError, match=name):
        factory()


@pytest.mark.parametrize("planner_name", PLANNER_NAMES)
@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"current": -1}, "current"),
        ({"current": 6}, "current"),
        ({"current": 1.0}, "current"),
        ({"unvisited": np.ones(5, bool)}, "unvisited"),
        ({"unvisited": np.ones((2, 3), bool)}, "unvisited"),
        ({"unvisited": np.full(6, 0.5)}, "unvisited"),
        ({"local_cost": np.zeros(7)}, "local_cost"),
        ({"local_cost": np.array([0, 0, np.nan, 0, 0, 0])}, "local_cost"),
        ({"local_cost": np.array([0, 0, 0, -np.inf, 0, 0])}, "local_cost"),
        ({"local_cost": None}, "local_cost"),
        ({"local_cost": ["a"] * 6}, "local_cost"),
    ],
)
def test_call_validation(planner_name, kwargs, name):
    """next_cell and plan refuse bad arguments by name, for every planner."""
    planner = make_planner(planner_name, (2, 3), 3, -1.0)
    args = {"current": 0, "unvisited": np.ones(6, bool), "local_cost": np.zeros(6)} | kwargs
    with pytest.raises(ValueError, match=name):
        planner.next_cell(**args)
    with pytest.raises(ValueError, match=name):
        planner.plan(**args)


def test_integer_unvisited_flags_are_accepted():
    """0/1 integer flags mean the same as bools."""
    planner = DPPlanner((2, 3), 2, -1.0)
    cost = np.linspace(-5.0, 0.0, 6)
    flags = np.array([0, 1, 1, 0, 1, 0])
    assert planner.next_cell(0, flags, cost) == planner.next_cell(0, flags.astype(bool), cost)


def test_planners_do_not_modify_their_inputs():
    """next_cell and plan leave the caller's arrays untouched."""
    current, unvisited, cost = random_case(5, (3, 3))
    before = (unvisited.copy(), cost.copy())
    for name in PLANNER_NAMES:
        planner = make_planner(name, (3, 3), 3, -2.0)
        planner.next_cell(current, unvisited, cost)
        planner.plan(current, unvisited, cost)
    assert np.array_equal(unvisited, before[0])
    assert np.array_equal(cost, before[1])


def test_restricted_dp_equals_the_full_reference():
    """next_cell/plan (DP on A only) equal the read-out of the full-matrix reference values."""
    from regret_search_env.planning import DPPlanner

    rng = np.random.default_rng(2024)
    for _ in range(150):
        shape = (int(rng.integers(1, 7)), int(rng.integers(1, 7)))
        n = shape[0] * shape[1]
        planner = DPPlanner(shape, int(rng.integers(1, 8)), -float(rng.uniform(0, 3)))
        mask = rng.random(n) < rng.uniform(0.1, 1.0)
        cost = -rng.uniform(0, 30, n)
        if rng.random() < 0.2:
            cost = np.round(cost)  # exact ties
        cur = int(rng.integers(n))
        values = planner.values(mask, cost)  # full (H W x H W) reference
        gain = np.where(mask, planner.transition_cost[cur] + cost, -np.inf)
        gain[cur] = -np.inf
        row = gain + values[planner.horizon - 1]
        best = float(np.max(row))
        expect = (
            None
            if best == -np.inf
            else int(np.flatnonzero(row >= best - 1e-9 * max(1.0, abs(best)))[0])
        )
        assert planner.next_cell(cur, mask, cost) == expect
