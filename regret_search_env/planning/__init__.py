"""Path planners: which cell of its region a robot visits next (docs/model.md section 7).

Each robot plans within its own region of ``H x W`` cells over the set ``A`` of cells it has
not visited yet. Cells are indexed row-major, ``0 .. H*W - 1``; the centre of cell
``i = row * W + col`` is ``(row, col)`` and distances are Euclidean between centres
(:mod:`~regret_search_env.planning.distances`).

Every planner answers one question, :meth:`Planner.next_cell`: given the current cell, the
unvisited cells and the expected local cost ``l_j`` of each cell (the environment passes
``l_j = (1 - pbar_r(j)) c_w``, see :func:`regret_search_env.beliefs.detection_accuracy`),
which cell to move to. The environment asks again after every move (receding horizon).
:meth:`Planner.plan` returns the whole planned path, for plotting. All costs are
non-positive rewards: planners *maximise* the summed cost.

The modules:

* :mod:`~regret_search_env.planning.api`: the :class:`Planner` interface, the names, the
  horizon limit and the tie rule every planner shares;
* :mod:`~regret_search_env.planning.dp`: :class:`DPPlanner`, the model's dynamic programme
  with horizon ``h`` (its numpy reference and the calls into the kernel), and
  :class:`GreedyPlanner`, the same with ``h = 1`` (a baseline);
* :mod:`~regret_search_env.planning.kernels`: the compiled DP kernel (numba), its scan
  tables and the per-robot tables it reuses between moves (:class:`DPMemo`);
* :mod:`~regret_search_env.planning.distinct`: the look-ahead without revisits
  (``revisits=False``);
* :mod:`~regret_search_env.planning.sweep`: :class:`LawnmowerPlanner`, a boustrophedon
  sweep that ignores the costs (a baseline).

:func:`make_planner` builds one by name.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from regret_search_env._validation import (
    COST_LIMIT,
    check_choice,
    check_int,
    check_real,
    check_region_shape,
    fail,
)
from regret_search_env.planning.api import (
    MAX_HORIZON,
    PLANNER_NAMES,
    TIE_RTOL,
    Planner,
)
from regret_search_env.planning.distances import (
    MATRIX_LIMIT_BYTES,
    RegionDistances,
    distance_table,
    region_distances,
)
from regret_search_env.planning.distinct import DISTINCT_BYTES_PER_PAIR, check_distinct_memory
from regret_search_env.planning.dp import DPPlanner, GreedyPlanner
from regret_search_env.planning.kernels import (
    COUNTER_NAMES,
    HAVE_KERNEL,
    SCAN_TABLE_LIMIT_BYTES,
    DPMemo,
)
from regret_search_env.planning.sweep import LawnmowerPlanner

__all__ = [
    "COUNTER_NAMES",
    "DISTINCT_BYTES_PER_PAIR",
    "HAVE_KERNEL",
    "MATRIX_LIMIT_BYTES",
    "MAX_HORIZON",
    "PLANNER_NAMES",
    "SCAN_TABLE_LIMIT_BYTES",
    "TIE_RTOL",
    "DPMemo",
    "DPPlanner",
    "GreedyPlanner",
    "LawnmowerPlanner",
    "Planner",
    "RegionDistances",
    "check_distinct_memory",
    "distance_table",
    "make_planner",
    "region_distances",
]


def make_planner(
    name: str, region_shape: Sequence[int], horizon: int, kappa: float, revisits: bool = True
) -> Planner:
    """Build a planner by name.

    Every argument is validated, including those the chosen planner ignores (``horizon``
    for ``"greedy"`` and ``"lawnmower"``, ``kappa`` for ``"lawnmower"``), so an invalid
    configuration is refused whichever planner it selects.

    Args:
        name: One of :data:`PLANNER_NAMES`: ``"dp"``, ``"greedy"`` or ``"lawnmower"``.
        region_shape: ``(H, W)``, each ``>= 1``.
        horizon: Planning horizon, an integer in ``[1, MAX_HORIZON]`` (used by ``"dp"``).
        kappa: Transition cost per unit distance, in ``[-COST_LIMIT, 0]`` (used by ``"dp"`` and
            ``"greedy"``).
        revisits: Whether the DP's look-ahead may revisit planned cells (``"dp"`` only;
            :class:`DPPlanner`); ``True`` or ``False``.

    Returns:
        The planner.

    Raises:
        ValueError: If an argument is invalid (the message names it and its range).
    """
    check_choice("name", name, PLANNER_NAMES)
    shape = check_region_shape(region_shape)
    h = check_int("horizon", horizon, low=1, high=MAX_HORIZON)
    k = check_real("kappa", kappa, low=-COST_LIMIT, high=0.0)
    if not isinstance(revisits, (bool, np.bool_)):
        raise fail("revisits", revisits, "True or False")
    if name == "dp":
        return DPPlanner(shape, h, k, revisits=bool(revisits))
    if name == "greedy":
        return GreedyPlanner(shape, k)
    return LawnmowerPlanner(shape)
