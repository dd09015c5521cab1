"""The station: which waiting robots the human serves, and in what order (docs/model.md section 5).

The station holds the line of robots waiting for the human, each with the probability
``p_r`` that its own detection is correct. Given a decision model ``e(p, c_H(n))`` it decides
which requests to reject (those robots fall back to option R) and the order of the rest, to
maximise the team's total net advantage

    ``G = sum over kept robots r of e(p_r, c_H(position of r))``  (a rejected robot adds 0).

:func:`order_line` offers five methods:

``"paper"``
    Algorithm 1 of the paper with its length rule repaired (see :func:`_order_paper`).
``"optimal"``
    The exact maximiser of ``G``, as a rectangular linear assignment of robots to positions
    on ``max(e, 0)`` (equivalent to robots x positions plus one zero-valued reject slot per
    robot) solved by :func:`scipy.optimize.linear_sum_assignment`. Polynomial, not ``N!``.
``"brute_force"``
    Enumeration of every admissible line; a test oracle, refused above 8 robots.
``"fifo"``
    First come, first served: robots in the given order, each rejected only if its own model
    says R at the position it would hold.
``"sorted"``
    The same optimum as ``"optimal"``, found from the structure of the two models instead of
    an assignment solver (see :func:`_sorted_line`): ``O(N log N)`` beyond one pass over
    ``e``, then the ``O(N^2)`` tie pass it shares with ``"optimal"``.

The structure behind ``"sorted"``. Both models have the form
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

Ties. The model breaks every tie "by lower ``p_r``, then lower robot index". Values are
compared with a relative tolerance of :data:`TIE_RTOL` so that floating-point noise (for
instance in the expected-value model, whose differences ``e(n+1) - e(n)`` are equal for all
robots in exact arithmetic) cannot decide a tie. For ``"optimal"`` and ``"brute_force"``
(and ``"sorted"``) the model does not say which of several lines of equal ``G`` to return;
we choose, and document, the *shortest* such line (a tie between serving and not serving is
R) and among those the one whose robots, read from position 1, have the lexicographically
smallest keys ``(p_r, index)``: the less sure a robot is, the earlier it stands.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linear_sum_assignment

try:  # the compiled ordering of the environment's lines (see line_kernel)
    import numba as _numba
except ImportError:  # pragma: no cover - numba is a core dependency
    _numba = None

from regret_search_env._validation import check_choice, check_probabilities, fail
from regret_search_env.decision.models import (
    DecisionModel,
    ExpectedValueModel,
    RegretModel,
    check_cost_scalars,
)
from regret_search_env.decision.schedules import HumanCostLike, as_human_cost

#: The ordering methods accepted by :func:`order_line`.
METHODS: tuple[str, ...] = ("paper", "optimal", "brute_force", "fifo", "sorted")
#: Largest line ``"brute_force"`` accepts.
BRUTE_FORCE_MAX = 8
#: Relative tolerance under which two values count as a tie.
TIE_RTOL = 1e-10
#: Models whose net advantage has the structure ``"sorted"`` relies on (module docstring).
SORTED_MODELS: tuple[type[DecisionModel], ...] = (RegretModel, ExpectedValueModel)


@dataclass(frozen=True, eq=False)
class LineOrder:
    """The station's decision for one line.

    Attributes:
        line: Robot indices (into the ``p`` given to :func:`order_line`), position 1 first.
        rejected: Indices of the robots turned away (ascending); they take option R.
        value: ``G``, the sum of the kept robots' net advantages at their positions.
        method: The ordering method that produced it.
    """

    line: NDArray[np.int64]
    rejected: NDArray[np.int64]
    value: float
    method: str

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LineOrder):
            return NotImplemented
        return (
            np.array_equal(self.line, other.line)
            and np.array_equal(self.rejected, other.rejected)
            and self.value == other.value
            and self.method == other.method
        )

    __hash__ = None  # type: ignore[assignment]

    @property
    def length(self) -> int:
        """Number of robots kept in the line."""
        return int(self.line.size)

    def position_of(self, robot: int) -> int:
        """1-based position of ``robot`` in the line, or 0 if it was rejected."""
        hits = np.flatnonzero(self.line == robot)
        return int(hits[0]) + 1 if hits.size else 0


def net_advantage_matrix(
    p: ArrayLike,
    model: DecisionModel,
    human_cost: HumanCostLike | Callable[..., ArrayLike],
    c_w: float,
    c_range: float | None = None,
    n_positions: int | None = None,
) -> NDArray[np.float64]:
    """``E[r, n - 1] = e(p_r, c_H(n))`` for every robot ``r`` and position ``n = 1..N``.

    By Theorem 1 each row is strictly decreasing (the schedule is checked to be strictly
    decreasing before use).
    """
    probs = check_probabilities("p", p)
    if probs.ndim != 1:
        raise fail("p", probs, "a 1-D array of probabilities, one per waiting robot")
    if not isinstance(model, DecisionModel):
        raise fail("model", model, "a DecisionModel (RegretModel, ExpectedValueModel, ...)")
    cw, cr = check_cost_scalars(c_w, c_range)
    n = probs.size if n_positions is None else n_positions
    ch = as_human_cost(human_cost).values(n)
    return model.net_advantage_unchecked(
        probs[:, None], ch[None, :], np.float64(cw), np.float64(cr)
    )


def order_line(
    p: ArrayLike,
    model: DecisionModel,
    human_cost: HumanCostLike | Callable[..., ArrayLike],
    c_w: float,
    method: str = "paper",
    c_range: float | None = None,
) -> LineOrder:
    """Order the station's line: which robots the human serves, and in what order.

    Args:
        p: ``p_r`` of each waiting robot (1-D, in ``[0, 1]``), in arrival order (which is
            the order ``"fifo"`` follows).
        model: The station's decision model.
        human_cost: ``c_H(n)``: a slope, a strictly decreasing table, a
            :class:`~regret_search_env.decision.HumanCostSchedule` or a callable vectorised
            over ``n``. A schedule that is not strictly decreasing is refused.
        c_w: Cost of a wrong detection, ``< 0``.
        method: One of :data:`METHODS`.
        c_range: Normaliser of the regret model, ``> 0``; defaults to ``|c_w|``.

    Returns:
        A :class:`LineOrder` with the line, the rejected robots and ``G``.
    """
    check_choice("method", method, METHODS)
    probs = check_probabilities("p", p)
    if method == "brute_force" and probs.size > BRUTE_FORCE_MAX:
        raise fail(
            "len(p)", probs.size, f"at most {BRUTE_FORCE_MAX} robots for method 'brute_force'"
        )
    if method == "sorted" and not isinstance(model, SORTED_MODELS):
        raise fail("model", model, "a RegretModel or an ExpectedValueModel for method 'sorted'")
    e = net_advantage_matrix(probs, model, human_cost, c_w, c_range)
    return order_from_matrix(e, probs, method)


def order_from_matrix(e: NDArray[np.float64], p: NDArray[np.float64], method: str) -> LineOrder:
    """Order a line from a precomputed net-advantage matrix (see :func:`order_line`).

    ``e`` has one row per robot and one column per position; ``p`` gives the tie keys.
    """
    n = p.size
    if n == 0:
        empty = np.zeros(0, dtype=np.int64)
        return LineOrder(empty, empty, 0.0, method)
    if method == "optimal":
        compiled = _order_optimal_compiled(e, p)
        if compiled is not None:
            return LineOrder(compiled[0], compiled[1], compiled[2], method)
        line = _order_optimal(e, p)
    elif method == "paper":
        line = _order_paper(e, p)
    elif method == "brute_force":
        line = _order_brute_force(e, p)
    elif method == "fifo":
        line = _order_fifo(e)
    elif method == "sorted":
        line = _order_sorted(e, p)
    else:  # pragma: no cover - guarded by check_choice in order_line
        raise fail("method", method, "one of " + ", ".join(METHODS))
    return _line_order(e, n, line, method)


def _line_order(e: NDArray[np.float64], n: int, line: list[int], method: str) -> LineOrder:
    """The :class:`LineOrder` of ``line``: the others rejected, ``G`` summed by numpy.

    The compiled ``"optimal"`` path (:func:`_order_optimal_compiled`) builds the same three
    values itself; this is the reference it is tested against.
    """
    line_arr = np.asarray(line, dtype=np.int64)
    out = np.ones(n, dtype=bool)
    out[line_arr] = False
    value = float(e[line_arr, np.arange(line_arr.size)].sum()) if line_arr.size else 0.0
    return LineOrder(line_arr, np.flatnonzero(out).astype(np.int64), value, method)


# -- tie handling ---------------------------------------------------------------------------
def _tol(values: NDArray[np.float64]) -> float:
    # max |x| = max(max x, -min x), without an |x| temporary
    scale = max(float(values.max()), -float(values.min())) if values.size else 0.0
    return TIE_RTOL * max(scale, 1e-300)


def _usable_tol(e: NDArray[np.float64]) -> float:
    """Tie tolerance of a whole line: scaled by the entries a line can actually use.

    Only positions at which some robot is still willing (``e > 0``) can be occupied, and
    rows decrease (Theorem 1), so they are a prefix of the columns. Scaling by every
    position instead lets the huge ``sinh`` values of unreachable positions (``|e| ~ 1e10``
    at position 200 under ``yg``) swallow real differences.
    """
    usable = max(int((e.max(axis=0) > 0.0).sum()), 1)  # columns where someone is willing
    return _tol(e[:, :usable])


def _pick_best(
    values: NDArray[np.float64], cands: NDArray[np.int64], p: NDArray[np.float64]
) -> int:
    """Position in ``cands`` of the largest value; ties by lower ``p``, then lower index."""
    best = values.max()
    tied = np.flatnonzero(values >= best - _tol(values))
    if tied.size == 1:
        return int(tied[0])
    order = np.lexsort((cands[tied], p[cands[tied]]))
    return int(tied[order[0]])


def _key_order(robots: NDArray[np.int64], p: NDArray[np.float64]) -> NDArray[np.int64]:
    """``robots`` sorted by the tie key ``(p_r, index)``."""
    return robots[np.lexsort((robots, p[robots]))]


# -- the methods ----------------------------------------------------------------------------
def _order_paper(e: NDArray[np.float64], p: NDArray[np.float64]) -> list[int]:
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
    kept = _rank_tolerant(col, robots, p)[:m]
    line = [0] * m
    cands = np.asarray(kept, dtype=np.int64)
    for pos in range(m, 0, -1):
        nxt = e[cands, pos] if pos < m else np.zeros(cands.size)
        i = _pick_best(nxt - e[cands, pos - 1], cands, p)
        line[pos - 1] = int(cands[i])
        cands = np.delete(cands, i)
    return line


def line_kernel(kind, method, cand, cells, weight_map, p_map, qx, qy, c_w, monotone, out):
    """``"paper"`` (``method`` 0) or ``"fifo"`` (1) for the environment, compiled.

    The same comparisons and the same float64 arithmetic as :func:`_order_paper` and
    :func:`_order_fifo` on the matrix ``e`` the environment would build (a test compares
    them), without building it in numpy. Robot ``cand[i]`` stands on
    ``cells[cand[i]]``; its net advantage at position ``c + 1`` is
    ``w qx[c] + (1 - w) qy[c]`` with ``w = weight_map[robot, cell]`` (``kind`` 0, regret:
    ``qx``, ``qy`` the two regrets) or ``qx[c] - (1 - p) c_w`` (``kind`` 1, expected value:
    ``qx`` the human costs). With ``monotone`` (rows non-increasing along the line) only
    the positions up to the last one at which someone is willing are evaluated: beyond
    them nobody is, so neither ordering looks there. Writes the line (indices into ``cand``)
    to ``out``, followed by the rejected candidates in ascending order, and returns the
    line's length.
    """
    m = cand.shape[0]
    a = np.empty(m)
    p = np.empty(m)
    for i in range(m):
        r = cand[i]
        a[i] = weight_map[r, cells[r]]
        p[i] = p_map[r, cells[r]]
    # e[i, c]: the models' own arithmetic, w qx + (1 - w) qy or qx - (1 - p) c_w.
    width = m
    if monotone:  # the leading positive entries of each row, at most
        width = 0
        for i in range(m):
            c = 0
            while c < m:
                if kind == 0:
                    x = a[i] * qx[c] + (1.0 - a[i]) * qy[c]
                else:
                    x = qx[c] - (1.0 - a[i]) * c_w
                if not x > 0.0:
                    break
                c += 1
            width = max(width, c)
    e = np.empty((m, width))
    for i in range(m):
        for c in range(width):
            if kind == 0:
                e[i, c] = a[i] * qx[c] + (1.0 - a[i]) * qy[c]
            else:
                e[i, c] = qx[c] - (1.0 - a[i]) * c_w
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
            # _rank_tolerant on e(length): lexsort((index, p, -value)), a strict order
            # (any sort gives it: a bottom-up merge sort), then runs of values within the
            # tolerance of their first re-sorted by (p, index).
            col = e[:, length - 1]
            order = np.arange(m)
            spare = np.empty(m, dtype=np.int64)
            step = 1
            while step < m:
                for lo in range(0, m, 2 * step):
                    mid = min(lo + step, m)
                    hi = min(lo + 2 * step, m)
                    x, y, k = lo, mid, lo
                    while x < mid or y < hi:
                        take_y = False
                        if x >= mid:
                            take_y = True
                        elif y < hi:
                            u, v = order[y], order[x]
                            take_y = col[u] > col[v] or (
                                col[u] == col[v] and (p[u] < p[v] or (p[u] == p[v] and u < v))
                            )
                        if take_y:
                            spare[k] = order[y]
                            y += 1
                        else:
                            spare[k] = order[x]
                            x += 1
                        k += 1
                order, spare = spare, order
                step *= 2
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
    line_kernel = _numba.njit(cache=True, nogil=True)(line_kernel)


def _has_ties_kernel(e, line, rejected, tol):
    """:func:`_has_ties`, compiled: the same float expressions, evaluated in place."""
    m = line.shape[0]
    zeros = 0
    for i in range(m):
        for j in range(m):
            # numpy: (cross.T + cross - diag[:, None]) - diag[None, :]
            x = ((e[line[j], i] + e[line[i], j]) - e[line[i], i]) - e[line[j], j]
            if abs(x) <= tol:
                zeros += 1
    if zeros > m:
        return True
    for q in range(rejected.shape[0]):
        for j in range(m):
            if abs(e[rejected[q], j] - e[line[j], j]) <= tol:
                return True
    return False


if _numba is not None:
    _has_ties_kernel = _numba.njit(cache=True, nogil=True)(_has_ties_kernel)
else:  # pragma: no cover - numba is a core dependency
    _has_ties_kernel = None

#: Whether :func:`line_kernel` is compiled (numba installed).
HAVE_LINE_KERNEL: bool = _numba is not None


def _rank_tolerant(
    values: NDArray[np.float64], robots: NDArray[np.int64], p: NDArray[np.float64]
) -> list[int]:
    """Robots by decreasing value, values within the tie tolerance ranked by ``(p, index)``."""
    order = list(robots[np.lexsort((robots, p[robots], -values[robots]))])
    tol = _tol(values[robots])
    # Merge runs of near-equal values and re-sort each run by the tie key.
    out: list[int] = []
    i = 0
    while i < len(order):
        j = i + 1
        while j < len(order) and values[order[i]] - values[order[j]] <= tol:
            j += 1
        run = np.asarray(order[i:j], dtype=np.int64)
        out.extend(int(r) for r in _key_order(run, p))
        i = j
    return out


def _order_optimal(e: NDArray[np.float64], p: NDArray[np.float64]) -> list[int]:
    """Exact maximiser of ``G`` as a rectangular linear assignment (docs/model.md section 5).

    See :func:`assign_optimal`. By Theorem 1 the optimum fills positions ``1..M`` without
    gaps; we compact the positions anyway, which can only help, and then canonicalise ties
    (module docstring). Short lines take the compiled twin of this path instead
    (:func:`_order_optimal_compiled`); this one is its reference and serves long lines.
    """
    n = p.size
    assigned = assign_optimal(e)
    # e may hold fewer columns than robots (see _order_paper): clip the rejected robots'
    # slot N to a column that exists; their entry is masked by assigned < n anyway.
    last = e.shape[1] - 1
    keep = (assigned < n) & (e[np.arange(n), np.minimum(assigned, last)] > 0.0)
    kept = np.flatnonzero(keep)
    line = kept[np.argsort(assigned[kept], kind="stable")]
    line = _canonical_ties(e, p, line)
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
    rows, slots = linear_sum_assignment(value, maximize=True)
    served = value[rows, slots] > 0.0
    assigned[cand[rows[served]]] = slots[served]
    return assigned


def _canonical_ties(
    e: NDArray[np.float64],
    p: NDArray[np.float64],
    line: NDArray[np.int64],
    tol: float | None = None,
) -> NDArray[np.int64]:
    """Apply the documented tie rule to an optimal line without changing ``G`` (beyond noise).

    Position by position from the front, the robot placed there is the one with the smallest
    key ``(p, index)`` among those that can be swapped into it (from a later position or from
    the rejected set) without changing ``G``. Such ties are real, not only numerical: robots
    with equal ``p``; a weight ``w`` saturated at ``gamma0`` (the ``yg`` preset below
    ``p ~ 0.3``); every pair under expected value, whose ``G`` ignores the order of the kept
    robots; and, under regret, pairs of positions whose cost differences mirror each other
    (``c_H(n) = -10 n`` with ``c_w = -30`` makes ``e(1) - e(2)`` independent of ``w``).
    Finally ties are R: trailing robots whose net advantage is within tolerance of 0 leave.
    """
    n = p.size
    tol = _usable_tol(e) if tol is None else tol  # "sorted" passes the same value
    line = line.copy()
    m = line.size
    out = np.ones(n, dtype=bool)
    out[line] = False
    if m and m * n <= _SMALL_LINE:
        line = np.asarray(_canonical_ties_small(e, p, line, out, tol), dtype=np.int64)
    elif m and _has_ties(e, line, np.flatnonzero(out), tol):
        where = np.full(n, -1, dtype=np.int64)  # position of each robot, -1 if rejected
        where[line] = np.arange(m)
        for i in range(m):
            a = line[i]
            later = line[i + 1 :]
            j = np.arange(i + 1, m)
            rejected = np.flatnonzero(out)
            # G change when a (at i) and a later robot b (at j) trade places, or when an
            # outsider c takes position i and a leaves.
            swap = e[later, i] + e[a, j] - e[a, i] - e[later, j]
            trade = e[rejected, i] - e[a, i]
            cands = np.concatenate(
                [[a], later[np.abs(swap) <= tol], rejected[np.abs(trade) <= tol]]
            ).astype(np.int64)
            if cands.size == 1:
                continue
            b = int(_key_order(cands, p)[0])
            if b == a:
                continue
            if where[b] >= 0:
                k = int(where[b])
                line[i], line[k] = b, a
                where[a], where[b] = k, i
            else:
                line[i] = b
                out[b], out[a] = False, True
                where[a], where[b] = -1, i
    while line.size and e[line[-1], line.size - 1] <= tol:
        line = line[:-1]
    return line


#: Lines with ``m * N`` at most this go through the pure-Python tie pass (numpy's per-call
#: overhead dominates on the station's usual lines of a few robots).
_SMALL_LINE = 256


def _canonical_ties_small(
    e: NDArray[np.float64],
    p: NDArray[np.float64],
    line: NDArray[np.int64],
    out: NDArray[np.bool_],
    tol: float,
) -> list[int]:
    """The tie pass of :func:`_canonical_ties` on Python lists: same arithmetic, same result.

    Each sum is evaluated in the same order as the numpy version, in float64, so both give
    bit-identical decisions (a test compares them).
    """
    rows = e.tolist()
    keys = p.tolist()
    order = line.tolist()
    rejected = [int(r) for r in np.flatnonzero(out)]
    where = {r: i for i, r in enumerate(order)}
    m = len(order)
    for i in range(m):
        a = order[i]
        row_a = rows[a]
        own = row_a[i]
        cands = [a]
        for j in range(i + 1, m):
            row_b = rows[order[j]]
            if abs(row_b[i] + row_a[j] - own - row_b[j]) <= tol:
                cands.append(order[j])
        cands.extend(c for c in rejected if abs(rows[c][i] - own) <= tol)
        if len(cands) == 1:
            continue
        b = min(cands, key=lambda r: (keys[r], r))
        if b == a:
            continue
        if b in where:
            k = where[b]
            order[i], order[k] = b, a
            where[a], where[b] = k, i
        else:
            order[i] = b
            rejected.remove(b)
            rejected.append(a)
            rejected.sort()
            del where[a]
            where[b] = i
    return order


def _has_ties(
    e: NDArray[np.float64], line: NDArray[np.int64], rejected: NDArray[np.int64], tol: float
) -> bool:
    """Whether any swap of two kept robots, or of a kept and a rejected one, keeps ``G``."""
    if _has_ties_kernel is not None:  # the same sums, without the m x m temporaries
        return bool(_has_ties_kernel(e, line, rejected, tol))
    return _has_ties_numpy(e, line, rejected, tol)


def _has_ties_numpy(
    e: NDArray[np.float64], line: NDArray[np.int64], rejected: NDArray[np.int64], tol: float
) -> bool:
    """:func:`_has_ties` in numpy (the reference of the compiled one)."""
    m = line.size
    cross = e[line, :m]  # cross[i, j] = e[line[i], j]
    diag = cross.diagonal()
    swap = cross.T + cross - diag[:, None] - diag[None, :]
    # The diagonal (a robot swapped with itself) is always 0: more than m zeros is a tie.
    if np.count_nonzero(np.abs(swap) <= tol) > m:
        return True
    return bool(rejected.size) and bool((np.abs(e[rejected, :m] - diag) <= tol).any())


# -- "optimal" on short lines, compiled ------------------------------------------------------
#: Lines of at most this many robots take the compiled ``"optimal"`` path
#: (:func:`_order_optimal_compiled`); longer ones, and 0 here, the numpy one. At most 128:
#: :func:`_line_sum_kernel` reproduces numpy's sum of up to 128 terms only.
_COMPILED_LINE = 64


def _order_optimal_compiled(
    e: NDArray[np.float64], p: NDArray[np.float64]
) -> tuple[NDArray[np.int64], NDArray[np.int64], float] | None:
    """``"optimal"``'s line, rejected robots and ``G`` for a short line, or ``None``.

    The same computation as :func:`_order_optimal` and :func:`_line_order`, bit for bit (a
    test compares them), with everything but the assignment compiled: on the station's
    lines of a few robots numpy's per-call overhead (some fifty calls) costs tens of times
    more than :func:`scipy.optimize.linear_sum_assignment` itself. ``None`` (use the numpy path)
    when numba is missing, the line is long, the arrays are not the float64 matrix and
    vector the kernels expect, or ``e`` or ``p`` hold a NaN or an infinity (whose
    propagation through numpy's reductions the kernels do not mimic).
    """
    n = p.shape[0]
    if (
        _optimal_prepare_kernel is None
        or n > _COMPILED_LINE
        or e.dtype != np.float64
        or p.dtype != np.float64
        or e.ndim != 2
        or p.ndim != 1
        or e.shape[0] != n
        or e.shape[1] == 0
    ):
        return None
    ok, cand, value, tol = _optimal_prepare_kernel(e, p, TIE_RTOL)
    if not ok:
        return None
    if cand.shape[0]:
        rows, slots = linear_sum_assignment(value, maximize=True)
    else:  # nobody is willing at position 1: nobody is served
        rows = slots = cand
    return _optimal_finish_kernel(e, p, cand, value, rows, slots, tol)


def _optimal_prepare_kernel(e, p, rtol):
    """Compiled first half of :func:`_order_optimal_compiled`: the solver's input.

    Returns whether every entry of ``e`` and ``p`` is finite, the candidates (robots willing
    at position 1, ascending), the cut-down matrix ``max(e, 0)`` of :func:`assign_optimal`
    (candidates x usable positions) and the tolerance of :func:`_usable_tol` (over all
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
    # _usable_tol: positions where somebody is willing (at least one), then _tol over them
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


def _line_sum_kernel(e, line, m):
    """``G = sum e[line[i], i]`` over ``i < m``, rounded exactly as numpy's ``sum`` rounds it.

    numpy adds a float64 vector pairwise: below 8 terms in turn; up to 128 terms in eight
    running sums (term ``i`` into sum ``i % 8``) over the whole blocks of eight, combined
    ``((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7))``, then the remaining terms in turn;
    the result is added to the reduction's initial 0. Longer lines are not summed here
    (:data:`_COMPILED_LINE`); a test compares this with numpy on adversarial terms.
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


def _optimal_finish_kernel(e, p, cand, value, rows, slots, tol):
    """Compiled second half of :func:`_order_optimal_compiled`: from the assignment on.

    In the order of :func:`_order_optimal`: the served robots ordered by position, the tie
    pass of :func:`_canonical_ties_small` (the same float expressions, evaluated in the same
    order; the smallest key ``(p, index)`` wins), the trailing trim of
    :func:`_canonical_ties`; then, as :func:`_line_order`, the rejected robots (ascending)
    and ``G`` (:func:`_line_sum_kernel`).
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
    rejected = np.empty(n - m, dtype=np.int64)
    q = 0
    for r in range(n):
        if where[r] < 0:
            rejected[q] = r
            q += 1
    return line[:m].copy(), rejected, _line_sum_kernel(e, line, m)


if _numba is not None:
    _line_sum_kernel = _numba.njit(cache=True, nogil=True)(_line_sum_kernel)
    _optimal_prepare_kernel = _numba.njit(cache=True, nogil=True)(_optimal_prepare_kernel)
    _optimal_finish_kernel = _numba.njit(cache=True, nogil=True)(_optimal_finish_kernel)
else:  # pragma: no cover - numba is a core dependency
    _line_sum_kernel = _optimal_prepare_kernel = _optimal_finish_kernel = None


def _order_brute_force(e: NDArray[np.float64], p: NDArray[np.float64]) -> list[int]:
    """Enumerate every admissible line (positions ``1..M``, all ``M``); pick by the tie rule."""
    n = p.size
    tol = _usable_tol(e) * n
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


def _order_fifo(e: NDArray[np.float64]) -> list[int]:
    """First come, first served; a robot is rejected iff ``e <= 0`` where it would stand."""
    line: list[int] = []
    for r in range(e.shape[0]):
        # e may hold fewer columns than robots (see _order_paper); beyond them nobody is willing
        if len(line) < e.shape[1] and e[r, len(line)] > 0.0:
            line.append(r)
    return line


def _order_sorted(e: NDArray[np.float64], p: NDArray[np.float64]) -> list[int]:
    """``"sorted"``: :func:`_sorted_line`, then the tie rule of ``"optimal"``.

    Both need the largest ``|e|`` of each position; it is computed once (the same values
    as :func:`_usable_tol` and the scale of :func:`_sorted_line` compute from ``e``).
    """
    col_max = e.max(axis=0)
    col_abs = np.maximum(col_max, -e.min(axis=0))  # max |e| of each position
    usable = max(int((col_max > 0.0).sum()), 1)
    tol = TIE_RTOL * max(float(col_abs[:usable].max()), 1e-300)  # = _usable_tol(e)
    return [int(r) for r in _canonical_ties(e, p, _sorted_line(e, p, col_abs), tol)]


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
    robots = _key_order(np.arange(n, dtype=np.int64), p)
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
