"""What a bench records of an episode beyond its metrics (the claims of docs/model.md section 9)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from regret_search_env.planning import RegionDistances

__all__ = ["episode_extras", "path_extras"]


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
    """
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
