"""The station's tie rule in numpy: tolerances, ranking by the tie key (docs/model.md section 5).

The model breaks every tie "by lower ``p_r``, then lower robot index"; values within a
relative tolerance of :data:`TIE_RTOL` count as tied (see :mod:`regret_search_env.station`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: Relative tolerance under which two net advantages (or sums of them, ``G``) count as a
#: tie, relative to the largest ``|e|`` a line can use. It is not the planner's
#: :data:`regret_search_env.planning.TIE_RTOL` (``1e-9``), which compares the values of
#: moves (sums of many more terms over a region); the two mean different things and are
#: tuned separately. All of the station (numpy and compiled) uses this one.
TIE_RTOL = 1e-10


def tolerance(values: NDArray[np.float64]) -> float:
    """The absolute tie tolerance among ``values``: :data:`TIE_RTOL` times their largest ``|x|``."""
    # max |x| = max(max x, -min x), without an |x| temporary
    scale = max(float(values.max()), -float(values.min())) if values.size else 0.0
    return TIE_RTOL * max(scale, 1e-300)


def usable_tolerance(e: NDArray[np.float64]) -> float:
    """Tie tolerance of a whole line: scaled by the entries a line can actually use.

    Only positions at which some robot is still willing (``e > 0``) can be occupied, and
    rows decrease (Theorem 1), so they are a prefix of the columns. Scaling by every
    position instead lets the huge ``sinh`` values of unreachable positions (``|e| ~ 1e10``
    at position 200 under ``yg``) swallow real differences.
    """
    usable = max(int((e.max(axis=0) > 0.0).sum()), 1)  # columns where someone is willing
    return tolerance(e[:, :usable])


def pick_best(values: NDArray[np.float64], cands: NDArray[np.int64], p: NDArray[np.float64]) -> int:
    """Position in ``cands`` of the largest value; ties by lower ``p``, then lower index."""
    best = values.max()
    tied = np.flatnonzero(values >= best - tolerance(values))
    if tied.size == 1:
        return int(tied[0])
    order = np.lexsort((cands[tied], p[cands[tied]]))
    return int(tied[order[0]])


def key_order(robots: NDArray[np.int64], p: NDArray[np.float64]) -> NDArray[np.int64]:
    """``robots`` sorted by the tie key ``(p_r, index)``."""
    return robots[np.lexsort((robots, p[robots]))]


def rank_tolerant(
    values: NDArray[np.float64], robots: NDArray[np.int64], p: NDArray[np.float64]
) -> list[int]:
    """Robots by decreasing value, values within the tie tolerance ranked by ``(p, index)``."""
    order = list(robots[np.lexsort((robots, p[robots], -values[robots]))])
    tol = tolerance(values[robots])
    # Merge runs of near-equal values and re-sort each run by the tie key.
    out: list[int] = []
    i = 0
    while i < len(order):
        j = i + 1
        while j < len(order) and values[order[i]] - values[order[j]] <= tol:
            j += 1
        run = np.asarray(order[i:j], dtype=np.int64)
        out.extend(int(r) for r in key_order(run, p))
        i = j
    return out


def canonical_ties_reference(
    e: NDArray[np.float64], p: NDArray[np.float64], line: NDArray[np.int64], tol: float
) -> NDArray[np.int64]:
    """The tie pass in numpy: the documented tie rule applied to an optimal line.

    The reference of :func:`~regret_search_env.station.kernels.canonical_ties_kernel`
    (which the orderings call; this one serves without numba) and its documentation.
    Position by position from the front, the robot placed there is the one with the smallest
    key ``(p, index)`` among those that can be swapped into it (from a later position or from
    the rejected set) without changing ``G`` by more than ``tol``. Such ties are real, not
    only numerical: robots with equal ``p``; a weight ``w`` saturated at ``gamma0`` (the
    ``yg`` preset below ``p ~ 0.3``); every pair under expected value, whose ``G`` ignores the
    order of the kept robots; and, under regret, pairs of positions whose cost differences
    mirror each other (``c_H(n) = -10 n`` with ``c_w = -30`` makes ``e(1) - e(2)``
    independent of ``w``). Finally ties are R: trailing robots whose net advantage is within
    ``tol`` of 0 leave.
    """
    n = p.size
    line = line.copy()
    m = line.size
    out = np.ones(n, dtype=bool)
    out[line] = False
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
        b = int(key_order(cands, p)[0])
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


__all__ = [
    "TIE_RTOL",
    "canonical_ties_reference",
    "key_order",
    "pick_best",
    "rank_tolerant",
    "tolerance",
    "usable_tolerance",
]
