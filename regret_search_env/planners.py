"""Path planners: which cell of its region a robot visits next (docs/model.md section 7).

Each robot plans within its own region of ``H x W`` cells over the set ``A`` of cells it has
not visited yet. Cells are indexed row-major, ``0 .. H*W - 1``; the centre of cell
``i = row * W + col`` is ``(row, col)`` and distances are Euclidean between centres.

Every planner answers one question, :meth:`Planner.next_cell`: given the current cell, the
unvisited cells and the expected local cost ``l_j`` of each cell (the environment passes
``l_j = (1 - pbar_r(j)) c_w``, see :func:`regret_search_env.beliefs.detection_accuracy`),
which cell to move to. The environment asks again after every move (receding horizon).
:meth:`Planner.plan` returns the whole planned path, for plotting.

* :class:`DPPlanner` — the model's dynamic programme with horizon ``h``, trading the local
  cost of the cells against the transition cost ``c_ij = kappa * dist(i, j)``. Its
  :meth:`~DPPlanner.values` and :meth:`~DPPlanner.reference_next_cell` are the plain,
  vectorised numpy reference; :meth:`~DPPlanner.next_cell` runs a compiled kernel (numba)
  that makes the same choices bit for bit (see "The kernel" below), and
  :meth:`~DPPlanner.next_cells` plans for many robots in one call, reusing each robot's
  tables from its previous move (:class:`DPMemo`).
* :class:`GreedyPlanner` — the same with ``h = 1`` (a baseline).
* :class:`LawnmowerPlanner` — a boustrophedon sweep that ignores the costs (a baseline).

All costs are non-positive rewards: planners *maximise* the summed cost.

The kernel. Level ``k`` of the DP is a max-plus matrix-vector product on ``A``:
``V_k(i) = max_j [(c_ij + l_j) + V_(k-1)(j)]``, ``O(|A|^2)`` per level. The kernel evaluates
exactly the same floating-point expression for every candidate it looks at, and a maximum is
exact whatever the order of evaluation, so it only has to make sure it never skips the
maximiser. It does so with two exact devices:

* **Pruning by distance.** Each row scans the cells in order of distance from ``i`` (a
  table built once per region). As ``kappa <= 0``, every cell not yet scanned has
  ``c_ij <= c`` (the current distance's cost), so its value is at most
  ``c + max_j (l_j + V_(k-1)(j))``; once that bound, padded by a margin ``1e-10`` times the
  magnitudes involved (rounding is below ``1e-15`` of them), falls below the best value
  found, the row is done. Most rows stop after the nearest few cells.
* **Reuse between moves.** Between two calls for the same robot ``A`` only loses cells
  and ``l`` is unchanged, so every ``V_k`` can only decrease (floating-point addition is
  monotone). A row whose recorded maximiser is still in ``A`` with an unchanged
  ``V_(k-1)`` therefore keeps its value exactly; only the other rows are scanned again.

The final choice is the same tolerant arg-max as the reference (``TIE_RTOL``, lowest index).
Tests compare the kernel with the reference on many random regions, ties included, and the
whole environment with and without it.
"""

from __future__ import annotations

import types
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from regret_search_env._validation import (
    COST_LIMIT,
    MEMORY_LIMIT_BYTES,
    check_choice,
    check_int,
    check_real,
    check_region_shape,
    fail,
)

try:  # the compiled kernel; without numba every planner falls back to the numpy reference
    import numba as _numba
except ImportError:  # pragma: no cover - numba is a core dependency
    _numba = None

__all__ = [
    "COUNTER_NAMES",
    "DISTINCT_BYTES_PER_PAIR",
    "HAVE_KERNEL",
    "MATRIX_LIMIT_BYTES",
    "MAX_HORIZON",
    "PLANNER_NAMES",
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

#: Names accepted by :func:`make_planner`.
PLANNER_NAMES: tuple[str, ...] = ("dp", "greedy", "lawnmower")

#: Longest DP horizon accepted. The look-ahead may revisit cells (see :class:`DPPlanner`), so
#: a horizon beyond the region's cells is *not* equivalent to ``h = H W`` (measured: about
#: one choice in ten differs between ``h = H W`` and ``h = 4 H W + 7`` on small regions), and
#: the planner's time and tables grow linearly with ``h`` (``h = 1e9`` asked for terabytes).
#: The paper's horizons are 10 and 50 (docs/model.md section 7).
MAX_HORIZON = 1000

#: Relative tolerance under which two move values count as tied (see :class:`DPPlanner`).
TIE_RTOL = 1e-9


#: Largest full ``(H*W, H*W)`` matrix :func:`region_distances` (and the ``distances`` and
#: ``transition_cost`` properties of :class:`DPPlanner`) will build: 256 MiB of float64.
#: The planners never need it; they read the ``(H, W)`` :func:`distance_table`.
MATRIX_LIMIT_BYTES = 256 * 2**20

#: Largest per-row scan tables the kernel keeps (a cell order and its costs for every row,
#: ``12 (H W)^2`` bytes: regions up to about 48 x 48 cells). They scan a little faster than
#: the shared offsets, which bigger regions use (``O(H W)``): see
#: :meth:`DPPlanner.scan_tables`. Both give the same order and the same floats.
SCAN_TABLE_LIMIT_BYTES = 64 * 2**20

#: Offsets of the rows handled at once while the per-row tables are built (about 20 bytes
#: of temporaries each: 20 MiB at most).
_SCAN_BUILD_ELEMENTS = 2**20

#: Rows of an ``|A| x |A|`` block the numpy reference DP evaluates at once: its temporaries
#: stay near ``_BLOCK_ELEMENTS`` floats (32 MiB) whatever the region's size.
_BLOCK_ELEMENTS = 2**22


def distance_table(region_shape: Sequence[int]) -> NDArray[np.float64]:
    """Euclidean distance of every cell offset ``(|dr|, |dc|)`` of a region, as ``(H, W)``.

    The distance between the centres of cells ``(r1, c1)`` and ``(r2, c2)`` depends only on
    ``(|r1 - r2|, |c1 - c2|)``, so this ``O(H W)`` table holds every distance of the region:
    ``table[abs(r1 - r2), abs(c1 - c2)]``. The entries are the very floats of
    :func:`region_distances` (the same ``np.hypot`` of the same integers; a test checks
    equality with ``==``), which is what keeps the planners' choices bit for bit.

    Args:
        region_shape: ``(H, W)``, each ``>= 1``.

    Returns:
        float64 array of shape ``(H, W)``; ``table[dr, dc] = sqrt(dr**2 + dc**2)``.

    Raises:
        ValueError: If ``region_shape`` is not a pair of integers >= 1.
    """
    height, width = check_region_shape(region_shape)
    return np.hypot(np.arange(height)[:, None], np.arange(width)[None, :]).astype(np.float64)


def region_distances(region_shape: Sequence[int]) -> NDArray[np.float64]:
    """Euclidean distances between the centres of all pairs of cells of a region.

    An ``(H*W)^2`` matrix: for inspection and tests of small regions only (a 100 x 100
    region would take 800 MiB). The planners and the environment read the ``O(H W)``
    :func:`distance_table` instead, whose entries are these floats.

    Args:
        region_shape: ``(H, W)``, each ``>= 1``, with ``(H*W)^2 * 8`` bytes at most
            :data:`MATRIX_LIMIT_BYTES`.

    Returns:
        float64 array of shape ``(H*W, H*W)``; entry ``[i, j]`` is the distance between
        cell ``i = row_i * W + col_i`` and cell ``j``. Symmetric, zero on the diagonal.

    Raises:
        ValueError: If ``region_shape`` is not a pair of integers >= 1, or the matrix would
            exceed :data:`MATRIX_LIMIT_BYTES` (the message gives its size).
    """
    height, width = check_region_shape(region_shape)
    n = height * width
    if n * n * 8 > MATRIX_LIMIT_BYTES:
        raise fail(
            "region_shape",
            (height, width),
            f"at most {MATRIX_LIMIT_BYTES // 2**20} MiB for the full distance matrix (this one "
            f"would take {n * n * 8 / 2**30:.1f} GiB); use distance_table(region_shape), "
            "indexed by (|dr|, |dc|), for larger regions",
        )
    rows, cols = np.divmod(np.arange(n), width)
    drow = rows[:, None] - rows[None, :]
    dcol = cols[:, None] - cols[None, :]
    return np.hypot(drow, dcol).astype(np.float64)


class RegionDistances:
    """The distance matrix of a region, read from its :func:`distance_table`, never stored.

    ``d[i, j]`` is the distance between cells ``i`` and ``j`` (the float of
    :func:`region_distances`); each of ``i``, ``j`` may be an integer, an integer array or
    a bool mask over the cells, and arrays broadcast against each other (so ``d[i, mask]``
    is the row of ``i`` on the masked cells). ``O(H W)`` memory whatever is read.

    Args:
        region_shape: ``(H, W)``, each ``>= 1``.
    """

    def __init__(self, region_shape: Sequence[int]) -> None:
        """Build the ``(H, W)`` table of the region."""
        height, width = check_region_shape(region_shape)
        self.table: NDArray[np.float64] = distance_table((height, width))
        self.table.setflags(write=False)
        self.width = width
        self.n_cells = height * width
        #: The table as nested lists, for scalar reads on Python ints (the env's moves).
        self.table_list: list[list[float]] = self.table.tolist()

    @property
    def shape(self) -> tuple[int, int]:
        """``(H*W, H*W)``, the shape of the matrix it stands for."""
        return (self.n_cells, self.n_cells)

    def distance(self, i: int, j: int) -> float:
        """The distance between cells ``i`` and ``j`` (Python ints, not validated), fast."""
        w = self.width
        return self.table_list[abs(i // w - j // w)][abs(i % w - j % w)]

    def __getitem__(self, key: Any) -> Any:
        """``d[i, j]`` as the full matrix would give it (see the class docstring)."""
        if not isinstance(key, tuple) or len(key) != 2:
            raise fail("key", key, "a pair [i, j] of cell indices, index arrays or masks")
        idx = [self._cells(name, k) for name, k in zip(("i", "j"), key, strict=True)]
        rows = [np.divmod(k, self.width) for k in idx]
        return self.table[np.abs(rows[0][0] - rows[1][0]), np.abs(rows[0][1] - rows[1][1])]

    def _cells(self, name: str, key: Any) -> Any:
        arr = np.asarray(key)
        if arr.dtype == np.bool_:
            if arr.shape != (self.n_cells,):
                raise fail(name, arr, f"a mask of shape ({self.n_cells},)")
            return np.flatnonzero(arr)
        if arr.dtype.kind not in "iu" or (
            arr.size and (arr.min() < -self.n_cells or arr.max() >= self.n_cells)
        ):
            raise fail(name, key, f"cell indices in [0, {self.n_cells - 1}]")
        return np.where(arr < 0, arr + self.n_cells, arr).astype(np.int64)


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
        :data:`MATRIX_LIMIT_BYTES`. The planner itself reads :attr:`distance_table`.
        """
        return region_distances(self.region_shape)

    @property
    def transition_cost(self) -> NDArray[np.float64]:
        """The full ``(H*W, H*W)`` matrix of ``c_ij = kappa * dist(i, j)``, built on demand.

        Entry ``[i, j]`` equals :meth:`transition_costs` ``(i, j)`` bit for bit. For
        inspection and tests of small regions (refused above :data:`MATRIX_LIMIT_BYTES`).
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
        delta, ts, cmax, real, pad, cbase = self._tables or self.scan_tables()
        self.batch_kernel()(
            delta, ts, cmax, real, pad, cbase, visited, costs, cells, robot, memo.values,
            memo.bound, memo.bound_cell, memo.links, memo.previous, memo.valid, False, False,
            out, memo.counters,
        )  # fmt: skip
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
        delta, ts, cmax, real, pad, cbase = self._tables or self.scan_tables()
        self.batch_kernel()(
            delta, ts, cmax, real, pad, cbase, visited, local_cost, cells, rob, memo.values,
            memo.bound, memo.bound_cell, memo.links, memo.previous, memo.valid, reuse, move,
            out, memo.counters,
        )  # fmt: skip
        return out

    def memo(self, n_robots: int) -> DPMemo:
        """Empty per-robot tables for :meth:`next_cells` (``O(R h H W)`` memory)."""
        return DPMemo(check_int("n_robots", n_robots, low=1), self.horizon, self.n_cells)

    def kernel_applies(self, cost: NDArray[np.float64]) -> bool:
        """Whether the compiled kernel runs on ``cost`` (numba present, far from overflow).

        :meth:`next_cell` and :meth:`next_cells` fall back to the numpy reference DP where
        it does not; a caller that runs :meth:`batch_kernel` itself checks this first.
        """
        if _numba is None:
            return False
        # The kernel's pruning bound adds magnitudes: stay far from float64 overflow.
        scale = float(np.abs(cost).max(initial=0.0)) + abs(self.kappa) * self.n_cells
        return scale * (self.horizon + 1) < 1e250

    def scan_tables(self) -> tuple[Any, ...]:
        """The kernel's tables: the cells by distance from each cell, their ``c``, ``max |c|``.

        The order from cell ``i`` is that of a stable sort of row ``i`` of the full distance
        matrix (the other cells by distance, ties by index), and the costs are the floats of
        :meth:`transition_costs`. It is built from every offset ``(dr, dc)`` with
        ``|dr| < H`` and ``|dc| < W`` sorted by distance, ties by ``(dr, dc)`` (a cell's index
        grows with ``(dr, dc)`` in lexicographic order), skipping the offsets that leave the
        region. Offset 0 is ``(0, 0)``, the cell itself. The kernel reads the ``t``-th cell
        from ``i`` as ``real[pad[i] + delta[t]]`` (``-1``: outside the region, skipped) at
        the cost ``sorted_cost[cbase[i] + t]``, which serves two layouts:

        * shared offsets, ``O(H W)`` memory: the region sits in a padded grid of
          ``(3H - 2) x (3W - 2)`` slots (``H - 1`` rows and ``W - 1`` columns on each side),
          ``real`` maps a slot to its cell (``-1`` in the padding), ``pad[i]`` is cell
          ``i``'s slot, ``delta[t]`` the ``t``-th offset in slots and ``cbase`` is 0: one
          table of costs for every row;
        * per-row tables, when they fit in :data:`SCAN_TABLE_LIMIT_BYTES`: ``real`` holds
          each row's order (``H W`` cells, none outside), ``pad[i] = cbase[i] = i H W``,
          ``delta[t] = t``. The former ``(H W)^2`` tables, scanned without skips.

        Returns:
            ``(delta, sorted_cost, cmax, real, pad, cbase)``.
        """
        if self._tables is None:
            height, width = self.region_shape
            n = self.n_cells
            drow, dcol = np.meshgrid(
                np.arange(1 - height, height), np.arange(1 - width, width), indexing="ij"
            )
            drow, dcol = drow.ravel(), dcol.ravel()
            dist = self.distance_table[np.abs(drow), np.abs(dcol)]
            by = np.lexsort((dcol, drow, dist))  # distance first, then dr, then dc
            slots_per_row = 3 * width - 2
            delta = np.ascontiguousarray(drow[by] * slots_per_row + dcol[by], dtype=np.int64)
            sorted_cost = np.ascontiguousarray(self.cost_table[np.abs(drow[by]), np.abs(dcol[by])])
            cmax = float(np.abs(self.cost_table).max(initial=0.0))
            real = np.full((3 * height - 2, slots_per_row), -1, dtype=np.int32)
            real[height - 1 : 2 * height - 1, width - 1 : 2 * width - 1] = np.arange(n).reshape(
                height, width
            )
            real = real.ravel()
            rows, cols = np.divmod(np.arange(n, dtype=np.int64), width)
            pad = (rows + height - 1) * slots_per_row + (cols + width - 1)
            cbase = np.zeros(n, dtype=np.int64)
            if self.batch_kernel() is _dp_batch:  # per-row tables, from the offsets
                order = np.empty((n, n), dtype=_index_dtype(n))
                costs = np.empty((n, n))
                step = max(1, _SCAN_BUILD_ELEMENTS // delta.size)
                for lo in range(0, n, step):
                    scan = real[pad[lo : lo + step, None] + delta[None, :]]
                    inside = scan >= 0  # exactly n cells per row
                    order[lo : lo + step] = scan[inside].reshape(-1, n)
                    costs[lo : lo + step] = np.broadcast_to(sorted_cost, scan.shape)[
                        inside
                    ].reshape(-1, n)
                real, sorted_cost = order.ravel(), costs.ravel()
                pad = cbase = np.arange(n, dtype=np.int64) * n
                delta = np.arange(n, dtype=np.int64)
            self._tables = (delta, sorted_cost, cmax, real, pad, cbase)
        return self._tables

    def batch_kernel(self) -> Any:
        """The compiled kernel for this planner's scan tables (per-row or shared offsets).

        Its arguments are those :meth:`next_cells` passes; the environment's step calls it
        directly with tables it binds once per episode.
        """
        return _dp_batch if 12 * self.n_cells**2 <= SCAN_TABLE_LIMIT_BYTES else _dp_batch_offsets

    def _reference_choice(
        self, cur: int, mask: NDArray[np.bool_], cost: NDArray[np.float64]
    ) -> int | None:
        """The choice of the numpy reference DP (inputs already validated)."""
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
            nxt = _argmax_or_none(row + values[remaining])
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
        """The look-ahead without revisits (class docstring): its value and planned cells.

        Every first move ``j`` of ``A`` is rolled out at once: row ``j`` of the working
        arrays is the plan that starts with ``j``, extended ``h - 1`` times to its best cell
        not yet used (``-inf`` gains mark used cells; a plan with no cell left stops).
        """
        idx = np.flatnonzero(mask & (np.arange(mask.size) != cur))
        m = idx.size
        if m == 0:
            return 0.0, []
        top = self.transition_costs(cur, idx)[0] + cost[idx]
        value = top.copy()
        rows = np.arange(m)
        used = np.zeros((m, m), dtype=bool)
        used[rows, rows] = True
        pos = rows.copy()
        steps = [pos.copy()]
        sub = self._sub_gain(idx, cost) if m >= 2 else None
        for _ in range(min(self.horizon, m) - 1):
            assert sub is not None
            gain = np.where(used, -np.inf, sub[pos])
            best = gain.max(axis=1)
            tol = TIE_RTOL * np.maximum(1.0, np.abs(best))
            nxt = np.argmax(gain >= (best - tol)[:, None], axis=1)  # lowest index in tol
            value += best
            used[rows, nxt] = True
            pos = nxt
            steps.append(pos.copy())
        first = _argmax_or_none(value)
        assert first is not None  # every value is finite: m >= 1 and h >= 1
        return float(value[first]), [int(idx[step[first]]) for step in steps]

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


class DPMemo:
    """Per-robot DP tables that :meth:`DPPlanner.next_cells` reuses between moves.

    Attributes:
        values: ``(R, h, H*W)`` float64, ``V_0 .. V_(h-1)`` of each robot's last call.
        bound: ``(R, h)`` float64, ``max_j (l_j + V_k(j))`` over ``A`` (the pruning bound).
        bound_cell: ``(R, h)`` int64, a cell attaining it.
        links: ``(R, 4, h, H*W)`` int16 (int32 above 32767 cells): for each level, a
            maximiser of each row and, for each cell ``j``, the rows whose recorded
            maximiser is ``j`` (a linked list: head, next, previous).
        previous: ``(R, H*W)`` bool, the ``A`` of each robot's last call.
        valid: ``(R,)`` bool, whether a robot's tables are there to reuse.
        counters: int64 work counters summed over calls (see :data:`COUNTER_NAMES`).
        safe: Whether the kernel may run on the episode's costs (checked at the first call
            after :meth:`clear`).
    """

    def __init__(self, n_robots: int, horizon: int, n_cells: int) -> None:
        """Allocate empty tables for ``n_robots`` robots."""
        self.values = np.zeros((n_robots, horizon, n_cells))
        self.bound = np.zeros((n_robots, horizon))
        self.bound_cell = np.full((n_robots, horizon), -1, dtype=np.int64)
        self.links = np.full((n_robots, 4, horizon, n_cells), -1, dtype=_index_dtype(n_cells))
        self.previous = np.zeros((n_robots, n_cells), dtype=np.bool_)
        self.valid = np.zeros(n_robots, dtype=np.bool_)
        self.counters = np.zeros(N_COUNTERS, dtype=np.int64)
        self.safe: bool | None = None

    def clear(self) -> None:
        """Forget every robot's tables (a new episode: new costs, a full ``A``)."""
        self.valid[:] = False
        self.safe = None

    def work(self) -> dict[str, int]:
        """The work counters as a dict (see :data:`COUNTER_NAMES`)."""
        return dict(zip(COUNTER_NAMES, (int(c) for c in self.counters), strict=True))


#: Names of the kernel's work counters: planner calls; max-plus operations of the levels
#: as the dense DP on ``A`` performs them (``(h - 1) |A|^2`` per call); rows (states of a
#: level) the kernel computed; candidates it evaluated (one max-plus operation each); cells
#: it scanned (evaluated or skipped as visited).
COUNTER_NAMES: tuple[str, ...] = ("calls", "dense_ops", "rows", "ops", "scanned")
N_COUNTERS = len(COUNTER_NAMES)

# Rows of DPMemo.links.
_ARG, _HEAD, _NEXT, _PREV = 0, 1, 2, 3


def _index_dtype(n_cells: int) -> type:
    """The smallest signed integer type for cell indices (and -1): less memory to touch."""
    return np.int16 if n_cells < 2**15 else np.int32


def _dp_batch(
    delta, sorted_cost, cmax, real, pad, cbase, visited, local_cost, cells, robots, values,
    bound,
    bound_cell, links, previous, valid, reuse, move, out, counters,
):  # fmt: skip
    """The kernel of the module docstring for every robot of ``robots``; maybe move them.

    Robot ``r`` plans on ``A = ~visited[r]`` from ``cells[r]`` with the costs
    ``local_cost[r]``; ``out[q]`` receives the next cell of ``robots[q]`` (or -1), and with
    ``move`` the robot goes there (``cells``, ``visited``). ``out`` may be ``robots``
    itself: entry ``q`` is read before it is written. ``values`` (``(R, h, n)``),
    ``bound`` and ``bound_cell`` (``(R, h)``: ``max_j (l_j + V_k(j))`` over ``A`` and a
    cell attaining it), ``links`` (``(R, 4, h, n)``), ``previous`` (``(R, n)``) and
    ``valid`` (``(R,)``) are the robots' tables (:class:`DPMemo`); with ``reuse``, a robot's
    tables from its previous call are updated instead of rebuilt when its ``A`` only
    shrank: only rows whose recorded maximiser left ``A`` or changed value are scanned
    again. Everything is written out in one function, without calls or array views in the
    loops (numba would reference-count every array passed). The cells are scanned by
    distance: the ``t``-th cell from ``i`` is ``real[pad[i] + delta[t]]`` at the cost
    ``sorted_cost[cbase[i] + t]`` (see :meth:`DPPlanner.scan_tables`); ``-1`` marks an
    offset that leaves the region, skipped and not counted as scanned. The module-level
    constant ``_PER_ROW`` (frozen when numba compiles it) selects the layout: this function
    is compiled twice, as ``_dp_batch`` (per-row tables, ``delta`` unread, no skips: the
    former tables' loop) and ``_dp_batch_offsets`` (shared offsets).
    """
    n = visited.shape[1]
    n_off = delta.shape[0]
    horizon = values.shape[1]
    mask = np.empty(n, dtype=np.bool_)
    queued = np.zeros(n, dtype=np.bool_)
    work = np.empty(n, dtype=np.int64)
    dirty = np.empty(n, dtype=np.int64)
    for q in range(robots.shape[0]):
        r = robots[q]
        # A, its size, the cells that left it since the last call, the scale of the costs.
        m = 0
        n_removed = 0
        subset = reuse and valid[r]
        lmax = 0.0
        for j in range(n):
            lmax = max(lmax, abs(local_cost[r, j]))
            inside = not visited[r, j]
            mask[j] = inside
            if inside:
                m += 1
                if not previous[r, j]:
                    subset = False  # A gained a cell: the old tables say nothing about it
            elif previous[r, j]:
                dirty[n_removed] = j
                n_removed += 1
        counters[0] += 1
        if m >= 2:
            counters[1] += (horizon - 1) * m * m
        # |l_j| + |V_k(j)| <= lmax + h (cmax + lmax): the margin covers rounding many times.
        margin = 1e-10 * (1.0 + cmax + lmax + horizon * (cmax + lmax))
        fresh = m < 2 or not subset
        if fresh:
            gmax = -np.inf
            gcell = -1
            for j in range(n):
                if mask[j] and local_cost[r, j] + 0.0 > gmax:
                    gmax = local_cost[r, j] + 0.0
                    gcell = j
            for k in range(horizon):
                bound[r, k] = gmax  # V = 0 at every level when fewer than two cells are left
                bound_cell[r, k] = gcell
                for j in range(n):
                    values[r, k, j] = 0.0
                    links[r, _HEAD, k, j] = -1
                    links[r, _ARG, k, j] = -1
        else:
            _refresh_bound(r, 0, mask, local_cost, values, bound, bound_cell)
            # Rows of removed cells are no states any more: off their maximisers' lists.
            for d in range(n_removed):
                i = dirty[d]
                for k in range(1, horizon):
                    a = links[r, _ARG, k, i]
                    if a >= 0:
                        _unlink(links, r, k, i, a)
                        links[r, _ARG, k, i] = -1
        n_dirty = n_removed  # dirty[:n_dirty]: removed cells, then cells whose V changed
        for k in range(1, horizon if m >= 2 else 1):
            n_work = 0
            if fresh:  # every row of A
                for j in range(n):
                    if mask[j]:
                        work[n_work] = j
                        n_work += 1
            else:  # the rows whose maximiser is dirty (removed cells stay dirty)
                for d in range(n_dirty):
                    i = links[r, _HEAD, k, dirty[d]]
                    while i >= 0:
                        if not queued[i]:
                            queued[i] = True
                            work[n_work] = i
                            n_work += 1
                        i = links[r, _NEXT, k, i]
            limit = bound[r, k - 1] + margin
            gmax = -np.inf
            gcell = -1
            n_dirty = n_removed
            for w in range(n_work):
                i = work[w]
                queued[i] = False
                # Row i: max over j in A, j != i, of (c_ij + l_j) + V_(k-1)(j), scanning by
                # distance until c + limit (a bound of every value left) is below the best.
                best = -np.inf
                arg = -1
                evaluated = 0
                scanned = 0
                slot = pad[i]
                base = cbase[i]
                t = 1  # offset 0 is i itself (distance 0)
                while t < n_off:
                    # The costs only fall along the offsets: a break on an offset outside
                    # the region is the break on the next cell inside it.
                    c = sorted_cost[base + t]
                    if c + limit < best:
                        break
                    if _PER_ROW:
                        j = real[slot + t]  # every row holds exactly the region's cells
                    else:
                        j = real[slot + delta[t]]
                        if j < 0:
                            t += 1
                            continue
                    if mask[j]:
                        evaluated += 1
                        x = (c + local_cost[r, j]) + values[r, k - 1, j]
                        if x > best:
                            best = x
                            arg = j
                    scanned += 1
                    t += 1
                counters[2] += 1
                counters[3] += evaluated
                counters[4] += scanned
                old = values[r, k, i]
                values[r, k, i] = best
                a = links[r, _ARG, k, i]
                if arg != a:  # move row i to the list of its new maximiser
                    if a >= 0:
                        _unlink(links, r, k, i, a)
                    links[r, _ARG, k, i] = arg
                    head = links[r, _HEAD, k, arg]
                    links[r, _NEXT, k, i] = head
                    links[r, _PREV, k, i] = -1
                    if head >= 0:
                        links[r, _PREV, k, head] = i
                    links[r, _HEAD, k, arg] = i
                if fresh:
                    if local_cost[r, i] + best > gmax:
                        gmax = local_cost[r, i] + best
                        gcell = i
                elif best != old:
                    dirty[n_dirty] = i
                    n_dirty += 1
            if fresh:
                bound[r, k] = gmax
                bound_cell[r, k] = gcell
            else:
                _refresh_bound(r, k, mask, local_cost, values, bound, bound_cell)
        for j in range(n):
            previous[r, j] = mask[j]
        valid[r] = True
        # The choice: the reference's tolerant arg-max of (c_cur,j + l_j) + V_(h-1)(j), over
        # the cells by distance from cur until none can reach the tie threshold.
        cur = cells[r]
        slot = pad[cur]
        base = cbase[cur]
        last = horizon - 1
        limit = bound[r, last] + margin
        best = -np.inf
        threshold = -np.inf
        n_seen = 0
        t = 1
        while t < n_off and m > 0:
            c = sorted_cost[base + t]
            if c + limit < threshold:
                break
            if _PER_ROW:
                j = real[slot + t]
            else:
                j = real[slot + delta[t]]
                if j < 0:
                    t += 1
                    continue
            if mask[j]:
                x = (c + local_cost[r, j]) + values[r, last, j]
                if x >= threshold:
                    work[n_seen] = t  # a candidate for the tie: kept by its scan position
                    n_seen += 1
                    if x > best:
                        best = x
                        threshold = best - TIE_RTOL * max(1.0, abs(best))
            t += 1
        choice = -1
        if best > -np.inf:
            choice = n
            for w in range(n_seen):
                t = work[w]
                j = real[slot + delta[t]]
                x = (sorted_cost[base + t] + local_cost[r, j]) + values[r, last, j]
                if j < choice and x >= threshold:
                    choice = j
        out[q] = choice
        if move and choice >= 0:
            cells[r] = choice
            visited[r, choice] = True


def _unlink(links, r, k, i, a):
    """Take row ``i`` off the doubly linked list of its maximiser ``a`` (level ``k``)."""
    before = links[r, _PREV, k, i]
    after = links[r, _NEXT, k, i]
    if before >= 0:
        links[r, _NEXT, k, before] = after
    else:
        links[r, _HEAD, k, a] = after
    if after >= 0:
        links[r, _PREV, k, after] = before


def _refresh_bound(r, k, mask, local_cost, values, bound, bound_cell):
    """Keep ``bound[r, k]`` exact after an update of level ``k``.

    Values only decrease, so the bound stays valid; it is still exact if the cell that
    attained it is in ``A`` with the same value. Otherwise it is recomputed (``O(n)``).
    """
    j = bound_cell[r, k]
    if j >= 0 and mask[j] and local_cost[r, j] + values[r, k, j] == bound[r, k]:
        return
    gmax = -np.inf
    gcell = -1
    for j in range(mask.shape[0]):
        if mask[j] and local_cost[r, j] + values[r, k, j] > gmax:
            gmax = local_cost[r, j] + values[r, k, j]
            gcell = j
    bound[r, k] = gmax
    bound_cell[r, k] = gcell


#: The scan layout :func:`_dp_batch` is compiled for (see its docstring).
_PER_ROW = True


def _layout_variant(per_row: bool) -> Any:
    """A copy of :func:`_dp_batch` that reads ``_PER_ROW = per_row`` (the kernel's layout)."""
    name = "_dp_batch" if per_row else "_dp_batch_offsets"
    scope = dict(globals())
    scope["_PER_ROW"] = per_row
    fn = types.FunctionType(_dp_batch.__code__, scope, name)
    fn.__qualname__ = name  # numba's cache keys on it: one cache entry per layout
    fn.__doc__ = _dp_batch.__doc__
    return fn


if _numba is not None:
    _unlink = _numba.njit(cache=True, nogil=True, inline="always")(_unlink)
    _refresh_bound = _numba.njit(cache=True, nogil=True, inline="always")(_refresh_bound)
    _dp_batch_offsets = _numba.njit(cache=True, nogil=True)(_layout_variant(False))
    _dp_batch = _numba.njit(cache=True, nogil=True)(_layout_variant(True))
else:  # pragma: no cover - numba is a core dependency
    _dp_batch_offsets = _layout_variant(False)

#: Whether the compiled DP kernel is available (numba installed).
HAVE_KERNEL: bool = _numba is not None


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


#: Bytes per pair of cells of the look-ahead without revisits: its ``|A| x |A|`` gains,
#: the masked gains of a step, the used flags and the comparison.
DISTINCT_BYTES_PER_PAIR = 26


def check_distinct_memory(n_cells: int, revisits: bool) -> None:
    """Refuse ``revisits=False`` on a region whose rollout's tables exceed the memory limit.

    The greedy-distinct rollout holds about :data:`DISTINCT_BYTES_PER_PAIR` bytes per pair
    of cells of a region (it is not blocked like the recursion with revisits).

    Raises:
        ValueError: Naming ``revisits``, the region's cells and the estimate.
    """
    need = DISTINCT_BYTES_PER_PAIR * n_cells * n_cells
    if not revisits and need > MEMORY_LIMIT_BYTES:
        raise fail(
            "revisits",
            revisits,
            f"True on a region of {n_cells} cells: the look-ahead without revisits needs "
            f"about {need / 2**30:.3g} GiB, over {MEMORY_LIMIT_BYTES / 2**30:g} GiB",
        )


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


def _argmax_or_none(row: NDArray[np.float64]) -> int | None:
    """Lowest index whose value ties the maximum of ``row``; ``None`` if all are ``-inf``.

    Values within ``TIE_RTOL * max(1, |max|)`` of the maximum count as tied.
    """
    best = float(np.max(row))
    if best == -np.inf:
        return None
    tolerance = TIE_RTOL * max(1.0, abs(best))
    return int(np.flatnonzero(row >= best - tolerance)[0])
