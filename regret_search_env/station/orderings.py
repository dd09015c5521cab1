"""The station's ordering methods, each from a net-advantage matrix (docs/model.md section 5).

``e[r, n - 1]`` is robot ``r``'s net advantage at position ``n``; each method returns the
line (robot indices, position 1 first). :func:`regret_search_env.station.order_from_matrix`
dispatches to them.

The structure behind ``"sorted"``. Both models (in their separable form, see
:mod:`regret_search_env.decision.models`) have the form
``e(p_r, c_H(n)) = B_n - x_r D_n`` with ``x_r`` non-decreasing in ``p_r`` and ``D_n > 0``:
expected value with ``x_r = p_r``, ``D_n = |c_w|``; regret with ``x_r = w(p_r)``,
``B_n = Q((c_H(n) - c_w) / c_range)`` and ``D_n = B_n - Q(c_H(n) / c_range)``. For a line of
length ``M`` the sum of the ``B_n`` is fixed, so ``G`` is largest when ``sum x_r D_n`` is
smallest: by the rearrangement inequality the kept robots are the ``M`` with the lowest ``p``
(lowest ``x``; replacing a kept robot by one with a lower ``x`` never hurts, as ``D_n > 0``)
and the lowest ``x`` stands where ``D_n`` is largest. Because ``Q`` is odd with ``Q'`` even
and growing in ``|D|``, ``D_n`` only depends on, and grows with, ``|c_H(n) - c_w / 2|``; so
``D_n`` falls along the line until ``c_H(n)`` passes ``c_w / 2`` and rises after it, and the
optimal line is Λ-shaped in ``p``: ascending up to that threshold, descending after it. Which
robots stand before and which after the threshold is *not* a split of the sorted ``p`` at one
place: the two branches interleave by ``D_n`` (the lowest ``p`` goes to whichever end of the
line is farther from ``c_w / 2``). Finally the best value ``G(M)`` of a line of length ``M``
is the value of a maximum-weight matching of size ``M`` (Theorem 1 packs it into positions
``1..M``), hence concave in ``M``, so the length is found by bisection on the sign of
``G(M) - G(M - 1)``. The method relies on this structure and is refused for other models;
it reads the order of the ``D_n`` off ``e`` itself, so it stays exact where the saturation of
``Q`` (:data:`~regret_search_env.decision.SINH_ARGUMENT_CAP`) bends the Λ shape.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from regret_search_env.station.kernels import (
    canonical_ties_kernel,
    matrix_order_kernel,
    optimal_finish_kernel,
    optimal_prepare_kernel,
)
from regret_search_env.station.ties import (
    TIE_RTOL,
    canonical_ties_reference,
    key_order,
    pick_best,
    rank_tolerant,
    usable_tolerance,
)


def order_compiled(e: NDArray[np.float64], p: NDArray[np.float64], method: str) -> list[int] | None:
    """``"paper"`` or ``"fifo"``'s line by the compiled kernel, or ``None`` (numpy serves).

    :func:`~regret_search_env.station.kernels.matrix_order_kernel` runs the rules of
    :func:`order_paper` and :func:`order_fifo` (their numpy references, which serve when
    this returns ``None``: numba missing, arrays other than a float64 matrix and vector of
    matching size, or, for ``"paper"``, a NaN or an infinity in ``e`` or ``p``, whose
    ordering the kernel's comparisons do not mimic; ``"fifo"`` only compares ``e > 0``).
    """
    n = p.shape[0]
    if (
        matrix_order_kernel is None
        or e.dtype != np.float64
        or p.dtype != np.float64
        or e.ndim != 2
        or p.ndim != 1
        or e.shape[0] != n
    ):
        return None
    # "fifo" only asks e > 0, which a NaN fails in both; "paper" needs finite values.
    if method == "paper" and not (np.isfinite(e).all() and np.isfinite(p).all()):
        return None
    out = np.empty(n, dtype=np.int64)
    size = matrix_order_kernel(0 if method == "paper" else 1, e, p, out)
    return out[:size].tolist()


def order_paper(e: NDArray[np.float64], p: NDArray[np.float64]) -> list[int]:
    """Algorithm 1 of the paper, with its length rule repaired (docs/model.md section 5).

    Read literally, the paper's loop ``M <- M + 1`` while ``M < N_q`` (``N_q`` the robots
    still willing at ``M``) steps past the last length anyone accepts and then rejects every
    robot. As in the authors' later code we search from the top:

    1. ``M`` is the largest ``m`` (0 if none) such that at least ``m`` robots have
       ``e(m) > 0``;
    2. keep the ``M`` robots with the largest ``e(M)`` (ties: lower ``p``, lower index);
    3. for ``n = M`` down to 1, put at position ``n`` the kept robot with the largest
       ``e(n + 1) - e(n)`` (``e(M + 1) := 0``, option R as the reference).
    """
    n = p.size
    willing = (e > 0.0).sum(axis=0)  # willing[m - 1] = robots with e(m) > 0
    # e may hold fewer columns than robots when no robot is willing beyond them (the
    # environment cuts them off); for the full matrix e.shape[1] == n.
    ok = np.flatnonzero(willing >= np.arange(1, e.shape[1] + 1))
    m = int(ok[-1]) + 1 if ok.size else 0
    if m == 0:
        return []
    robots = np.arange(n, dtype=np.int64)
    col = e[:, m - 1]
    # Step 2 with a tolerant tie rule: rank by value, then p, then index.
    kept = rank_tolerant(col, robots, p)[:m]
    line = [0] * m
    cands = np.asarray(kept, dtype=np.int64)
    for pos in range(m, 0, -1):
        nxt = e[cands, pos] if pos < m else np.zeros(cands.size)
        i = pick_best(nxt - e[cands, pos - 1], cands, p)
        line[pos - 1] = int(cands[i])
        cands = np.delete(cands, i)
    return line


def order_optimal(e: NDArray[np.float64], p: NDArray[np.float64]) -> list[int]:
    """Exact maximiser of ``G`` as a rectangular linear assignment (docs/model.md section 5).

    See :func:`.assign_optimal`. By Theorem 1 the optimum fills positions ``1..M`` without
    gaps; we compact the positions anyway, which can only help, and then canonicalise ties
    (module docstring). Short lines take the compiled twin of this path instead
    (:func:`.order_optimal_compiled`); this one is its reference and serves long lines.
    """
    n = p.size
    assigned = assign_optimal(e)
    # e may hold fewer columns than robots (see order_paper): clip the rejected robots'
    # slot N to a column that exists; their entry is masked by assigned < n anyway.
    last = e.shape[1] - 1
    keep = (assigned < n) & (e[np.arange(n), np.minimum(assigned, last)] > 0.0)
    kept = np.flatnonzero(keep)
    line = kept[np.argsort(assigned[kept], kind="stable")]
    line = canonical_ties(e, p, line)
    return [int(r) for r in line]


def assign_optimal(e: NDArray[np.float64]) -> NDArray[np.int64]:
    """Raw optimal assignment: each robot's 0-based position, or ``N`` if rejected.

    Maximises ``sum e[r, pos(r)]`` over partial matchings of robots to positions (a rejected
    robot adds 0) with :func:`scipy.optimize.linear_sum_assignment`. A partial matching is a
    full assignment of the positions on ``max(e, 0)``: a robot matched where ``e <= 0`` is
    rejected, which changes no value. This is the same optimum as robots x (positions + one
    zero-valued reject slot per robot), on a matrix half as wide, which the solver handles
    several times faster. Only robots willing at position 1 can gain anywhere (rows
    decrease, Theorem 1), and no position beyond the last one at which some robot is still
    willing can be used, so the problem is first cut down to those rows and columns.
    """
    n = e.shape[0]
    assigned = np.full(n, n, dtype=np.int64)
    cand = np.flatnonzero(e[:, 0] > 0.0)
    k = cand.size
    if k == 0:
        return assigned
    sub = e[cand]
    cols = min(int((sub > 0.0).any(axis=0).sum()), k)  # rows decrease: willing columns lead
    value = np.maximum(sub[:, :cols], 0.0)
    from scipy.optimize import linear_sum_assignment  # here: scipy.optimize costs 0.15 s to import

    rows, slots = linear_sum_assignment(value, maximize=True)
    served = value[rows, slots] > 0.0
    assigned[cand[rows[served]]] = slots[served]
    return assigned


def canonical_ties(
    e: NDArray[np.float64],
    p: NDArray[np.float64],
    line: NDArray[np.int64],
    tol: float | None = None,
) -> NDArray[np.int64]:
    """Apply the documented tie rule to an optimal line without changing ``G`` (beyond noise).

    The station's one tie pass (see
    :func:`~regret_search_env.station.ties.canonical_ties_reference` for the rule and why
    the ties are real): :func:`~regret_search_env.station.kernels.canonical_ties_kernel`,
    or its numpy reference without numba, for float64 input other than float64, or when a
    ``p`` is not finite (the kernel's comparisons do not order a NaN as numpy's sort does).
    ``tol`` defaults to :func:`~regret_search_env.station.ties.usable_tolerance` of ``e``.
    """
    tol = usable_tolerance(e) if tol is None else tol  # "sorted" passes the same value
    if (
        canonical_ties_kernel is None
        or e.dtype != np.float64
        or p.dtype != np.float64
        or not np.isfinite(p).all()
    ):
        return canonical_ties_reference(e, p, line, tol)
    n, m = p.size, line.size
    buffer = np.empty(n, dtype=np.int64)
    buffer[:m] = line
    where = np.full(n, -1, dtype=np.int64)  # position of each robot, -1 if rejected
    where[line] = np.arange(m)
    m = canonical_ties_kernel(e, p, buffer, where, m, float(tol))
    return buffer[:m].copy()


# -- "optimal" on short lines, compiled ------------------------------------------------------
#: Lines of at most this many robots take the compiled ``"optimal"`` path
#: (:func:`.order_optimal_compiled`); longer ones, and 0 here, the numpy one. At most 128:
#: :func:`.line_sum_kernel` reproduces numpy's sum of up to 128 terms only.
COMPILED_LINE = 64


def order_optimal_compiled(
    e: NDArray[np.float64], p: NDArray[np.float64]
) -> tuple[NDArray[np.int64], NDArray[np.int64], float] | None:
    """``"optimal"``'s line, rejected robots and ``G`` for a short line, or ``None``.

    The same computation as :func:`.order_optimal` and :func:`.line_order`, bit for bit (a
    test compares them), with everything but the assignment compiled: on the station's
    lines of a few robots numpy's per-call overhead (some fifty calls) costs tens of times
    more than :func:`scipy.optimize.linear_sum_assignment` itself. ``None`` (use the numpy path)
    when numba is missing, the line is long, the arrays are not the float64 matrix and
    vector the kernels expect, or ``e`` or ``p`` hold a NaN or an infinity (whose
    propagation through numpy's reductions the kernels do not mimic).
    """
    n = p.shape[0]
    if (
        optimal_prepare_kernel is None
        or n > COMPILED_LINE
        or e.dtype != np.float64
        or p.dtype != np.float64
        or e.ndim != 2
        or p.ndim != 1
        or e.shape[0] != n
        or e.shape[1] == 0
    ):
        return None
    ok, cand, value, tol = optimal_prepare_kernel(e, p, TIE_RTOL)
    if not ok:
        return None
    if cand.shape[0]:
        from scipy.optimize import linear_sum_assignment  # imported when first needed

        rows, slots = linear_sum_assignment(value, maximize=True)
    else:  # nobody is willing at position 1: nobody is served
        rows = slots = cand
    return optimal_finish_kernel(e, p, cand, value, rows, slots, tol)


def order_brute_force(e: NDArray[np.float64], p: NDArray[np.float64]) -> list[int]:
    """Enumerate every admissible line (positions ``1..M``, all ``M``); pick by the tie rule."""
    n = p.size
    tol = usable_tolerance(e) * n
    lines: list[tuple[float, tuple[int, ...]]] = [(0.0, ())]
    for m in range(1, n + 1):
        perms = np.array(list(itertools.permutations(range(n), m)), dtype=np.int64)
        vals = e[perms, np.arange(m)].sum(axis=1)
        near = vals >= vals.max() - tol  # only lines that can be tied for the best
        lines.extend(zip(vals[near].tolist(), map(tuple, perms[near].tolist()), strict=True))
    top = max(v for v, _ in lines)
    tied = [line for v, line in lines if v >= top - tol]
    # Shortest first (ties are R), then lexicographically smallest (p, index) keys.
    tied.sort(key=lambda line: (len(line), [(p[r], r) for r in line]))
    return list(tied[0])


def order_fifo(e: NDArray[np.float64]) -> list[int]:
    """First come, first served; a robot is rejected iff ``e <= 0`` where it would stand."""
    line: list[int] = []
    for r in range(e.shape[0]):
        # e may hold fewer columns than robots (see order_paper); beyond them nobody is willing
        if len(line) < e.shape[1] and e[r, len(line)] > 0.0:
            line.append(r)
    return line


def order_sorted(e: NDArray[np.float64], p: NDArray[np.float64]) -> list[int]:
    """``"sorted"``: :func:`_sorted_line`, then the tie rule of ``"optimal"``.

    Both need the largest ``|e|`` of each position; it is computed once (the same values
    as :func:`.usable_tolerance` and the scale of :func:`_sorted_line` compute from ``e``).
    """
    col_max = e.max(axis=0)
    col_abs = np.maximum(col_max, -e.min(axis=0))  # max |e| of each position
    usable = max(int((col_max > 0.0).sum()), 1)
    tol = TIE_RTOL * max(float(col_abs[:usable].max()), 1e-300)  # = usable_tolerance(e)
    return [int(r) for r in canonical_ties(e, p, _sorted_line(e, p, col_abs), tol)]


def _sorted_line(
    e: NDArray[np.float64], p: NDArray[np.float64], col_abs: NDArray[np.float64] | None = None
) -> NDArray[np.int64]:
    """The optimal line from the models' structure alone (module docstring), no solver.

    ``e = B_n - x_r D_n`` with ``x`` non-decreasing in ``p`` and ``D > 0``, so
    ``e[highest p] - e[lowest p] = -(x_max - x_min) D_n`` ranks the positions by ``D_n`` (if
    ``x_max = x_min`` every order has the same ``G``). For a length ``m`` the line keeps the
    ``m`` robots with the smallest keys ``(p, index)`` and gives them, in that order, the
    positions ``1..m`` by decreasing ``D_n``; ``G(m)`` is concave, so the length is the
    largest ``m`` whose gain ``G(m) - G(m - 1)`` exceeds the tie tolerance (a tie is R),
    found by bisection: ``O(N log N)`` (one sort of the robots, one of the positions, and
    ``O(log N)`` evaluations of ``G(m)`` in ``O(N)``) beyond one pass over ``e`` for the
    tolerance. Equal-``G`` alternatives are then ordered by :func:`_sorted_ties`.
    """
    n = p.size
    robots = key_order(np.arange(n, dtype=np.int64), p)
    spread = e[robots[-1]] - e[robots[0]]  # -(x_max - x_min) D_n
    slots = np.argsort(spread, kind="stable")  # positions by decreasing D_n
    # Tolerance scale for a line of length m: the largest entry it can use.
    if col_abs is None:  # max |e| of each position
        col_abs = np.maximum(e.max(axis=0), -e.min(axis=0))
    scale = np.maximum.accumulate(col_abs)

    def line_of(m: int) -> NDArray[np.int64]:
        line = np.empty(m, dtype=np.int64)
        line[slots[slots < m]] = robots[:m]
        return line

    def value(m: int) -> float:
        return float(e[line_of(m), np.arange(m)].sum()) if m else 0.0

    lo, hi = 0, n  # gain(m) > tol exactly for m <= M; bisect for M in [lo, hi]
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if value(mid) - value(mid - 1) > TIE_RTOL * max(float(scale[mid - 1]), 1e-300):
            lo = mid
        else:
            hi = mid - 1
    if lo == 0:
        return np.zeros(0, dtype=np.int64)
    tol = TIE_RTOL * max(float(scale[lo - 1]), 1e-300)
    return _sorted_ties(e[:, :lo], robots[:lo], spread[:lo], tol)


def _sorted_ties(
    e: NDArray[np.float64], kept: NDArray[np.int64], spread: NDArray[np.float64], tol: float
) -> NDArray[np.int64]:
    """The line of ``"sorted"`` with its equal-``G`` freedom spent on the tie rule.

    ``kept`` are the ``m`` robots kept, by increasing key ``(p, index)``; ``e`` and ``spread``
    are cut to positions ``1..m``. Robots whose rows of ``e`` agree within ``tol`` form
    classes (consecutive in key order, as ``x`` grows with ``p``), positions whose ``D_n``
    agree within ``tol`` form classes too. Every line that pairs the robot classes with the
    position classes as the sorted line does has the same ``G``; among them the one with the
    smallest keys from position 1 gives each position class its robot classes in increasing
    order, and each robot class its positions in increasing order.
    """
    m = kept.size
    rows = e[kept]
    robot_class = np.concatenate(
        [[0], np.cumsum(np.abs(np.diff(rows, axis=0)).max(axis=1, initial=0.0) > tol)]
    )
    slots = np.argsort(spread, kind="stable")
    slot_class = np.empty(m, dtype=np.int64)
    slot_class[slots] = np.concatenate([[0], np.cumsum(np.diff(spread[slots]) > tol)])
    pos = np.arange(m)
    cls_at = np.empty(m, dtype=np.int64)  # robot class standing at each position
    cls_at[slots] = robot_class
    # Within each position class: lower robot classes to earlier positions.
    by_slot = np.lexsort((pos, slot_class))
    cls_at[by_slot] = cls_at[np.lexsort((cls_at, slot_class))]
    # Within each robot class: smaller keys to earlier positions (kept is in key order).
    line = np.empty(m, dtype=np.int64)
    line[np.lexsort((pos, cls_at))] = kept
    return line
