"""The station's tie rule in numpy: tolerances, ranking by the tie key (docs/model.md section 5).

The model breaks every tie "by lower ``p_r``, then lower robot index"; values within a
relative tolerance of :data:`TIE_RTOL` count as tied (see :mod:`regret_search_env.station`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: Relative tolerance under which two values count as a tie.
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


__all__ = ["TIE_RTOL", "key_order", "pick_best", "rank_tolerant", "tolerance", "usable_tolerance"]
