"""Path planners: which cell of its region a robot visits next (SPEC section 7).

Each robot plans within its own region of ``H x W`` cells over the set ``A`` of cells it has
not visited yet. Cells are indexed row-major, ``0 .. H*W - 1``; the centre of cell
``i = row * W + col`` is ``(row, col)`` and distances are Euclidean between centres.

Every planner answers one question, :meth:`Planner.next_cell`: given the current cell, the
unvisited cells and the expected local cost ``l_j`` of each cell (the environment passes
``l_j = (1 - pbar_r(j)) c_w``, see :func:`regret_search_env.beliefs.detection_accuracy`),
which cell to move to. The environment asks again after every move (receding horizon).
:meth:`Planner.plan` returns the whole planned path, for plotting.

* :class:`DPPlanner` — the SPEC's dynamic programme with horizon ``h``, trading the local
  cost of the cells against the transition cost ``c_ij = kappa * dist(i, j)``. This is the
  plain, vectorised numpy reference implementation; faster kernels are tested against it.
* :class:`GreedyPlanner` — the same with ``h = 1`` (a baseline).
* :class:`LawnmowerPlanner` — a boustrophedon sweep that ignores the costs (a baseline).

All costs are non-positive rewards: planners *maximise* the summed cost.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from regret_search_env._validation import check_choice, check_int, check_real, fail

__all__ = [
    "PLANNER_NAMES",
    "TIE_RTOL",
    "DPPlanner",
    "GreedyPlanner",
    "LawnmowerPlanner",
    "Planner",
    "make_planner",
    "region_distances",
]

#: Names accepted by :func:`make_planner`.
PLANNER_NAMES: tuple[str, ...] = ("dp", "greedy", "lawnmower")

#: Relative tolerance under which two move values count as tied (see :class:`DPPlanner`).
TIE_RTOL = 1e-9


def region_distances(region_shape: Sequence[int]) -> NDArray[np.float64]:
    """Euclidean distances between the centres of all pairs of cells of a region.

    Args:
        region_shape: ``(H, W)``, each ``>= 1``.

    Returns:
        float64 array of shape ``(H*W, H*W)``; entry ``[i, j]`` is the distance between
        cell ``i = row_i * W + col_i`` and cell ``j``. Symmetric, zero on the diagonal.

    Raises:
        ValueError: If ``region_shape`` is not a pair of integers >= 1.
    """
    height, width = _check_region_shape(region_shape)
    rows, cols = np.divmod(np.arange(height * width), width)
    drow = rows[:, None] - rows[None, :]
    dcol = cols[:, None] - cols[None, :]
    return np.hypot(drow, dcol).astype(np.float64)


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
        self.region_shape: tuple[int, int] = _check_region_shape(region_shape)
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


class DPPlanner(Planner):
    """Receding-horizon dynamic programme over the unvisited cells (SPEC section 7).

    With ``A`` the unvisited cells, ``c_ij = kappa * dist(i, j)`` and ``l_j`` the local
    cost::

        V_0(i) = 0
        V_k(i) = max over j in A, j != i, of [c_ij + l_j + V_(k-1)(j)]

    where a state with no admissible ``j`` (``A`` empty, or ``A = {i}``) has ``V_k(i) = 0``:
    the plan ends early when no cell is left. The robot moves to the maximising ``j`` of
    ``V_h(current)``; ties break by the lowest cell index. The environment replans after
    every move, with the new cell removed from ``A``.

    **Ties (a choice the SPEC leaves open):** move values within ``TIE_RTOL = 1e-9``
    relative (``1e-9 * max(1, |best|)``) of the best count as tied. Plans that are equal in
    exact arithmetic often differ in the last bits in floating point (the same two cells
    walked in the opposite order, say, summed in another order), and the tie must then go
    to the lowest index as the SPEC says, not to rounding noise; it also lets a faster
    kernel that sums in another order make the same choices.

    **As written in the SPEC, the programme does not remember the cells visited within the
    plan:** only ``j != i`` is required, so a planned path may return to a cell it already
    passed (for instance bounce between two cheap neighbours). This is implemented as
    written. The path the robot actually walks never repeats a cell, because ``A`` shrinks
    after every real move; only the look-ahead is affected (it values a region by the best
    ``h``-step walk through it, revisits allowed).

    The implementation is the plain vectorised numpy broadcast: ``O(h * (H*W)^2)`` time
    and ``O((H*W)^2)`` memory per call.

    Args:
        region_shape: ``(H, W)``, each ``>= 1``.
        horizon: Planning horizon ``h``, an integer ``>= 1``.
        kappa: Transition cost per unit distance, finite and ``<= 0``.
    """

    def __init__(self, region_shape: Sequence[int], horizon: int, kappa: float) -> None:
        """Validate the parameters and precompute the transition costs ``c_ij``."""
        super().__init__(region_shape)
        self.horizon: int = check_int("horizon", horizon, low=1)
        self.kappa: float = check_real("kappa", kappa, high=0.0)
        self.distances: NDArray[np.float64] = region_distances(self.region_shape)
        self.transition_cost: NDArray[np.float64] = self.kappa * self.distances
        self.transition_cost.setflags(write=False)

    def values(self, unvisited: ArrayLike, local_cost: ArrayLike) -> NDArray[np.float64]:
        """Value functions ``V_0 .. V_h`` of every cell, as an ``(h + 1, H*W)`` array.

        Args:
            unvisited: Bool array ``(H*W,)``, the set ``A``.
            local_cost: Finite float array ``(H*W,)``, the local costs ``l_j``.

        Returns:
            ``V[k, i] = V_k(i)``, float64.
        """
        _, mask, cost = self._check_inputs(0, unvisited, local_cost)
        gain = self._gain_matrix(mask, cost)
        return self._values(gain, self.horizon)

    def next_cell(self, current: int, unvisited: ArrayLike, local_cost: ArrayLike) -> int | None:
        """Return the maximising ``j`` of ``V_h(current)``, or ``None`` if none is admissible.

        Args:
            current: The robot's cell, in ``[0, H*W)``.
            unvisited: Bool array ``(H*W,)``, the set ``A``.
            local_cost: Finite float array ``(H*W,)``, the local costs ``l_j``.

        Returns:
            The next cell (lowest index among ties), or ``None`` when ``A`` holds no
            cell other than ``current``.
        """
        cur, mask, cost = self._check_inputs(current, unvisited, local_cost)
        idx, top, values = self._restricted(cur, mask, cost)
        if idx.size == 0:
            return None
        best = _argmax_or_none(top + values[-1])
        return None if best is None else int(idx[best])

    def plan(self, current: int, unvisited: ArrayLike, local_cost: ArrayLike) -> list[int]:
        """Greedy read-out of the argmax chain ``V_h, V_(h-1), ..., V_1`` from ``current``.

        The first cell is :meth:`next_cell`; the ``t``-th is the maximiser of
        ``c_ij + l_j + V_(h-t)(j)`` from the previous one. The path holds at most ``h``
        cells (fewer when it ends early), and its summed cost equals ``V_h(current)`` (up
        to the tie tolerance). It may repeat cells (see the class docstring).

        Args:
            current: The robot's cell, in ``[0, H*W)``.
            unvisited: Bool array ``(H*W,)``, the set ``A``.
            local_cost: Finite float array ``(H*W,)``, the local costs ``l_j``.

        Returns:
            The planned cells, ``current`` excluded.
        """
        cur, mask, cost = self._check_inputs(current, unvisited, local_cost)
        idx, top, values = self._restricted(cur, mask, cost)
        path: list[int] = []
        if idx.size == 0:
            return path
        sub = self._sub_gain(idx, cost)
        row = top
        for remaining in range(self.horizon - 1, -1, -1):
            nxt = _argmax_or_none(row + values[remaining])
            if nxt is None:
                break
            path.append(int(idx[nxt]))
            row = sub[nxt]
        return path

    def _sub_gain(self, idx: NDArray[np.int64], cost: NDArray[np.float64]) -> NDArray[np.float64]:
        """``c_ij + l_j`` for ``i, j`` in ``A`` (``-inf`` on the diagonal: ``j != i``)."""
        sub = self.transition_cost[np.ix_(idx, idx)] + cost[idx][None, :]
        np.fill_diagonal(sub, -np.inf)
        return sub

    def _restricted(
        self, cur: int, mask: NDArray[np.bool_], cost: NDArray[np.float64]
    ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
        """The DP on the unvisited cells only: what :meth:`next_cell` and :meth:`plan` use.

        ``V_(k-1)(j)`` is only ever read for ``j`` in ``A``, so the value functions are
        computed on the ``|A| x |A|`` sub-problem: the same maxima over the same candidates
        as :meth:`values` on the full ``H W x H W`` matrix, in ``O(h |A|^2)`` instead of
        ``O(h (H W)^2)``. Returns ``A`` (ascending), the first-move gains from ``current``
        (``-inf`` for ``current`` itself) and ``V_0 .. V_(h-1)`` on ``A``.
        """
        idx = np.flatnonzero(mask)
        top = self.transition_cost[cur, idx] + cost[idx]
        top[idx == cur] = -np.inf
        values = np.zeros((self.horizon, idx.size))
        if idx.size >= 2:  # otherwise no state of A has a move: every V_k is 0
            sub = self._sub_gain(idx, cost)
            for k in range(1, self.horizon):
                values[k] = np.max(sub + values[k - 1][None, :], axis=1)
        return idx, top, values

    def _gain_matrix(
        self, mask: NDArray[np.bool_], cost: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``G[i, j] = c_ij + l_j`` where ``j`` is admissible from ``i``, ``-inf`` elsewhere."""
        admissible = np.broadcast_to(mask[None, :], (self.n_cells, self.n_cells)).copy()
        np.fill_diagonal(admissible, False)
        return np.where(admissible, self.transition_cost + cost[None, :], -np.inf)

    @staticmethod
    def _values(gain: NDArray[np.float64], levels: int) -> NDArray[np.float64]:
        """``V_0 .. V_levels`` for the gain matrix, as an ``(levels + 1, n)`` array."""
        n = gain.shape[0]
        values = np.zeros((levels + 1, n))
        has_move = np.isfinite(gain).any(axis=1)  # states with at least one admissible j
        for k in range(1, levels + 1):
            best = np.max(gain + values[k - 1][None, :], axis=1)
            values[k] = np.where(has_move, best, 0.0)
        return values


class GreedyPlanner(DPPlanner):
    """Greedy baseline: the dynamic programme with horizon ``h = 1``.

    Moves to the cell of ``A`` maximising ``c_ij + l_j`` (lowest index among ties, with the
    tolerance of :class:`DPPlanner`).

    Args:
        region_shape: ``(H, W)``, each ``>= 1``.
        kappa: Transition cost per unit distance, finite and ``<= 0``.
    """

    def __init__(self, region_shape: Sequence[int], kappa: float) -> None:
        """Validate the parameters (horizon fixed at 1)."""
        super().__init__(region_shape, 1, kappa)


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


def make_planner(name: str, region_shape: Sequence[int], horizon: int, kappa: float) -> Planner:
    """Build a planner by name.

    Every argument is validated, including those the chosen planner ignores (``horizon``
    for ``"greedy"`` and ``"lawnmower"``, ``kappa`` for ``"lawnmower"``), so an invalid
    configuration is refused whichever planner it selects.

    Args:
        name: One of :data:`PLANNER_NAMES`: ``"dp"``, ``"greedy"`` or ``"lawnmower"``.
        region_shape: ``(H, W)``, each ``>= 1``.
        horizon: Planning horizon, an integer ``>= 1`` (used by ``"dp"``).
        kappa: Transition cost per unit distance, finite and ``<= 0`` (used by ``"dp"`` and
            ``"greedy"``).

    Returns:
        The planner.

    Raises:
        ValueError: If an argument is invalid (the message names it and its range).
    """
    check_choice("name", name, PLANNER_NAMES)
    shape = _check_region_shape(region_shape)
    h = check_int("horizon", horizon, low=1)
    k = check_real("kappa", kappa, high=0.0)
    if name == "dp":
        return DPPlanner(shape, h, k)
    if name == "greedy":
        return GreedyPlanner(shape, k)
    return LawnmowerPlanner(shape)


def _argmax_or_none(row: NDArray[np.float64]) -> int | None:
    """Lowest index whose value ties the maximum of ``row``; ``None`` if all are ``-inf``.

    Values within ``TIE_RTOL * max(1, |max|)`` of the maximum count as tied.
    """
    best = float(np.max(row))
    if best == -np.inf:
        return None
    tolerance = TIE_RTOL * max(1.0, abs(best))
    return int(np.flatnonzero(row >= best - tolerance)[0])


def _check_region_shape(region_shape: Any) -> tuple[int, int]:
    """Validate ``(H, W)``: a pair of integers >= 1."""
    allowed = "a pair (H, W) of integers >= 1"
    if isinstance(region_shape, (str, bytes)) or not isinstance(
        region_shape, (Sequence, np.ndarray)
    ):
        raise fail("region_shape", region_shape, allowed)
    if len(region_shape) != 2:
        raise fail("region_shape", region_shape, allowed)
    h, w = region_shape
    return check_int("region_shape[0]", h, low=1), check_int("region_shape[1]", w, low=1)
