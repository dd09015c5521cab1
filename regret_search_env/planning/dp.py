"""The model's dynamic programme (docs/model.md section 7): the numpy reference and its uses.

:class:`DPPlanner` trades the local cost of the cells against the transition cost
``c_ij = kappa * dist(i, j)`` over a horizon ``h``. Its :meth:`~DPPlanner.values` and
:meth:`~DPPlanner.reference_next_cell` are the plain, vectorised numpy reference;
:meth:`~DPPlanner.next_cell` and :meth:`~DPPlanner.next_cells` run the compiled kernel of
:mod:`regret_search_env.planning.kernels`, which makes the same choices bit for bit.
:class:`GreedyPlanner` is the same with ``h = 1`` (a baseline). Without revisits the
look-ahead is the rollout of :mod:`regret_search_env.planning.distinct`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from regret_search_env._validation import COST_LIMIT, check_int, check_real, fail
from regret_search_env.planning.api import MAX_HORIZON, Planner, argmax_or_none
from regret_search_env.planning.distances import distance_table, region_distances
from regret_search_env.planning.distinct import check_distinct_memory, distinct_rollout
from regret_search_env.planning.kernels import (
    HAVE_KERNEL,
    DPMemo,
    batch_kernel_for,
    scan_tables,
)

__all__ = ["DPPlanner", "GreedyPlanner"]

#: Rows of an ``|A| x |A|`` block the numpy reference DP evaluates at once: its temporaries
#: stay near ``_BLOCK_ELEMENTS`` floats (32 MiB) whatever the region's size.
_BLOCK_ELEMENTS = 2**22


class DPPlanner(Planner):
    """Receding-horizon dynamic programme over the unvisited cells (docs/model.md section 7).

    With ``A`` the unvisited cells, ``c_ij = kappa * dist(i, j)`` and ``l_j`` the local
    cost::

        V_0(i) = 0
        V_k(i) = max over j in A, j != i, of [c_ij + l_j + V_(k-1)(j)]

    where a state with no admissible ``j`` (``A`` empty, or ``A = {i}``) has ``V_k(i) = 0``:
    the plan ends early when no cell is left. The robot moves to the maximising ``j`` of
    ``V_h(current)``; ties break by the lowest cell index. The environment replans after
    every move, with the new cell removed from ``A``.

    **Ties (a choice docs/model.md records):** move values within ``TIE_RTOL = 1e-9``
    relative (``1e-9 * max(1, |best|)``) of the best count as tied. Plans that are equal in
    exact arithmetic often differ in the last bits in floating point (the same two cells
    walked in the opposite order, say, summed in another order), and the tie must then go
    to the lowest index as the model says, not to rounding noise; it also lets a faster
    kernel that sums in another order make the same choices.

    **As the model writes it, the programme does not remember the cells visited within the
    plan:** only ``j != i`` is required, so a planned path may return to a cell it already
    passed (for instance bounce between two cheap neighbours). This is implemented as
    written. The path the robot actually walks never repeats a cell, because ``A`` shrinks
    after every real move; only the look-ahead is affected (it values a region by the best
    ``h``-step walk through it, revisits allowed).

    :meth:`values` and :meth:`reference_next_cell` are the plain vectorised numpy
    broadcast, ``O(h |A|^2)`` time with ``|A| x |A|`` temporaries; :meth:`next_cell` and
    :meth:`next_cells` run the compiled kernel of the module docstring (same choices, bit
    for bit). :meth:`plan` (for plots) uses the numpy DP.

    **Without revisits** (``revisits=False``, an option; docs/model.md section 7): the
    look-ahead's planned cells are distinct (and differ from the current cell). The exact
    programme would carry the set of planned cells in its state, exponential in ``h``; this
    is a documented approximation, a *greedy-distinct rollout*: each first move ``j`` is
    valued ``c_ij + l_j`` plus ``h - 1`` further steps, each to the cell maximising
    ``c + l`` among the unvisited cells not yet in that plan (ties to the lowest index, with
    the tolerance above); the robot takes the best-valued first move. It is exact for
    ``h <= 2`` (one step of completion is a maximum over the remaining cells) and a lower
    bound on the exact distinct value beyond (the rollout is one distinct plan). It runs in
    numpy, ``O(h |A|^2)`` per move, never the compiled kernel.

    Args:
        region_shape: ``(H, W)``, each ``>= 1``.
        horizon: Planning horizon ``h``, an integer in ``[1, MAX_HORIZON]``.
        kappa: Transition cost per unit distance, in ``[-COST_LIMIT, 0]`` (``COST_LIMIT = 1e12``).
        revisits: ``True`` (the recursion as written, the default) or ``False`` (distinct
            planned cells, the rollout above).
    """

    def __init__(
        self, region_shape: Sequence[int], horizon: int, kappa: float, revisits: bool = True
    ) -> None:
        """Validate the parameters and precompute the transition costs ``c_ij``."""
        super().__init__(region_shape)
        self.horizon: int = check_int("horizon", horizon, low=1, high=MAX_HORIZON)
        self.kappa: float = check_real("kappa", kappa, low=-COST_LIMIT, high=0.0)
        if not isinstance(revisits, (bool, np.bool_)):
            raise fail("revisits", revisits, "True or False")
        check_distinct_memory(self.n_cells, bool(revisits))
        #: Whether the look-ahead may revisit a planned cell (the recursion as written).
        self.revisits: bool = bool(revisits)
        #: ``(H, W)`` distances by cell offset ``(|dr|, |dc|)`` (:func:`distance_table`).
        self.distance_table: NDArray[np.float64] = distance_table(self.region_shape)
        self.distance_table.setflags(write=False)
        #: ``(H, W)`` transition costs by offset: ``c_ij = cost_table[|dr|, |dc|]``, the same
        #: float as ``kappa * dist(i, j)``. ``O(H W)`` memory, where the matrix of every
        #: ``c_ij`` took ``O((H W)^2)`` (2 GiB at 70 x 70 cells).
        self.cost_table: NDArray[np.float64] = self.kappa * self.distance_table
        self.cost_table.setflags(write=False)
        self._cell_rows, self._cell_cols = np.divmod(np.arange(self.n_cells), self.region_shape[1])
        self._tables: tuple[Any, ...] | None = None  # the kernel's scan tables, built lazily
        self._kernel: Any = None  # the kernel of their layout, chosen with them
        # next_cell's work space (a one-robot DPMemo and its inputs): not thread-safe.
        self._scratch: tuple[Any, ...] | None = None

    def _check_inputs(
        self, current: Any, unvisited: Any, local_cost: Any
    ) -> tuple[int, NDArray[np.bool_], NDArray[np.float64]]:
        """:meth:`Planner._check_inputs`, and costs whose ``h``-step sums cannot overflow.

        A value ``V_h`` sums ``h`` moves of ``c_ij + l_j``: costs with
        ``(h + 1) (max |l_j| + max |c_ij|)`` above ``1e306`` would overflow to ``-inf``
        (with a RuntimeWarning) and are refused, naming ``local_cost``.
        """
        cur, mask, cost = super()._check_inputs(current, unvisited, local_cost)
        lmax = float(np.abs(cost).max(initial=0.0))
        cmax = abs(self.kappa) * float(self.distance_table.max(initial=0.0))
        if (self.horizon + 1) * (lmax + cmax) > 1e306:
            raise fail(
                "local_cost",
                cost,
                f"costs with (horizon + 1) * (max |l_j| + max |c_ij|) <= 1e306, so that no "
                f"{self.horizon}-step sum overflows (max |l_j| = {lmax:g}, "
                f"max |c_ij| = {cmax:g})",
            )
        return cur, mask, cost

    @property
    def distances(self) -> NDArray[np.float64]:
        """The full ``(H*W, H*W)`` distance matrix (:func:`region_distances`), built on demand.

        For inspection and tests of small regions; refused above
        :data:`~regret_search_env.planning.distances.MATRIX_LIMIT_BYTES`. The planner
        itself reads :attr:`distance_table`.
        """
        return region_distances(self.region_shape)

    @property
    def transition_cost(self) -> NDArray[np.float64]:
        """The full ``(H*W, H*W)`` matrix of ``c_ij = kappa * dist(i, j)``, built on demand.

        Entry ``[i, j]`` equals :meth:`transition_costs` ``(i, j)`` bit for bit. For
        inspection and tests of small regions (refused above
        :data:`~regret_search_env.planning.distances.MATRIX_LIMIT_BYTES`).
        """
        out = self.kappa * self.distances
        out.setflags(write=False)
        return out

    def transition_costs(self, source: ArrayLike, target: ArrayLike) -> NDArray[np.float64]:
        """``c_ij`` for every ``i`` of ``source`` (rows) and ``j`` of ``target`` (columns).

        Read from :attr:`cost_table` by offset, so it costs ``len(source) * len(target)``
        floats and never the whole matrix.

        Args:
            source: Cell indices ``i`` (an integer or a 1-D array, in ``[0, H*W)``).
            target: Cell indices ``j`` (an integer or a 1-D array, in ``[0, H*W)``).

        Returns:
            float64 array of shape ``(len(source), len(target))`` (scalars count as 1).
        """
        src = np.atleast_1d(np.asarray(source, dtype=np.int64))
        dst = np.atleast_1d(np.asarray(target, dtype=np.int64))
        for name, idx in (("source", src), ("target", dst)):
            if idx.ndim != 1 or (idx.size and (idx.min() < 0 or idx.max() >= self.n_cells)):
                raise fail(name, idx, f"cell indices in [0, {self.n_cells - 1}]")
        rows, cols = self._cell_rows, self._cell_cols
        drow = np.abs(rows[src][:, None] - rows[dst][None, :])
        dcol = np.abs(cols[src][:, None] - cols[dst][None, :])
        return self.cost_table[drow, dcol]

    def values(self, unvisited: ArrayLike, local_cost: ArrayLike) -> NDArray[np.float64]:
        """Value functions ``V_0 .. V_h`` of every cell, as an ``(h + 1, H*W)`` array.

        Args:
            unvisited: Bool array ``(H*W,)``, the set ``A``.
            local_cost: Finite float array ``(H*W,)``, the local costs ``l_j``.

        Returns:
            ``V[k, i] = V_k(i)``, float64.
        """
        _, mask, cost = self._check_inputs(0, unvisited, local_cost)
        n = self.n_cells
        values = np.zeros((self.horizon + 1, n))
        everything = np.arange(n)
        step = max(1, _BLOCK_ELEMENTS // n)
        # Rows in blocks: bounded temporaries, the same floats (one block, kept across the
        # levels, when the whole matrix is small).
        whole = self._gain_rows(everything, mask, cost) if n <= step else None
        for k in range(1, self.horizon + 1):
            for lo in range(0, n, step):
                rows = everything[lo : lo + step]
                gain = whole if whole is not None else self._gain_rows(rows, mask, cost)
                best = np.max(gain + values[k - 1][None, :], axis=1)
                has_move = np.isfinite(gain).any(axis=1)  # at least one admissible j
                values[k, lo : lo + step] = np.where(has_move, best, 0.0)
        return values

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
        if not self.revisits:
            return self._distinct_choice(cur, mask, cost)
        if not self.kernel_applies(cost):
            return self._reference_choice(cur, mask, cost)
        if self._scratch is None:
            n = self.n_cells
            self._scratch = (
                self.memo(1), np.zeros(1, dtype=np.int64), np.zeros((1, n), dtype=np.bool_),
                np.zeros((1, n)), np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64),
            )  # fmt: skip
        memo, cells, visited, costs, robot, out = self._scratch
        np.logical_not(mask, out=visited[0])
        costs[0] = cost
        cells[0] = cur
        self._run_kernel(visited, costs, cells, robot, memo, False, False, out)
        nxt = int(out[0])
        return None if nxt < 0 else int(nxt)

    def reference_next_cell(
        self, current: int, unvisited: ArrayLike, local_cost: ArrayLike
    ) -> int | None:
        """:meth:`next_cell` computed by the plain numpy DP (the reference of the kernel).

        Same arguments and result as :meth:`next_cell`; ``O(h |A|^2)`` with ``|A| x |A|``
        temporaries at every level.
        """
        cur, mask, cost = self._check_inputs(current, unvisited, local_cost)
        return self._reference_choice(cur, mask, cost)

    def next_cells(
        self,
        cells: NDArray[np.int64],
        visited: NDArray[np.bool_],
        local_cost: NDArray[np.float64],
        robots: Sequence[int] | NDArray[np.int64],
        memo: DPMemo | None = None,
        move: bool = False,
    ) -> NDArray[np.int64]:
        """:meth:`next_cell` for several robots at once (the environment's hot path).

        Robot ``r`` stands on ``cells[r]``, has visited ``visited[r]`` (so ``A`` is
        ``~visited[r]``) and sees the local costs ``local_cost[r]``. The arguments are taken
        as the environment holds them and are not validated: ``cells`` int64 ``(R,)``,
        ``visited`` bool ``(R, H*W)``, ``local_cost`` finite float64 ``(R, H*W)``.

        Args:
            cells: Current cell of every robot.
            visited: Visited flags of every robot.
            local_cost: Local costs of every robot.
            robots: The robots to plan for.
            memo: Per-robot tables kept between calls (:meth:`memo`). A robot's tables are
                reused only while its ``A`` only shrinks and its costs stay the same; call
                :meth:`DPMemo.clear` when a new episode starts. ``None``: plan afresh.
            move: Also move the robots: set ``cells[r]`` to the next cell and mark it in
                ``visited[r]`` (the environment's step).

        Returns:
            int64 array, one entry per robot of ``robots``: the next cell, or ``-1`` where
            :meth:`next_cell` returns ``None``.
        """
        rob = np.array(robots, dtype=np.int64)
        out = np.empty(rob.size, dtype=np.int64)
        reuse = memo is not None
        if memo is None:
            memo = self.memo(visited.shape[0])
        if memo.safe is None:  # once per episode: the costs do not change within one
            memo.safe = self.revisits and self.kernel_applies(local_cost)
        if not memo.safe:
            choose = self._reference_choice if self.revisits else self._distinct_choice
            for q, r in enumerate(rob.tolist()):
                nxt = choose(int(cells[r]), ~visited[r], local_cost[r])
                out[q] = -1 if nxt is None else nxt
                if move and nxt is not None:
                    cells[r] = nxt
                    visited[r, nxt] = True
            return out
        self._run_kernel(visited, local_cost, cells, rob, memo, reuse, move, out)
        return out

    def _run_kernel(
        self,
        visited: NDArray[np.bool_],
        local_cost: NDArray[np.float64],
        cells: NDArray[np.int64],
        robots: NDArray[np.int64],
        memo: DPMemo,
        reuse: bool,
        move: bool,
        out: NDArray[np.int64],
    ) -> None:
        """The compiled kernel on these robots, with this planner's scan tables."""
        delta, ts, cmax, real, pad, cbase = self._tables or self.scan_tables()
        self._kernel(
            delta, ts, cmax, real, pad, cbase, visited, local_cost, cells, robots, memo.values,
            memo.bound, memo.bound_cell, memo.links, memo.previous, memo.valid, memo.scale, reuse,
            move,
            out, memo.counters,
        )  # fmt: skip

    def memo(self, n_robots: int) -> DPMemo:
        """Empty per-robot tables for :meth:`next_cells` (``O(R h H W)`` memory)."""
        return DPMemo(check_int("n_robots", n_robots, low=1), self.horizon, self.n_cells)

    def kernel_applies(self, cost: NDArray[np.float64]) -> bool:
        """Whether the compiled kernel runs on ``cost`` (numba present, far from overflow).

        :meth:`next_cell` and :meth:`next_cells` fall back to the numpy reference DP where
        it does not; a caller that runs :meth:`batch_kernel` itself checks this first.
        """
        if not HAVE_KERNEL:
            return False
        # The kernel's pruning bound adds magnitudes: stay far from float64 overflow.
        scale = float(np.abs(cost).max(initial=0.0)) + abs(self.kappa) * self.n_cells
        return scale * (self.horizon + 1) < 1e250

    def scan_tables(self) -> tuple[Any, ...]:
        """The kernel's scan tables of this region, built once.

        See :func:`~regret_search_env.planning.kernels.scan_tables` for their layout.

        Returns:
            ``(delta, sorted_cost, cmax, real, pad, cbase)``.
        """
        if self._tables is None:
            self._kernel = batch_kernel_for(self.n_cells)
            self._tables = scan_tables(self.region_shape, self.distance_table, self.cost_table)
        return self._tables

    def batch_kernel(self) -> Any:
        """The compiled kernel for this planner's scan tables (per-row or shared offsets).

        Its arguments are those :meth:`next_cells` passes; the environment's step calls it
        directly with tables it binds once per episode. Once :meth:`scan_tables` has built
        the tables, it is the kernel chosen with them (their layout and its loop agree).
        """
        return self._kernel if self._tables is not None else batch_kernel_for(self.n_cells)

    def _reference_choice(
        self, cur: int, mask: NDArray[np.bool_], cost: NDArray[np.float64]
    ) -> int | None:
        """The choice of the numpy reference DP (inputs already validated)."""
        idx, top, values = self._restricted(cur, mask, cost)
        if idx.size == 0:
            return None
        best = argmax_or_none(top + values[-1])
        return None if best is None else int(idx[best])

    def plan(self, current: int, unvisited: ArrayLike, local_cost: ArrayLike) -> list[int]:
        """Greedy read-out of the argmax chain ``V_h, V_(h-1), ..., V_1`` from ``current``.

        The first cell is :meth:`next_cell`; the ``t``-th is the maximiser of
        ``c_ij + l_j + V_(h-t)(j)`` from the previous one. The path holds at most ``h``
        cells (fewer when it ends early), and its summed cost equals ``V_h(current)`` (up
        to the tie tolerance). It may repeat cells (see the class docstring); with
        ``revisits=False`` it is the rollout of the chosen first move, distinct cells.

        Args:
            current: The robot's cell, in ``[0, H*W)``.
            unvisited: Bool array ``(H*W,)``, the set ``A``.
            local_cost: Finite float array ``(H*W,)``, the local costs ``l_j``.

        Returns:
            The planned cells, ``current`` excluded.
        """
        cur, mask, cost = self._check_inputs(current, unvisited, local_cost)
        if not self.revisits:
            return self._distinct_rollout(cur, mask, cost)[1]
        idx, top, values = self._restricted(cur, mask, cost)
        path: list[int] = []
        if idx.size == 0:
            return path
        row = top
        for remaining in range(self.horizon - 1, -1, -1):
            nxt = argmax_or_none(row + values[remaining])
            if nxt is None:
                break
            path.append(int(idx[nxt]))
            row = self._sub_gain(idx, cost, nxt, nxt + 1)[0]
        return path

    def _distinct_choice(
        self, cur: int, mask: NDArray[np.bool_], cost: NDArray[np.float64]
    ) -> int | None:
        """The first move of the greedy-distinct rollout (inputs already validated)."""
        path = self._distinct_rollout(cur, mask, cost)[1]
        return path[0] if path else None

    def _distinct_rollout(
        self, cur: int, mask: NDArray[np.bool_], cost: NDArray[np.float64]
    ) -> tuple[float, list[int]]:
        """The look-ahead without revisits (class docstring): its value and planned cells."""
        idx = np.flatnonzero(mask & (np.arange(mask.size) != cur))
        if idx.size == 0:
            return 0.0, []
        top = self.transition_costs(cur, idx)[0] + cost[idx]
        sub = self._sub_gain(idx, cost) if idx.size >= 2 else None
        return distinct_rollout(idx, top, sub, self.horizon)

    def _sub_gain(
        self, idx: NDArray[np.int64], cost: NDArray[np.float64], lo: int = 0, hi: int | None = None
    ) -> NDArray[np.float64]:
        """``c_ij + l_j``, ``i`` in ``idx[lo:hi]``, ``j`` in ``idx`` (``-inf`` at ``j = i``)."""
        rows = idx[lo:hi]
        sub = self.transition_costs(rows, idx) + cost[idx][None, :]
        sub[np.arange(rows.size), np.arange(lo, lo + rows.size)] = -np.inf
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
        m = idx.size
        top = self.transition_costs(cur, idx)[0] + cost[idx]
        top[idx == cur] = -np.inf
        values = np.zeros((self.horizon, m))
        if m >= 2:  # otherwise no state of A has a move: every V_k is 0
            # |A| x |A| gains in blocks of rows (one block, kept across levels, when small):
            # each row's maximum is over the same floats, so the values are the same.
            step = max(1, _BLOCK_ELEMENTS // m)
            whole = self._sub_gain(idx, cost) if m <= step else None
            for k in range(1, self.horizon):
                for lo in range(0, m, step):
                    sub = whole if whole is not None else self._sub_gain(idx, cost, lo, lo + step)
                    values[k, lo : lo + step] = np.max(sub + values[k - 1][None, :], axis=1)
        return idx, top, values

    def _gain_rows(
        self, rows: NDArray[np.int64], mask: NDArray[np.bool_], cost: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``G[i, j] = c_ij + l_j`` for ``i`` in ``rows``, ``-inf`` where ``j`` is inadmissible."""
        admissible = np.broadcast_to(mask[None, :], (rows.size, self.n_cells)).copy()
        admissible[np.arange(rows.size), rows] = False
        everything = np.arange(self.n_cells)
        return np.where(
            admissible, self.transition_costs(rows, everything) + cost[None, :], -np.inf
        )


class GreedyPlanner(DPPlanner):
    """Greedy baseline: the dynamic programme with horizon ``h = 1``.

    Moves to the cell of ``A`` maximising ``c_ij + l_j`` (lowest index among ties, with the
    tolerance of :class:`DPPlanner`).

    Args:
        region_shape: ``(H, W)``, each ``>= 1``.
        kappa: Transition cost per unit distance, in ``[-COST_LIMIT, 0]``.
    """

    def __init__(self, region_shape: Sequence[int], kappa: float) -> None:
        """Validate the parameters (horizon fixed at 1)."""
        super().__init__(region_shape, 1, kappa)
