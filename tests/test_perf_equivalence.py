"""The compiled pieces of the step against their numpy references: same decisions, bit for bit.

* the compiled DP kernel (:meth:`DPPlanner.next_cell`, :meth:`DPPlanner.next_cells` with
  and without reused tables) against the plain numpy DP (:meth:`DPPlanner.values`,
  :meth:`DPPlanner.reference_next_cell`) on many random regions, ties included;
* the compiled ``paper``/``fifo`` ordering of the environment
  (:func:`~regret_search_env.station.line_kernel`) against
  :func:`~regret_search_env.station.order_from_matrix`;
* the team cost's summation order against numpy's.

The whole step is pinned by the golden trajectory digests of tests/test_golden.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from regret_search_env.agents import make_team
from regret_search_env.core.metrics import numpy_sum
from regret_search_env.decision import ExpectedValueModel, RegretModel
from regret_search_env.decision.presets import PRESETS
from regret_search_env.planning import (
    HAVE_KERNEL,
    TIE_RTOL,
    DPPlanner,
    GreedyPlanner,
)
from regret_search_env.station import line_kernel, order_from_matrix, orderings
from regret_search_env.station.api import line_order

pytestmark = pytest.mark.skipif(not HAVE_KERNEL, reason="numba is not installed")


# -- the DP kernel ---------------------------------------------------------------------------
def values_choice(planner: DPPlanner, current: int, unvisited, cost) -> int | None:
    """The move of the full-matrix numpy DP: tolerant arg-max of c_ij + l_j + V_(h-1)(j)."""
    values = planner.values(unvisited, cost)
    row = planner.transition_cost[current] + cost + values[planner.horizon - 1]
    admissible = np.asarray(unvisited, dtype=bool).copy()
    admissible[current] = False
    row = np.where(admissible, row, -np.inf)
    best = row.max()
    if best == -np.inf:
        return None
    return int(np.flatnonzero(row >= best - TIE_RTOL * max(1.0, abs(best)))[0])


def random_region(rng: np.random.Generator):
    """A random region, planner and state; a third of the costs are tie-prone."""
    shape = (int(rng.integers(1, 9)), int(rng.integers(1, 9)))
    n = shape[0] * shape[1]
    planner = DPPlanner(shape, int(rng.integers(1, 9)), float(rng.choice([0.0, -0.5, -2.0, -7.0])))
    current = int(rng.integers(n))
    unvisited = rng.random(n) < rng.uniform(0.05, 1.0)
    kind = rng.integers(3)
    if kind == 0:  # integer costs: exact ties everywhere
        cost = -rng.integers(0, 3, n).astype(float)
    elif kind == 1:  # the paper scenarios: nearly constant costs
        q = rng.uniform(0.0, 0.2, n)
        cost = (1.0 - (0.7 * (1.0 - q) + 0.7 * q)) * -30.0
    else:
        cost = -30.0 * rng.random(n)
    return planner, current, unvisited, cost


@pytest.mark.parametrize("seed", range(4))
def test_kernel_makes_the_moves_of_the_numpy_dp(seed):
    """next_cell (compiled) = the full-matrix values() DP = the restricted numpy DP."""
    rng = np.random.default_rng(seed)
    for _ in range(400):
        planner, current, unvisited, cost = random_region(rng)
        want = values_choice(planner, current, unvisited, cost)
        assert planner.reference_next_cell(current, unvisited, cost) == want
        assert planner.next_cell(current, unvisited, cost) == want


def test_kernel_on_the_path_planning_region():
    """20 x 20 cells, h = 50: the kernel's pruning on the largest shipped problem."""
    rng = np.random.default_rng(7)
    planner = DPPlanner((20, 20), 50, -2.0)
    for _ in range(6):
        unvisited = rng.random(400) < rng.uniform(0.1, 1.0)
        cost = (1.0 - (0.7 * (1.0 - (q := rng.uniform(0, 0.2, 400))) + 0.9 * q)) * -30.0
        current = int(rng.integers(400))
        want = planner.reference_next_cell(current, unvisited, cost)
        assert planner.next_cell(current, unvisited, cost) == want


def test_kernel_ties_go_to_the_lowest_index():
    """Exact and rounding-level ties: the kernel follows TIE_RTOL and the lowest index."""
    planner = DPPlanner((1, 3), 1, -2.0)
    assert planner.next_cell(1, np.array([True, False, True]), np.array([-5.0, 0.0, -5.0])) == 0
    unvisited = np.zeros(9, bool)
    unvisited[[5, 7]] = True
    cost = np.zeros(9)
    cost[5], cost[7] = -6.73, -3.43
    assert DPPlanner((3, 3), 4, -2.0).next_cell(4, unvisited, cost) == 5
    assert DPPlanner((3, 3), 3, -2.0).next_cell(4, unvisited, cost) == 7
    flat = np.full(16, -9.0)
    assert DPPlanner((4, 4), 6, 0.0).next_cell(0, np.ones(16, bool), flat) == 1
    greedy = GreedyPlanner((4, 4), -1.0)
    assert greedy.next_cell(5, np.ones(16, bool), flat) == 1  # 1, 4, 6, 9 tie: lowest


@pytest.mark.parametrize("seed", range(3))
def test_reused_tables_make_the_moves_of_the_numpy_dp(seed):
    """next_cells with a memo along random walks (several robots, extra removals)."""
    rng = np.random.default_rng(100 + seed)
    for _ in range(40):
        planner, _, _, _ = random_region(rng)
        n = planner.n_cells
        robots = int(rng.integers(1, 5))
        visited = rng.random((robots, n)) < 0.2
        cells = rng.integers(0, n, robots)
        visited[np.arange(robots), cells] = True
        cost = np.full((robots, n), -9.0)  # ties everywhere
        if rng.random() < 0.7:
            cost = -30.0 * rng.random((robots, n))
        memo = planner.memo(robots)
        active = list(range(robots))
        while active:
            chosen = [r for r in active if rng.random() < 0.7]
            fresh = planner.next_cells(cells.copy(), visited, cost, chosen)  # no memo
            out = planner.next_cells(cells, visited, cost, chosen, memo)
            assert np.array_equal(out, fresh)
            for q, r in enumerate(chosen):
                want = planner.reference_next_cell(int(cells[r]), ~visited[r], cost[r])
                assert (None if out[q] < 0 else int(out[q])) == want
                if out[q] < 0:
                    active.remove(r)
                    continue
                cells[r] = out[q]
                visited[r, out[q]] = True
                if rng.random() < 0.1:  # some other cell leaves A too
                    visited[r, rng.integers(n)] = True
        assert memo.work()["calls"] > 0


@pytest.mark.parametrize(("shape", "dtype"), [((1, 127), np.int8), ((8, 16), np.int16)])
def test_reused_tables_either_side_of_the_one_byte_links(shape, dtype):
    """Links of one byte up to 127 cells, two from 128: the memo's walks agree either way."""
    rng = np.random.default_rng(sum(shape))
    planner = DPPlanner(shape, 6, -2.0)
    n = planner.n_cells
    memo = planner.memo(3)
    assert memo.links.dtype == dtype
    visited = rng.random((3, n)) < 0.3
    cells = rng.integers(0, n, 3)
    visited[np.arange(3), cells] = True
    cost = -30.0 * rng.random((3, n))
    cost[:, : n // 2] = -9.0  # ties in half the region
    steps = 0
    while True:
        out = planner.next_cells(cells, visited, cost, [0, 1, 2], memo)
        for r in range(3):
            if out[r] >= 0:
                want = planner.reference_next_cell(int(cells[r]), ~visited[r], cost[r])
                assert int(out[r]) == want
                cells[r] = out[r]
                visited[r, out[r]] = True
        steps += 1
        if (out < 0).all() or steps == 60:
            break
    assert memo.work()["calls"] == 3 * steps


def test_next_cells_moves_and_counts():
    """move=True updates cells and visited; the counters count the dense and done work."""
    planner = DPPlanner((5, 5), 4, -2.0)
    visited = np.zeros((2, 25), bool)
    visited[:, 0] = True
    cells = np.zeros(2, dtype=np.int64)
    cost = np.full((2, 25), -9.0)
    memo = planner.memo(2)
    out = planner.next_cells(cells, visited, cost, [0, 1], memo, move=True)
    assert out.tolist() == [1, 1] and cells.tolist() == [1, 1] and visited[:, 1].all()
    work = memo.work()
    assert work["calls"] == 2 and work["dense_ops"] == 2 * 3 * 24 * 24
    assert 0 < work["ops"] < work["dense_ops"]
    memo.clear()
    assert not memo.valid.any() and memo.safe is None


def test_kernel_is_not_used_near_overflow():
    """Costs near the float64 range go to the numpy reference (same answer)."""
    planner = DPPlanner((3, 3), 3, -2.0)
    cost = np.full(9, -1e300)
    cost[4] = -1e299
    unvisited = np.ones(9, bool)
    assert not planner.kernel_applies(cost)
    assert planner.next_cell(0, unvisited, cost) == planner.reference_next_cell(0, unvisited, cost)


# -- the station -----------------------------------------------------------------------------
def line_matrix(kind, w_or_p, qx, qy):
    """The two rules written out here, independently of decision.combine_terms."""
    if kind == 0:
        w = w_or_p[:, None]
        return w * qx[None, :] + (1.0 - w) * qy[None, :]
    return qx[None, :] - (1.0 - w_or_p[:, None]) * qy[None, :]


@pytest.mark.parametrize("method", ["paper", "fifo"])
def test_line_kernel_orders_as_order_from_matrix(method):
    """The compiled ordering equals the numpy one, on full and on cut-off matrices."""
    rng = np.random.default_rng(3)
    models = [RegretModel.preset(name) for name in PRESETS]
    for trial in range(1500):
        m = int(rng.integers(1, 14))
        slope = float(rng.choice([-1.5, -10.0, -0.5, -3.0]))
        c_w = -30.0
        costs = slope * np.arange(1, m + 1)
        p = rng.choice([rng.random(), 0.5, 0.9], m) if trial % 3 == 0 else rng.random(m)
        p = np.where(rng.random(m) < 0.1, rng.choice([0.0, 1.0], m), p)
        if trial % 2:
            model = models[trial % len(models)]
            kind, weights = 0, model.weight_unchecked(p)
            qx, qy = model.regrets_unchecked(costs, np.float64(c_w), np.float64(30.0))
        else:
            kind, weights, qx, qy = 1, p, costs, np.full(m, c_w)
        e = line_matrix(kind, weights, qx, qy)
        if kind == 1:
            e_ref = ExpectedValueModel()._net_advantage(
                p[:, None], costs[None, :], np.float64(c_w), np.float64(30.0)
            )
        else:
            e_ref = model._net_advantage(
                p[:, None], costs[None, :], np.float64(c_w), np.float64(30.0)
            )
        assert np.array_equal(e, e_ref)
        reference = orderings.order_paper(e_ref, p) if method == "paper" else None
        reference = orderings.order_fifo(e_ref) if reference is None else reference
        want = line_order(e_ref, m, reference, method)  # the numpy reference
        assert order_from_matrix(e_ref, p, method) == want  # the compiled matrix path
        cand = np.arange(m, dtype=np.int64)
        out = np.zeros(m, dtype=np.int64)
        for monotone in (False, True):
            size = line_kernel(
                kind, 0 if method == "paper" else 1, cand, np.zeros(m, dtype=np.int64),
                weights[:, None], p[:, None], qx, qy, monotone, out,
            )  # fmt: skip
            assert out[:size].tolist() == want.line.tolist()
            assert out[size:m].tolist() == want.rejected.tolist()
        # The environment may hand order_from_matrix only the columns anyone is willing at.
        width = max(int((e_ref > 0).sum(axis=1).max()), 1)
        cut = order_from_matrix(e_ref[:, :width], p, method)
        assert cut.line.tolist() == want.line.tolist()
        cut_reference = orderings.order_paper(e_ref[:, :width], p)
        if method == "fifo":
            cut_reference = orderings.order_fifo(e_ref[:, :width])
        assert cut_reference == want.line.tolist()


def test_numpy_sum_order():
    """The team cost adds rewards in numpy's pairwise order."""
    rng = np.random.default_rng(5)
    for n in [*range(1, 40), 127, 128, 129, 300, 1000]:
        for _ in range(20):
            x = rng.normal(size=n) * 10.0 ** rng.uniform(-3, 3, size=n)
            assert numpy_sum(x.tolist()) == float(x.sum())
    assert numpy_sum([]) == 0.0


# -- the environment ------------------------------------------------------------------------
def test_action_masks_are_fresh_writable_int8():
    """The step hands out int8 masks a client may write without touching the next ones."""
    env, agent = make_team("regret")
    obs, _ = env.reset(seed=0)
    _, _, _, _, first = env.step(agent.act(obs))
    mask = first["robot_0"]["action_mask"]
    assert mask.dtype == np.int8 and mask.flags.writeable
    want = mask.copy()
    mask[:] = 7
    _, _, _, _, infos = env.step(agent.act(obs))
    assert not np.shares_memory(infos["robot_0"]["action_mask"], mask)
    assert infos["robot_0"]["action_mask"].tolist() in ([1, 0], [1, 1])
    assert first["robot_1"]["action_mask"].tolist() in ([1, 0], [1, 1]) and want[0] == 1


def test_compiled_tie_pass_equals_numpy():
    """The station's tie pass ("optimal", "sorted"), compiled and in numpy, on rounded
    matrices (many exact ties), every tolerance from none to coarse, any line."""
    from regret_search_env.station.kernels import canonical_ties_kernel
    from regret_search_env.station.orderings import canonical_ties
    from regret_search_env.station.ties import canonical_ties_reference

    if canonical_ties_kernel is None:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(11)
    changed = 0
    for trial in range(1500):
        n = int(rng.integers(1, 30))
        e = np.round(rng.normal(size=(n, n)), int(rng.integers(0, 3)))
        p = rng.random(n) if trial % 2 else rng.choice([0.2, 0.5, 0.7], n)
        m = int(rng.integers(0, n + 1))
        line = rng.permutation(n)[:m].astype(np.int64)
        tol = float(rng.choice([0.0, 1e-12, 0.05, 0.5]))
        want = canonical_ties_reference(e, p, line, tol)
        got = canonical_ties(e, p, line, tol)
        assert got.dtype == want.dtype == np.int64
        assert got.tolist() == want.tolist()
        changed += want.tolist() != line.tolist()
    assert changed > 300  # the draws do exercise swaps, takeovers and trims
    # A NaN key, float32 input: the numpy reference serves (and agrees with itself).
    e = np.round(rng.normal(size=(5, 5)), 0)
    line = np.arange(3, dtype=np.int64)
    p = np.array([0.5, np.nan, 0.5, 0.1, 0.1])
    assert (
        canonical_ties(e, p, line, 0.5).tolist()
        == canonical_ties_reference(e, p, line, 0.5).tolist()
    )
    e32 = e.astype(np.float32)
    assert (
        canonical_ties(e32, p, line, 0.5).tolist()
        == canonical_ties_reference(e32, p, line, 0.5).tolist()
    )
