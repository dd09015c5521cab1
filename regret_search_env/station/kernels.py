"""The station's compiled kernels (numba), each the twin of a numpy reference.

:func:`line_kernel` orders the environment's lines (``"paper"``, ``"fifo"``) from the model's
terms; :func:`optimal_prepare_kernel`, :func:`optimal_finish_kernel` and
:func:`.line_sum_kernel` are the compiled parts of ``"optimal"`` on short lines, and
:func:`.canonical_ties_kernel` is the tie pass of ``"optimal"`` and ``"sorted"``. Tests compare
each with its reference (tests/test_station.py, tests/test_perf_equivalence.py,
tests/test_pins.py). Without numba the kernels are ``None`` and the references serve.
"""

from __future__ import annotations

import numpy as np

try:  # the compiled kernels
    import numba as _numba
except ImportError:  # pragma: no cover - numba is a core dependency
    _numba = None

from regret_search_env.decision.models import combine_terms
from regret_search_env.station.ties import TIE_RTOL

# The models' own combination rule, compiled for scalars (inlined: no call in the loops).
# numba's cache does not see edits to combine_terms (another file): clear __pycache__ then.
_combine = _numba.njit(inline="always")(combine_terms) if _numba is not None else None


def line_kernel(rule, method, cand, cells, weight_map, p_map, qx, qy, monotone, out):
    """``"paper"`` (``method`` 0) or ``"fifo"`` (1) for the environment, compiled.

    :func:`matrix_order_kernel` on the matrix ``e`` the environment would build (a test
    compares them), built here rather than in numpy. Robot ``cand[i]`` stands on ``cells[cand[i]]``;
    its net advantage at position ``c + 1`` is the model's separable form
    ``combine_terms(rule, w, qx[c], qy[c])`` with ``w = weight_map[robot, cell]`` and
    ``rule`` the model's :attr:`~regret_search_env.decision.SeparableModel.combine_rule`
    (:func:`~regret_search_env.decision.combine_terms` is compiled into this kernel, so it
    is the very expression numpy evaluates); ``p_map`` gives the tie keys ``p``. With
    ``monotone`` (rows non-increasing along the line) only the positions up to the last one
    at which someone is willing are evaluated: beyond them nobody is, so neither ordering
    looks there. Writes the line (indices into ``cand``) to ``out``, followed by the rejected
    candidates in ascending order, and returns the line's length.
    """
    m = cand.shape[0]
    a = np.empty(m)
    p = np.empty(m)
    for i in range(m):
        r = cand[i]
        a[i] = weight_map[r, cells[r]]
        p[i] = p_map[r, cells[r]]
    width = m
    if monotone:  # the leading positive entries of each row, at most
        width = 0
        for i in range(m):
            c = 0
            while c < m:
                if not _combine(rule, a[i], qx[c], qy[c]) > 0.0:
                    break
                c += 1
            width = max(width, c)
    e = np.empty((m, width))
    for i in range(m):
        for c in range(width):
            e[i, c] = _combine(rule, a[i], qx[c], qy[c])
    return matrix_order_kernel(method, e, p, out)


def matrix_order_kernel(method, e, p, out):
    """``"paper"`` (``method`` 0) or ``"fifo"`` (1) on a net-advantage matrix, compiled.

    ``e`` has one row per robot and one column per position, ``p`` the tie keys; the rules
    and the float64 comparisons are those of the numpy references
    :func:`~regret_search_env.station.orderings.order_paper` and
    :func:`~regret_search_env.station.orderings.order_fifo` (tests compare them). Writes the
    line (row indices) to ``out``, followed by the rejected rows in ascending order, and
    returns the line's length. ``e`` and ``p`` must be finite.
    """
    m, width = e.shape
    kept = np.zeros(m, dtype=np.bool_)
    length = 0
    if method == 1:  # fifo: a robot is rejected iff e <= 0 where it would stand
        for i in range(m):
            if length < width and e[i, length] > 0.0:
                out[length] = i
                kept[i] = True
                length += 1
    else:  # paper: the length, the kept robots, then the positions from the back
        for c in range(width):
            willing = 0
            for i in range(m):
                if e[i, c] > 0.0:
                    willing += 1
            if willing > c:
                length = c + 1
        alive = np.arange(m)
        if 0 < length < m:
            # rank_tolerant on e(length): robots by decreasing value, then runs of values
            # within the tolerance of their first re-sorted by (p, index). Which of several
            # exactly equal values comes first changes no run, so any sort by value will do.
            col = e[:, length - 1]
            order = np.argsort(-col, kind="mergesort")
            scale = 0.0
            for i in range(m):
                scale = max(scale, abs(col[i]))
            tol = TIE_RTOL * max(scale, 1e-300)
            size = 0
            i = 0
            while i < m and size < length:
                j = i + 1
                while j < m and col[order[i]] - col[order[j]] <= tol:
                    j += 1
                start = size
                for q in range(i, j):  # insertion by (p, index): runs are short
                    u = order[q]
                    k = size
                    while k > start:
                        v = alive[k - 1]
                        if not (p[u] < p[v] or (p[u] == p[v] and u < v)):
                            break
                        alive[k] = v
                        k -= 1
                    alive[k] = u
                    size += 1
                i = j
        count = length
        d = np.empty(max(length, 1))
        for pos in range(length, 0, -1):
            hi = -np.inf
            lo = np.inf
            for q in range(count):
                i = alive[q]
                x = (e[i, pos] if pos < length else 0.0) - e[i, pos - 1]
                d[q] = x
                hi = max(hi, x)
                lo = min(lo, x)
            threshold = hi - TIE_RTOL * max(max(hi, -lo), 1e-300)
            pick = -1
            for q in range(count):
                if d[q] >= threshold:
                    u = alive[q]
                    if pick < 0:
                        pick = q
                    else:
                        v = alive[pick]
                        if p[u] < p[v] or (p[u] == p[v] and u < v):
                            pick = q
            out[pos - 1] = alive[pick]
            kept[alive[pick]] = True
            count -= 1
            alive[pick] = alive[count]  # the order of the candidates left does not matter
    q = length
    for i in range(m):  # the rejected, ascending
        if not kept[i]:
            out[q] = i
            q += 1
    return length


if _numba is not None:
    matrix_order_kernel = _numba.njit(cache=True, nogil=True)(matrix_order_kernel)
    line_kernel = _numba.njit(cache=True, nogil=True)(line_kernel)
else:  # pragma: no cover - numba is a core dependency
    matrix_order_kernel = None


#: Whether :func:`line_kernel` is compiled (numba installed).
HAVE_LINE_KERNEL: bool = _numba is not None


def optimal_prepare_kernel(e, p, rtol):
    """Compiled first half of :func:`.order_optimal_compiled`: the solver's input.

    Returns whether every entry of ``e`` and ``p`` is finite, the candidates (robots willing
    at position 1, ascending), the cut-down matrix ``max(e, 0)`` of :func:`.assign_optimal`
    (candidates x usable positions) and the tolerance of :func:`.usable_tolerance` (over all
    robots, not only the candidates). Maxima and minima are exact in any order, so the
    values equal numpy's.
    """
    n, width = e.shape
    finite = True
    col_max = np.empty(width)
    col_min = np.empty(width)
    for c in range(width):
        col_max[c] = e[0, c]
        col_min[c] = e[0, c]
    n_cand = 0
    for r in range(n):
        if not abs(p[r]) < np.inf:
            finite = False
        if e[r, 0] > 0.0:
            n_cand += 1
        for c in range(width):
            x = e[r, c]
            if not abs(x) < np.inf:
                finite = False
            if x > col_max[c]:
                col_max[c] = x
            if x < col_min[c]:
                col_min[c] = x
    # usable_tolerance: positions where somebody is willing (at least one), then tolerance over them
    usable = 0
    for c in range(width):
        if col_max[c] > 0.0:
            usable += 1
    usable = max(usable, 1)
    top = col_max[0]
    bottom = col_min[0]
    for c in range(1, usable):
        top = max(top, col_max[c])
        bottom = min(bottom, col_min[c])
    scale = -bottom if -bottom > top else top
    tol = rtol * (scale if scale >= 1e-300 else 1e-300)
    # assign_optimal: candidate rows, columns where some candidate is willing (at most k)
    cand = np.empty(n_cand, dtype=np.int64)
    q = 0
    for r in range(n):
        if e[r, 0] > 0.0:
            cand[q] = r
            q += 1
    cols = 0
    for c in range(width):
        for q in range(n_cand):
            if e[cand[q], c] > 0.0:
                cols += 1
                break
    cols = min(cols, n_cand)
    value = np.empty((n_cand, cols))
    for q in range(n_cand):
        for c in range(cols):
            x = e[cand[q], c]
            value[q, c] = x if x > 0.0 else 0.0
    return finite, cand, value, tol


def line_sum_kernel(e, line, m):
    """``G = sum e[line[i], i]`` over ``i < m``, rounded exactly as numpy's ``sum`` rounds it.

    numpy adds a float64 vector pairwise: below 8 terms in turn; up to 128 terms in eight
    running sums (term ``i`` into sum ``i % 8``) over the whole blocks of eight, combined
    ``((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7))``, then the remaining terms in turn;
    the result is added to the reduction's initial 0. Longer lines are not summed here
    (:data:`~regret_search_env.station.orderings.COMPILED_LINE`). Its twin on Python lists
    is :func:`regret_search_env.core.metrics.numpy_sum` (the step's team cost, where a
    compiled call would cost more than the sum): two implementations because one runs
    inside compiled code and the other on lists; a test compares both with numpy's sum on
    adversarial terms.
    """
    total = 0.0
    if m < 8:
        for i in range(m):
            total += e[line[i], i]
        return total
    s0 = e[line[0], 0]
    s1 = e[line[1], 1]
    s2 = e[line[2], 2]
    s3 = e[line[3], 3]
    s4 = e[line[4], 4]
    s5 = e[line[5], 5]
    s6 = e[line[6], 6]
    s7 = e[line[7], 7]
    i = 8
    while i < m - m % 8:
        s0 += e[line[i], i]
        s1 += e[line[i + 1], i + 1]
        s2 += e[line[i + 2], i + 2]
        s3 += e[line[i + 3], i + 3]
        s4 += e[line[i + 4], i + 4]
        s5 += e[line[i + 5], i + 5]
        s6 += e[line[i + 6], i + 6]
        s7 += e[line[i + 7], i + 7]
        i += 8
    block = ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7))
    while i < m:
        block += e[line[i], i]
        i += 1
    return total + block


def canonical_ties_kernel(e, p, line, where, m, tol):
    """The station's tie pass, compiled: the tie rule applied to an optimal line in place.

    ``line[:m]`` is the line (robot indices, position 1 first) and ``where[r]`` the position
    of robot ``r`` or ``-1`` if it is rejected; both are updated, and the new length is
    returned. Position by position from the front, the robot placed there becomes the one
    with the smallest key ``(p, index)`` among those that can trade places with it (a later
    robot) or take it (a rejected robot) with ``|change of G| <= tol``; then trailing robots
    whose net advantage is ``<= tol`` leave (ties are R). The numpy reference is
    :func:`~regret_search_env.station.ties.canonical_ties_reference`: the same float
    expressions, evaluated in the same order (a test compares them).
    """
    n = e.shape[0]
    for i in range(m):
        a = line[i]
        own = e[a, i]
        best = a
        for j in range(i + 1, m):
            b = line[j]
            if abs(e[b, i] + e[a, j] - own - e[b, j]) <= tol:
                if p[b] < p[best] or (p[b] == p[best] and b < best):
                    best = b
        for c in range(n):
            if where[c] < 0 and abs(e[c, i] - own) <= tol:
                if p[c] < p[best] or (p[c] == p[best] and c < best):
                    best = c
        if best == a:
            continue
        k = where[best]
        if k >= 0:
            line[i] = best
            line[k] = a
            where[a] = k
        else:
            line[i] = best
            where[a] = -1
        where[best] = i
    while m > 0 and e[line[m - 1], m - 1] <= tol:
        where[line[m - 1]] = -1
        m -= 1
    return m


def optimal_finish_kernel(e, p, cand, value, rows, slots, tol):
    """Compiled second half of :func:`.order_optimal_compiled`: from the assignment on.

    In the order of :func:`.order_optimal`: the served robots ordered by position, the tie
    pass (:func:`.canonical_ties_kernel`); then, as :func:`.line_order`, the rejected robots
    (ascending) and ``G`` (:func:`.line_sum_kernel`).
    """
    n = e.shape[0]
    at = np.full(value.shape[1], -1, dtype=np.int64)  # robot served at each position
    for q in range(rows.shape[0]):
        if value[rows[q], slots[q]] > 0.0:
            at[slots[q]] = cand[rows[q]]
    line = np.empty(n, dtype=np.int64)
    where = np.full(n, -1, dtype=np.int64)  # position of each robot, -1 if rejected
    m = 0
    for c in range(at.shape[0]):
        if at[c] >= 0:
            line[m] = at[c]
            where[at[c]] = m
            m += 1
    m = canonical_ties_kernel(e, p, line, where, m, tol)
    rejected = np.empty(n - m, dtype=np.int64)
    q = 0
    for r in range(n):
        if where[r] < 0:
            rejected[q] = r
            q += 1
    return line[:m].copy(), rejected, line_sum_kernel(e, line, m)


if _numba is not None:
    line_sum_kernel = _numba.njit(cache=True, nogil=True)(line_sum_kernel)
    optimal_prepare_kernel = _numba.njit(cache=True, nogil=True)(optimal_prepare_kernel)
    canonical_ties_kernel = _numba.njit(cache=True, nogil=True)(canonical_ties_kernel)
    optimal_finish_kernel = _numba.njit(cache=True, nogil=True)(optimal_finish_kernel)
else:  # pragma: no cover - numba is a core dependency
    line_sum_kernel = optimal_prepare_kernel = optimal_finish_kernel = None
    canonical_ties_kernel = None


__all__ = [
    "HAVE_LINE_KERNEL",
    "canonical_ties_kernel",
    "line_kernel",
    "line_sum_kernel",
    "matrix_order_kernel",
    "optimal_finish_kernel",
    "optimal_prepare_kernel",
]
