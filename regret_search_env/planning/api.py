"""The planner interface and the choices every planner shares (docs/model.md section 7).

Every planner answers one question, :meth:`Planner.next_cell`: given the current cell, the
unvisited cells and the expected local cost ``l_j`` of each cell, which cell to move to.
:meth:`Planner.plan` returns the whole planned path, for plotting. Move values within
:data:`TIE_RTOL` of the best count as tied and go to the lowest index
(:func:`argmax_or_none`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from regret_search_env._validation import check_int, check_region_shape, fail

__all__ = ["MAX_HORIZON", "PLANNER_NAMES", "TIE_RTOL", "Planner", "argmax_or_none"]

#: Names accepted by :func:`~regret_search_env.planning.make_planner`.
PLANNER_NAMES: tuple[str, ...] = ("dp", "greedy", "lawnmower")

#: Longest DP horizon accepted. The look-ahead may revisit cells (see
#: :class:`~regret_search_env.planning.dp.DPPlanner`), so
#: a horizon beyond the region's cells is *not* equivalent to ``h = H W`` (measured: about
#: one choice in ten differs between ``h = H W`` and ``h = 4 H W + 7`` on small regions), and
#: the planner's time and tables grow linearly with ``h`` (``h = 1e9`` asked for terabytes).
#: The paper's horizons are 10 and 50 (docs/model.md section 7).
MAX_HORIZON = 1000

#: Relative tolerance under which two move values count as tied (see
#: :class:`~regret_search_env.planning.dp.DPPlanner`).
TIE_RTOL = 1e-9


class Planner(ABC):
    """Interface of a path planner for one region.

    Subclasses implement :meth:`next_cell` and :meth:`plan`. Both take the same three
    arguments and validate them the same way:

    * ``current``: the cell the robot stands on, an integer in ``[0, H*W)``. It is never
      returned as the next cell, even if ``unvisited[current]`` is True.
    * ``unvisited``: bool array of shape ``(H*W,)``, True for the cells of ``A``.
    * ``local_cost``: finite float array of shape ``(H*W,)``, the expected local cost
      ``l_j`` of each cell (entries outside ``A`` are ignored).

    Attributes:
        region_shape: ``(H, W)`` of the region planned over.
        n_cells: ``H * W``.
    """

    def __init__(self, region_shape: Sequence[int]) -> None:
        """Store and validate the region shape ``(H, W)``."""
        self.region_shape: tuple[int, int] = check_region_shape(region_shape)
        self.n_cells: int = self.region_shape[0] * self.region_shape[1]

    @abstractmethod
    def next_cell(self, current: int, unvisited: ArrayLike, local_cost: ArrayLike) -> int | None:
        """Return the cell to move to, or ``None`` when no unvisited cell is left."""

    @abstractmethod
    def plan(self, current: int, unvisited: ArrayLike, local_cost: ArrayLike) -> list[int]:
        """Return the planned path from ``current`` (excluded) to the horizon's end."""

    def _check_inputs(
        self, current: Any, unvisited: Any, local_cost: Any
    ) -> tuple[int, NDArray[np.bool_], NDArray[np.float64]]:
        """Validate the arguments of :meth:`next_cell` / :meth:`plan`."""
        n = self.n_cells
        cur = check_int("current", current, low=0, high=n - 1)
        mask = np.asarray(unvisited)
        if mask.shape != (n,):
            raise fail("unvisited.shape", mask.shape, f"({n},): one flag per cell")
        if mask.dtype != np.bool_:
            if np.issubdtype(mask.dtype, np.integer) and np.isin(mask, (0, 1)).all():
                mask = mask.astype(np.bool_)
            else:
                raise fail("unvisited", mask, "an array of bools (True = not visited yet)")
        if isinstance(local_cost, (str, bytes)) or local_cost is None:
            raise fail("local_cost", local_cost, "an array of finite real numbers")
        try:
            cost = np.asarray(local_cost, dtype=np.float64)
        except (TypeError, ValueError) as err:
            raise fail("local_cost", local_cost, "an array of finite real numbers") from err
        if cost.shape != (n,):
            raise fail("local_cost.shape", cost.shape, f"({n},): one cost per cell")
        if not np.isfinite(cost).all():
            bad = int(np.flatnonzero(~np.isfinite(cost))[0])
            raise fail(f"local_cost[{bad}]", float(cost[bad]), "a finite real number")
        return cur, mask, cost


def argmax_or_none(row: NDArray[np.float64]) -> int | None:
    """Lowest index whose value ties the maximum of ``row``; ``None`` if all are ``-inf``.

    Values within ``TIE_RTOL * max(1, |max|)`` of the maximum count as tied.
    """
    best = float(np.max(row))
    if best == -np.inf:
        return None
    tolerance = TIE_RTOL * max(1.0, abs(best))
    return int(np.flatnonzero(row >= best - tolerance)[0])
