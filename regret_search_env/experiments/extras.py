"""What a bench records of an episode beyond its metrics (the claims of docs/model.md section 9)."""

from __future__ import annotations

import functools
from collections.abc import Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from regret_search_env.planning import RegionDistances

__all__ = ["ROW_BLOCK_VALUES", "episode_extras", "path_extras"]

#: The most distances :func:`path_extras` holds at once (a block of rows, 2 MiB).
ROW_BLOCK_VALUES = 1 << 18


def episode_extras(env: Any) -> dict[str, float]:
    """Measures of an episode beyond ``metrics()`` that the claims of docs/model.md section 9 use.

    * ``overtakes``: waiting robots placed behind a newcomer, summed over steps (the line is
      dynamic when this is positive);
    * for one-robot scenarios, the path measures of the ``path_planning`` claim:
      ``path_step_distance`` (mean length of a move), ``path_random_distance`` (mean
      distance from the robot to the unvisited cells it could have gone to instead) and
      ``path_early_cost_gain`` (expected local cost of the first half of the visited cells
      minus that of the second half: positive when cheap cells come first).
    """
    overtakes = sum(len(ev.overtaken) for ev in env.history)
    if env.config.n_robots != 1:
        return {"overtakes": float(overtakes)}
    return {
        "overtakes": float(overtakes),
        **path_extras(env.path_cells(0), env.distances(), env.local_costs(0)),
    }


def path_extras(
    cells: list[int], dist: RegionDistances, local_cost: NDArray[np.float64]
) -> dict[str, float]:
    """The path measures of :func:`episode_extras` for one robot's visited ``cells``.

    Distances are read from the region's table by cell offset (the floats of ``dist[a, b]``),
    and each mean is numpy's over the same values in the same order as the matrix gives them.
    The distances from a visited cell are a row of the region's matrix (kept between calls
    when it holds at most :data:`ROW_BLOCK_VALUES` values, else read a block of steps at a
    time); each step's mean is taken over the row's unvisited cells as ``mean`` takes it
    (numpy's pairwise sum of the same array, divided by the count).
    """
    table, width = dist.table, dist.width
    rows, cols = np.divmod(np.asarray(cells, dtype=np.int64), width)
    moves = table[np.abs(np.diff(rows)), np.abs(np.diff(cols))]
    n_cells = local_cost.shape[0]
    unvisited = np.ones(n_cells, dtype=bool)
    left = n_cells  # unvisited cells
    alternatives = []
    for a, row in zip(cells[:-1], _distance_rows(dist, n_cells, rows, cols), strict=False):
        if unvisited[a]:
            unvisited[a] = False
            left -= 1
        if left:  # the mean as numpy's: the pairwise sum, divided by the count
            alternatives.append(float(np.add.reduce(row[unvisited])) / left)
    cost = local_cost[cells]
    half = len(cells) // 2
    return {
        "path_step_distance": float(np.mean(moves)) if moves.size else 0.0,
        "path_random_distance": float(np.mean(alternatives)) if alternatives else 0.0,
        "path_early_cost_gain": float(cost[:half].mean() - cost[half:].mean()) if half else 0.0,
    }


def _distance_rows(
    dist: RegionDistances, n_cells: int, rows: NDArray[np.int64], cols: NDArray[np.int64]
) -> Iterator[NDArray[np.float64]]:
    """The distances from each cell ``(rows[i], cols[i])`` to every cell, in cell order."""
    if n_cells * n_cells <= ROW_BLOCK_VALUES:
        table = dist.table
        matrix = _distance_matrix(
            table.tobytes(), table.dtype.str, table.shape, dist.width, n_cells
        )
        for i in (rows * dist.width + cols).tolist():
            yield matrix[i]
        return
    all_rows, all_cols = np.divmod(np.arange(n_cells), dist.width)
    block = max(1, ROW_BLOCK_VALUES // n_cells)
    for start in range(0, rows.size, block):
        stop = start + block
        yield from dist.table[
            np.abs(rows[start:stop, None] - all_rows), np.abs(cols[start:stop, None] - all_cols)
        ]


@functools.lru_cache(maxsize=8)
def _distance_matrix(
    table: bytes, dtype: str, shape: tuple[int, ...], width: int, n_cells: int
) -> NDArray[np.float64]:
    """The ``n_cells x n_cells`` matrix of a distance table (its bytes, dtype and shape)."""
    values = np.frombuffer(table, dtype=np.dtype(dtype)).reshape(shape)
    cell_rows, cell_cols = np.divmod(np.arange(n_cells), width)
    matrix = values[
        np.abs(cell_rows[:, None] - cell_rows[None, :]),
        np.abs(cell_cols[:, None] - cell_cols[None, :]),
    ]
    matrix.setflags(write=False)
    return matrix
