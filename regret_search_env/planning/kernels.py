"""The compiled DP kernel of :class:`~regret_search_env.planning.dp.DPPlanner` (numba).

Level ``k`` of the DP is a max-plus matrix-vector product on ``A``:
``V_k(i) = max_j [(c_ij + l_j) + V_(k-1)(j)]``, ``O(|A|^2)`` per level. The kernel evaluates
exactly the same floating-point expression for every candidate it looks at, and a maximum is
exact whatever the order of evaluation, so it only has to make sure it never skips the
maximiser. It does so with two exact devices:

* **Pruning by distance.** Each row scans the cells in order of distance from ``i`` (a
  table built once per region, :func:`scan_tables`). As ``kappa <= 0``, every cell not yet
  scanned has ``c_ij <= c`` (the current distance's cost), so its value is at most
  ``c + max_j (l_j + V_(k-1)(j))``; once that bound, padded by a margin ``1e-10`` times the
  magnitudes involved (rounding is below ``1e-15`` of them), falls below the best value
  found, the row is done. Most rows stop after the nearest few cells.
* **Reuse between moves.** Between two calls for the same robot ``A`` only loses cells
  and ``l`` is unchanged, so every ``V_k`` can only decrease (floating-point addition is
  monotone). A row whose recorded maximiser is still in ``A`` with an unchanged
  ``V_(k-1)`` therefore keeps its value exactly; only the other rows are scanned again.

The final choice is the same tolerant arg-max as the numpy reference
(:data:`~regret_search_env.planning.api.TIE_RTOL`, lowest index). Tests compare the kernel
with the reference on many random regions, ties included, and the whole environment with
and without it. The per-robot tables the kernel keeps between moves are a :class:`DPMemo`.
"""

from __future__ import annotations

import types
from typing import Any

import numpy as np
from numpy.typing import NDArray

from regret_search_env.planning.api import TIE_RTOL

try:  # without numba the DP planner falls back to the numpy reference
    import numba as _numba
except ImportError:  # pragma: no cover - numba is a core dependency
    _numba = None

__all__ = [
    "COUNTER_NAMES",
    "HAVE_KERNEL",
    "N_COUNTERS",
    "SCAN_TABLE_LIMIT_BYTES",
    "DPMemo",
    "batch_kernel_for",
    "dp_batch",
    "dp_batch_offsets",
    "index_dtype",
    "per_row_tables",
    "scan_tables",
]

#: Largest per-row scan tables the kernel keeps (a cell order and its costs for every row,
#: ``12 (H W)^2`` bytes: regions up to about 48 x 48 cells). They scan a little faster than
#: the shared offsets, which bigger regions use (``O(H W)``): see
#: :func:`scan_tables`. Both give the same order and the same floats.
SCAN_TABLE_LIMIT_BYTES = 64 * 2**20

#: Offsets of the rows handled at once while the per-row tables are built (about 20 bytes
#: of temporaries each: 20 MiB at most).
_SCAN_BUILD_ELEMENTS = 2**20


class DPMemo:
    """Per-robot DP tables that the kernel reuses between moves.

    :meth:`~regret_search_env.planning.dp.DPPlanner.next_cells` takes one as ``memo``.

    Attributes:
        values: ``(R, H*W, h)`` float64, ``V_0 .. V_(h-1)`` of each robot's last call (the
            levels of a cell side by side: a row's scan and its updates, level after
            level, touch the same few cache lines).
        bound: ``(R, h)`` float64, ``max_j (l_j + V_k(j))`` over ``A`` (the pruning bound).
        bound_cell: ``(R, h)`` int64, a cell attaining it.
        links: ``(R, H*W, 4, h)`` int8 (int16 from 128 cells, int32 above 32767): for each level, a
            maximiser of each row and, for each cell ``j``, the rows whose recorded
            maximiser is ``j`` (a linked list: head, next, previous).
        previous: ``(R, H*W)`` bool, the ``A`` of each robot's last call.
        valid: ``(R,)`` bool, whether a robot's tables are there to reuse.
        scale: ``(R,)`` float64, ``max_j |l_j|`` of each robot's costs, computed by its
            first call after :meth:`clear` (the costs do not change between calls).
        counters: int64 work counters summed over calls (see :data:`COUNTER_NAMES`).
        safe: Whether the kernel may run on the episode's costs (checked at the first call
            after :meth:`clear`).
    """

    def __init__(self, n_robots: int, horizon: int, n_cells: int) -> None:
        """Allocate empty tables for ``n_robots`` robots."""
        self.values = np.zeros((n_robots, n_cells, horizon))
        self.bound = np.zeros((n_robots, horizon))
        self.bound_cell = np.full((n_robots, horizon), -1, dtype=np.int64)
        self.links = np.full((n_robots, n_cells, 4, horizon), -1, dtype=index_dtype(n_cells))
        self.previous = np.zeros((n_robots, n_cells), dtype=np.bool_)
        self.valid = np.zeros(n_robots, dtype=np.bool_)
        self.scale = np.zeros(n_robots)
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


def index_dtype(n_cells: int) -> type:
    """The smallest signed integer type for cell indices (and -1): less memory to touch."""
    if n_cells < 2**7:
        return np.int8
    return np.int16 if n_cells < 2**15 else np.int32


def dp_batch(
    delta, sorted_cost, cmax, real, pad, cbase, visited, local_cost, cells, robots, values,
    bound,
    bound_cell, links, previous, valid, scale, reuse, move, out, counters,
):  # fmt: skip
    """The kernel of the module docstring for every robot of ``robots``; maybe move them.

    Robot ``r`` plans on ``A = ~visited[r]`` from ``cells[r]`` with the costs
    ``local_cost[r]``; ``out[q]`` receives the next cell of ``robots[q]`` (or -1), and with
    ``move`` the robot goes there (``cells``, ``visited``). ``out`` may be ``robots``
    itself: entry ``q`` is read before it is written. ``values`` (``(R, n, h)``),
    ``bound`` and ``bound_cell`` (``(R, h)``: ``max_j (l_j + V_k(j))`` over ``A`` and a
    cell attaining it), ``links`` (``(R, n, 4, h)``), ``previous`` (``(R, n)``), ``valid``
    and ``scale`` (``(R,)``) are the robots' tables (:class:`DPMemo`); with ``reuse``, a robot's
    tables from its previous call are updated instead of rebuilt when its ``A`` only
    shrank: only rows whose recorded maximiser left ``A`` or changed value are scanned
    again. Everything is written out in one function, without calls or array views in the
    loops (numba would reference-count every array passed). The cells are scanned by
    distance: the ``t``-th cell from ``i`` is ``real[pad[i] + delta[t]]`` at the cost
    ``sorted_cost[cbase[i] + t]`` (see :func:`scan_tables`); ``-1`` marks an
    offset that leaves the region, skipped and not counted as scanned. The module-level
    constant ``_PER_ROW`` (frozen when numba compiles it) selects the layout: this function
    is compiled twice, as ``dp_batch`` (per-row tables, ``delta`` unread, no skips) and
    ``dp_batch_offsets`` (shared offsets).
    """
    n = visited.shape[1]
    n_off = delta.shape[0]
    horizon = values.shape[2]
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
        for j in range(n):
            inside = not visited[r, j]
            mask[j] = inside
            if inside:
                m += 1
                if not previous[r, j]:
                    subset = False  # A gained a cell: the previous tables say nothing about it
            elif previous[r, j]:
                dirty[n_removed] = j
                n_removed += 1
        counters[0] += 1
        if m >= 2:
            counters[1] += (horizon - 1) * m * m
        fresh = m < 2 or not subset
        if fresh:  # the tables are rebuilt: so is the scale of the costs
            lmax = 0.0
            for j in range(n):
                lmax = max(lmax, abs(local_cost[r, j]))
            scale[r] = lmax
        else:  # the costs are those the tables were built with
            lmax = scale[r]
        # |l_j| + |V_k(j)| <= lmax + h (cmax + lmax): the margin covers rounding many times.
        margin = 1e-10 * (1.0 + cmax + lmax + horizon * (cmax + lmax))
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
                for k in range(horizon):
                    values[r, j, k] = 0.0
                    links[r, j, _HEAD, k] = -1
                    links[r, j, _ARG, k] = -1
        else:
            _refresh_bound(r, 0, mask, local_cost, values, bound, bound_cell)
            # Rows of removed cells are not states of A: off their maximisers' lists.
            for d in range(n_removed):
                i = dirty[d]
                for k in range(1, horizon):
                    a = links[r, i, _ARG, k]
                    if a >= 0:
                        _unlink(links, r, k, i, a)
                        links[r, i, _ARG, k] = -1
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
                    i = links[r, dirty[d], _HEAD, k]
                    while i >= 0:
                        if not queued[i]:
                            queued[i] = True
                            work[n_work] = i
                            n_work += 1
                        i = links[r, i, _NEXT, k]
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
                        x = (c + local_cost[r, j]) + values[r, j, k - 1]
                        if x > best:
                            best = x
                            arg = j
                    scanned += 1
                    t += 1
                counters[2] += 1
                counters[3] += evaluated
                counters[4] += scanned
                old = values[r, i, k]
                values[r, i, k] = best
                a = links[r, i, _ARG, k]
                if arg != a:  # move row i to the list of its new maximiser
                    if a >= 0:
                        _unlink(links, r, k, i, a)
                    links[r, i, _ARG, k] = arg
                    head = links[r, arg, _HEAD, k]
                    links[r, i, _NEXT, k] = head
                    links[r, i, _PREV, k] = -1
                    if head >= 0:
                        links[r, head, _PREV, k] = i
                    links[r, arg, _HEAD, k] = i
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
                x = (c + local_cost[r, j]) + values[r, j, last]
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
                x = (sorted_cost[base + t] + local_cost[r, j]) + values[r, j, last]
                if j < choice and x >= threshold:
                    choice = j
        out[q] = choice
        if move and choice >= 0:
            cells[r] = choice
            visited[r, choice] = True


def _unlink(links, r, k, i, a):
    """Take row ``i`` off the doubly linked list of its maximiser ``a`` (level ``k``)."""
    before = links[r, i, _PREV, k]
    after = links[r, i, _NEXT, k]
    if before >= 0:
        links[r, before, _NEXT, k] = after
    else:
        links[r, a, _HEAD, k] = after
    if after >= 0:
        links[r, after, _PREV, k] = before


def _refresh_bound(r, k, mask, local_cost, values, bound, bound_cell):
    """Keep ``bound[r, k]`` exact after an update of level ``k``.

    Values only decrease, so the bound stays valid; it is still exact if the cell that
    attained it is in ``A`` with the same value. Otherwise it is recomputed (``O(n)``).
    """
    j = bound_cell[r, k]
    if j >= 0 and mask[j] and local_cost[r, j] + values[r, j, k] == bound[r, k]:
        return
    gmax = -np.inf
    gcell = -1
    for j in range(mask.shape[0]):
        if mask[j] and local_cost[r, j] + values[r, j, k] > gmax:
            gmax = local_cost[r, j] + values[r, j, k]
            gcell = j
    bound[r, k] = gmax
    bound_cell[r, k] = gcell


#: The scan layout :func:`dp_batch` is compiled for (see its docstring).
_PER_ROW = True


def _layout_variant(per_row: bool) -> Any:
    """A copy of :func:`dp_batch` that reads ``_PER_ROW = per_row`` (the kernel's layout)."""
    name = "dp_batch" if per_row else "dp_batch_offsets"
    scope = dict(globals())
    scope["_PER_ROW"] = per_row
    fn = types.FunctionType(dp_batch.__code__, scope, name)
    fn.__qualname__ = name  # numba's cache keys on it: one cache entry per layout
    fn.__doc__ = dp_batch.__doc__
    return fn


if _numba is not None:
    _unlink = _numba.njit(cache=True, nogil=True, inline="always")(_unlink)
    _refresh_bound = _numba.njit(cache=True, nogil=True, inline="always")(_refresh_bound)
    dp_batch_offsets = _numba.njit(cache=True, nogil=True)(_layout_variant(False))
    dp_batch = _numba.njit(cache=True, nogil=True)(_layout_variant(True))
else:  # pragma: no cover - numba is a core dependency
    dp_batch_offsets = _layout_variant(False)

#: Whether the compiled DP kernel is available (numba installed).
HAVE_KERNEL: bool = _numba is not None


def per_row_tables(n_cells: int) -> bool:
    """Whether a region of ``n_cells`` cells gets per-row scan tables, not shared offsets.

    Per-row tables take ``12 (H W)^2`` bytes, at most :data:`SCAN_TABLE_LIMIT_BYTES`.
    """
    return 12 * n_cells**2 <= SCAN_TABLE_LIMIT_BYTES


def batch_kernel_for(n_cells: int) -> Any:
    """The compiled kernel for a region's scan tables (per-row or shared offsets)."""
    return dp_batch if per_row_tables(n_cells) else dp_batch_offsets


def scan_tables(
    region_shape: tuple[int, int],
    distance_table: NDArray[np.float64],
    cost_table: NDArray[np.float64],
) -> tuple[Any, ...]:
    """The kernel's tables: the cells by distance from each cell, their ``c``, ``max |c|``.

    The order from cell ``i`` is that of a stable sort of row ``i`` of the full distance
    matrix (the other cells by distance, ties by index), and the costs are the floats of
    ``cost_table`` (``c_ij = cost_table[|dr|, |dc|]``). It is built from every offset
    ``(dr, dc)`` with ``|dr| < H`` and ``|dc| < W`` sorted by distance, ties by ``(dr, dc)``
    (a cell's index grows with ``(dr, dc)`` in lexicographic order), skipping the offsets
    that leave the region. Offset 0 is ``(0, 0)``, the cell itself. The kernel reads the
    ``t``-th cell from ``i`` as ``real[pad[i] + delta[t]]`` (``-1``: outside the region,
    skipped) at the cost ``sorted_cost[cbase[i] + t]``, which serves two layouts:

    * shared offsets, ``O(H W)`` memory: the region sits in a padded grid of
      ``(3H - 2) x (3W - 2)`` slots (``H - 1`` rows and ``W - 1`` columns on each side),
      ``real`` maps a slot to its cell (``-1`` in the padding), ``pad[i]`` is cell
      ``i``'s slot, ``delta[t]`` the ``t``-th offset in slots and ``cbase`` is 0: one
      table of costs for every row;
    * per-row tables, when :func:`per_row_tables` says they fit: ``real`` holds each row's
      order (``H W`` cells, none outside), ``pad[i] = cbase[i] = i H W``, ``delta[t] = t``;
      scanned without skips.

    Args:
        region_shape: ``(H, W)``.
        distance_table: The ``(H, W)`` distances by offset (``distance_table``).
        cost_table: The ``(H, W)`` transition costs by offset.

    Returns:
        ``(delta, sorted_cost, cmax, real, pad, cbase)``.
    """
    height, width = region_shape
    n = height * width
    drow, dcol = np.meshgrid(
        np.arange(1 - height, height), np.arange(1 - width, width), indexing="ij"
    )
    drow, dcol = drow.ravel(), dcol.ravel()
    dist = distance_table[np.abs(drow), np.abs(dcol)]
    by = np.lexsort((dcol, drow, dist))  # distance first, then dr, then dc
    slots_per_row = 3 * width - 2
    delta = np.ascontiguousarray(drow[by] * slots_per_row + dcol[by], dtype=np.int64)
    sorted_cost = np.ascontiguousarray(cost_table[np.abs(drow[by]), np.abs(dcol[by])])
    cmax = float(np.abs(cost_table).max(initial=0.0))
    real = np.full((3 * height - 2, slots_per_row), -1, dtype=np.int32)
    real[height - 1 : 2 * height - 1, width - 1 : 2 * width - 1] = np.arange(n).reshape(
        height, width
    )
    real = real.ravel()
    rows, cols = np.divmod(np.arange(n, dtype=np.int64), width)
    pad = (rows + height - 1) * slots_per_row + (cols + width - 1)
    cbase = np.zeros(n, dtype=np.int64)
    if per_row_tables(n):  # per-row tables, from the offsets
        order = np.empty((n, n), dtype=index_dtype(n))
        costs = np.empty((n, n))
        step = max(1, _SCAN_BUILD_ELEMENTS // delta.size)
        for lo in range(0, n, step):
            scan = real[pad[lo : lo + step, None] + delta[None, :]]
            inside = scan >= 0  # exactly n cells per row
            order[lo : lo + step] = scan[inside].reshape(-1, n)
            costs[lo : lo + step] = np.broadcast_to(sorted_cost, scan.shape)[inside].reshape(-1, n)
        real, sorted_cost = order.ravel(), costs.ravel()
        pad = cbase = np.arange(n, dtype=np.int64) * n
        delta = np.arange(n, dtype=np.int64)
    return (delta, sorted_cost, cmax, real, pad, cbase)
