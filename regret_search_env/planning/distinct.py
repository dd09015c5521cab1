"""The DP's look-ahead without revisits (``revisits=False``, docs/model.md section 7).

The exact programme over distinct planned cells would carry the set of planned cells in its
state, exponential in ``h``; :func:`distinct_rollout` is the documented approximation, a
*greedy-distinct rollout*: each first move ``j`` is valued ``c_ij + l_j`` plus ``h - 1``
further steps, each to the cell maximising ``c + l`` among the unvisited cells not yet in
that plan (ties to the lowest index within
:data:`~regret_search_env.planning.api.TIE_RTOL`); the robot takes the best-valued first
move. Exact for ``h <= 2``, a lower bound on the exact distinct value beyond. Numpy,
``O(h |A|^2)`` per move, about :data:`DISTINCT_BYTES_PER_PAIR` bytes per pair of cells.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from regret_search_env._validation import MEMORY_LIMIT_BYTES, fail
from regret_search_env.planning.api import TIE_RTOL, argmax_or_none

__all__ = ["DISTINCT_BYTES_PER_PAIR", "check_distinct_memory", "distinct_rollout"]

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


def distinct_rollout(
    idx: NDArray[np.int64],
    top: NDArray[np.float64],
    sub: NDArray[np.float64] | None,
    horizon: int,
) -> tuple[float, list[int]]:
    """The best first move's rollout: its value and its planned cells (``idx`` entries).

    Every first move is rolled out at once: row ``j`` of the working arrays is the plan
    that starts with ``idx[j]``, extended ``horizon - 1`` times to its best cell not yet
    used (``-inf`` gains mark used cells; a plan with no cell left stops).

    Args:
        idx: The candidate cells ``A`` minus the current cell, ascending (at least one).
        top: The first-move gains ``c_ij + l_j`` from the current cell, one per ``idx``.
        sub: The ``|idx| x |idx|`` gains ``c_jk + l_k`` (``-inf`` on the diagonal), or
            ``None`` when ``idx`` holds one cell.
        horizon: The planning horizon ``h >= 1``.
    """
    m = idx.size
    value = top.copy()
    rows = np.arange(m)
    used = np.zeros((m, m), dtype=bool)
    used[rows, rows] = True
    pos = rows.copy()
    steps = [pos.copy()]
    for _ in range(min(horizon, m) - 1):
        assert sub is not None
        gain = np.where(used, -np.inf, sub[pos])
        best = gain.max(axis=1)
        tol = TIE_RTOL * np.maximum(1.0, np.abs(best))
        nxt = np.argmax(gain >= (best - tol)[:, None], axis=1)  # lowest index in tol
        value += best
        used[rows, nxt] = True
        pos = nxt
        steps.append(pos.copy())
    first = argmax_or_none(value)
    assert first is not None  # every value is finite: m >= 1 and h >= 1
    return float(value[first]), [int(idx[step[first]]) for step in steps]
