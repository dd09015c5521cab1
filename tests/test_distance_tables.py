"""Distances by cell offset instead of an ``(H W)^2`` matrix: same floats, same choices.

The planners and the environment read the ``(H, W)`` :func:`distance_table` (``O(H W)``
memory) instead of the full distance matrix, its cost matrix and two ``(H W)^2`` scan tables
(70 x 70 cells would take 2 GiB). These tests check that every float they read is the one
the full matrix holds (``==``, not approximately), that the kernel scans the cells in the
same order, and that receding-horizon walks make the very moves of a dense matrix-based
numpy DP, written here as an independent reference.
"""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

import regret_search_env.planning.dp as dp
import regret_search_env.planning.kernels as kernels
from regret_search_env.agents import make_team
from regret_search_env.planning import (
    HAVE_KERNEL,
    MATRIX_LIMIT_BYTES,
    TIE_RTOL,
    DPPlanner,
    RegionDistances,
    distance_table,
    region_distances,
)

SHAPES = [(1, 1), (1, 7), (6, 1), (2, 3), (5, 5), (7, 13), (13, 7), (20, 20)]


@pytest.mark.parametrize("shape", SHAPES)
def test_table_holds_the_floats_of_the_matrix(shape):
    """table[|dr|, |dc|] == matrix[i, j] bit for bit, for every pair of cells."""
    height, width = shape
    table = distance_table(shape)
    assert table.shape == shape
    matrix = region_distances(shape)
    rows, cols = np.divmod(np.arange(height * width), width)
    looked_up = table[np.abs(rows[:, None] - rows[None, :]), np.abs(cols[:, None] - cols[None, :])]
    assert (looked_up == matrix).all()
    view = RegionDistances(shape)
    assert view.shape == matrix.shape
    assert (view[np.arange(height * width)[:, None], np.arange(height * width)] == matrix).all()
    mask = np.arange(height * width) % 3 == 0
    assert (view[height * width - 1, mask] == matrix[-1, mask]).all()
    assert view[-1, 0] == matrix[-1, 0]
    for i, j in [(0, height * width - 1), (height * width // 2, 0)]:
        assert view.distance(i, j) == matrix[i, j]


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("kappa", [0.0, -0.37, -2.0, -1e12])
def test_transition_costs_equal_kappa_times_the_matrix(shape, kappa):
    """DPPlanner's costs by offset are kappa * region_distances, with ==."""
    planner = DPPlanner(shape, 3, kappa)
    n = planner.n_cells
    full = kappa * region_distances(shape)
    assert (planner.transition_costs(np.arange(n), np.arange(n)) == full).all()
    assert (planner.transition_cost == full).all()
    assert (planner.distances == region_distances(shape)).all()


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("per_row", [True, False])
def test_kernel_scans_cells_in_the_order_of_the_matrix_rows(shape, per_row, monkeypatch):
    """Both layouts of the scan tables = a stable sort of each row of the matrix, same costs."""
    if not per_row:
        monkeypatch.setattr(kernels, "SCAN_TABLE_LIMIT_BYTES", 0)  # the shared offsets
    planner = DPPlanner(shape, 2, -1.5)
    delta, sorted_cost, cmax, real, pad, cbase = planner.scan_tables()
    matrix = region_distances(shape)
    cost = planner.transition_cost
    n = planner.n_cells
    assert cmax == float(np.abs(cost).max(initial=0.0))
    assert delta.size == (n if per_row else (2 * shape[0] - 1) * (2 * shape[1] - 1))
    for i in range(n):
        slots = pad[i] + delta
        assert slots.min() >= 0 and slots.max() < real.size  # never outside the padding
        scan = real[slots]
        inside = scan >= 0
        c = sorted_cost[cbase[i] : cbase[i] + delta.size]
        assert (np.diff(c) <= 0.0).all()  # the pruning needs falling costs
        assert scan[inside].tolist() == np.argsort(matrix[i], kind="stable").tolist()
        assert (c[inside] == cost[i, scan[inside]]).all()


@pytest.mark.skipif(not HAVE_KERNEL, reason="numba is not installed")
@pytest.mark.parametrize("seed", range(3))
def test_both_scan_layouts_make_the_same_moves_and_work(seed, monkeypatch):
    """Per-row tables and shared offsets: same moves, same work counters, on whole walks."""
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(2, 12)), int(rng.integers(2, 12)))
    n = shape[0] * shape[1]
    cost = -30.0 * rng.random((1, n))
    runs = []
    for limit in (kernels.SCAN_TABLE_LIMIT_BYTES, 0):
        monkeypatch.setattr(kernels, "SCAN_TABLE_LIMIT_BYTES", limit)
        planner = DPPlanner(shape, 6, -2.0)
        memo = planner.memo(1)
        cells = np.zeros(1, dtype=np.int64)
        visited = np.zeros((1, n), dtype=bool)
        visited[0, 0] = True
        path = []
        while (nxt := int(planner.next_cells(cells, visited, cost, [0], memo, move=True)[0])) >= 0:
            path.append(nxt)
        runs.append((path, memo.work()))
    assert runs[0] == runs[1]
    assert len(runs[0][0]) == n - 1


def test_region_distances_refuses_a_matrix_over_its_limit():
    """The full matrix is for small regions; a large one names the field and the size."""
    side = int((MATRIX_LIMIT_BYTES / 8) ** 0.25) + 1
    with pytest.raises(ValueError, match=r"region_shape = .* GiB.*distance_table"):
        region_distances((side, side))
    planner = DPPlanner((side, side), 2, -1.0)  # the planner itself needs no matrix
    with pytest.raises(ValueError, match="region_shape"):
        planner.transition_cost  # noqa: B018


def matrix_choice(dist, kappa, horizon, cur, mask, cost):
    """The numpy DP on the full ``(H W)^2`` cost matrix (a dense, independent reference)."""
    transition = kappa * dist
    idx = np.flatnonzero(mask)
    top = transition[cur, idx] + cost[idx]
    top[idx == cur] = -np.inf
    values = np.zeros((horizon, idx.size))
    if idx.size >= 2:
        sub = transition[np.ix_(idx, idx)] + cost[idx][None, :]
        np.fill_diagonal(sub, -np.inf)
        for k in range(1, horizon):
            values[k] = np.max(sub + values[k - 1][None, :], axis=1)
    if idx.size == 0:
        return None
    row = top + values[-1]
    best = float(np.max(row))
    if best == -np.inf:
        return None
    return int(idx[np.flatnonzero(row >= best - TIE_RTOL * max(1.0, abs(best)))[0]])


@pytest.mark.parametrize("seed", range(6))
def test_whole_walks_make_the_moves_of_the_matrix_dp(seed):
    """Receding-horizon walks over whole regions: kernel, reference and dense DP agree."""
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(2, 9)), int(rng.integers(2, 9)))
    n = shape[0] * shape[1]
    horizon = int(rng.integers(1, 12))
    kappa = float(rng.choice([0.0, -0.5, -2.0]))
    cost = -np.round(rng.uniform(0, 6, n)) if seed % 2 else -30.0 * rng.random(n)
    planner = DPPlanner(shape, horizon, kappa)
    dist = region_distances(shape)
    cells = np.array([int(rng.integers(n))])
    visited = np.zeros((1, n), dtype=bool)
    visited[0, cells[0]] = True
    memo = planner.memo(1)
    while True:
        cur, mask = int(cells[0]), ~visited[0]
        want = matrix_choice(dist, kappa, horizon, cur, mask, cost)
        assert planner.reference_next_cell(cur, mask, cost) == want
        if HAVE_KERNEL:
            assert planner.next_cell(cur, mask, cost) == want
        got = planner.next_cells(cells, visited, cost[None, :], [0], memo, move=True)
        assert (None if got[0] < 0 else int(got[0])) == want
        if want is None:
            break


def test_blocked_reference_equals_the_unblocked_one(monkeypatch):
    """The numpy DP in blocks of rows (bounded temporaries) gives the same floats."""
    rng = np.random.default_rng(5)
    cases = []
    for _ in range(30):
        shape = (int(rng.integers(1, 8)), int(rng.integers(1, 8)))
        n = shape[0] * shape[1]
        planner = DPPlanner(shape, int(rng.integers(1, 6)), -float(rng.uniform(0, 3)))
        mask = rng.random(n) < 0.7
        cost = -np.round(rng.uniform(0, 4, n))
        cur = int(rng.integers(n))
        cases.append((planner, cur, mask, cost))
    whole = [
        (p.values(m, c), p.reference_next_cell(k, m, c), p.plan(k, m, c)) for p, k, m, c in cases
    ]
    monkeypatch.setattr(dp, "_BLOCK_ELEMENTS", 7)  # a few rows per block
    for (p, k, m, c), (values, choice, path) in zip(cases, whole, strict=True):
        assert (p.values(m, c) == values).all()
        assert p.reference_next_cell(k, m, c) == choice
        assert p.plan(k, m, c) == path


@pytest.mark.skipif(not HAVE_KERNEL, reason="numba is not installed")
def test_a_200_by_200_region_plans_in_bounded_memory():
    """One robot on 40,000 cells: its planner and environment fit in tens of MiB."""
    tracemalloc.start()
    try:
        env, agent = make_team(
            "regret",
            "high_accuracy_low_cost",
            n_robots=1,
            region_shape=(200, 200),
            n_objects=4000,
            horizon=3,
            max_steps=5,
        )
        obs, _ = env.reset(seed=0)
        while env.agents:
            obs, *_ = env.step(agent.act(obs))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert env.step_count == 5
    # The matrix alone would take 12 GiB (and the kernel's scan tables 19 GiB more).
    assert peak < 200 * 2**20
