"""The bench's path measures: the same floats as the plain reading of their definition."""

from __future__ import annotations

import numpy as np
import pytest

from regret_search_env.experiments import extras
from regret_search_env.planning import RegionDistances


def reference_path_extras(cells, dist, local_cost):
    """The definition read step by step: a fresh distance row and mean at every move."""
    table, width = dist.table, dist.width
    rows, cols = np.divmod(np.asarray(cells, dtype=np.int64), width)
    moves = table[np.abs(np.diff(rows)), np.abs(np.diff(cols))]
    all_rows, all_cols = np.divmod(np.arange(local_cost.shape[0]), width)
    unvisited = np.ones(local_cost.shape[0], dtype=bool)
    alternatives = []
    for a, row, col in zip(cells[:-1], rows.tolist(), cols.tolist(), strict=False):
        unvisited[a] = False
        if unvisited.any():
            to_all = table[np.abs(row - all_rows), np.abs(col - all_cols)]
            alternatives.append(float(to_all[unvisited].mean()))
    cost = local_cost[cells]
    half = len(cells) // 2
    return {
        "path_step_distance": float(np.mean(moves)) if moves.size else 0.0,
        "path_random_distance": float(np.mean(alternatives)) if alternatives else 0.0,
        "path_early_cost_gain": float(cost[:half].mean() - cost[half:].mean()) if half else 0.0,
    }


@pytest.mark.parametrize("shape", [(20, 20), (7, 13), (1, 1), (1, 5), (40, 30)])
@pytest.mark.parametrize("block", [None, 3])
def test_path_extras_are_the_definitions_floats(shape, block, monkeypatch):
    """Bit for bit, on paths with and without revisits, the matrix kept or read in blocks."""
    dist = RegionDistances(shape)
    n = shape[0] * shape[1]
    if block is not None:  # blocks of a few rows: every path crosses block boundaries
        monkeypatch.setattr(extras, "ROW_BLOCK_VALUES", block * n)
    rng = np.random.default_rng(n)
    for trial in range(12):
        k = int(rng.integers(1, 2 * n + 2))
        if trial % 2:  # revisits
            cells = rng.integers(0, n, size=k).tolist()
        else:
            cells = rng.permutation(n).tolist()[:k]
        local_cost = rng.random(n)
        got = extras.path_extras(cells, dist, local_cost)
        assert got == reference_path_extras(cells, dist, local_cost), (shape, trial)
