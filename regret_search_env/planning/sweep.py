"""The lawnmower baseline: a boustrophedon sweep that ignores the costs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from regret_search_env.planning.api import Planner

__all__ = ["LawnmowerPlanner"]


class LawnmowerPlanner(Planner):
    """Boustrophedon sweep baseline: row 0 left to right, row 1 right to left, and so on.

    The next cell is the first unvisited cell (other than ``current``) in the sweep order;
    costs are ignored (but still validated). Starting from the top-left cell and moving
    until ``None``, it visits every cell of the region exactly once.

    Args:
        region_shape: ``(H, W)``, each ``>= 1``.
    """

    def __init__(self, region_shape: Sequence[int]) -> None:
        """Validate the region shape and precompute the sweep order."""
        super().__init__(region_shape)
        height, width = self.region_shape
        grid = np.arange(self.n_cells).reshape(height, width)
        grid[1::2] = grid[1::2, ::-1]
        self.order: NDArray[np.int64] = grid.ravel().astype(np.int64)
        self.order.setflags(write=False)

    def next_cell(self, current: int, unvisited: ArrayLike, local_cost: ArrayLike) -> int | None:
        """Return the first unvisited cell in the sweep order, or ``None`` if none is left.

        Args:
            current: The robot's cell, in ``[0, H*W)`` (never returned).
            unvisited: Bool array ``(H*W,)``, the set ``A``.
            local_cost: Finite float array ``(H*W,)`` (ignored).

        Returns:
            The next cell, or ``None``.
        """
        path = self.plan(current, unvisited, local_cost)
        return path[0] if path else None

    def plan(self, current: int, unvisited: ArrayLike, local_cost: ArrayLike) -> list[int]:
        """Return every unvisited cell other than ``current``, in the sweep order.

        Args:
            current: The robot's cell, in ``[0, H*W)``.
            unvisited: Bool array ``(H*W,)``, the set ``A``.
            local_cost: Finite float array ``(H*W,)`` (ignored).

        Returns:
            The remaining sweep.
        """
        cur, mask, _ = self._check_inputs(current, unvisited, local_cost)
        keep = mask[self.order] & (self.order != cur)
        return [int(c) for c in self.order[keep]]
