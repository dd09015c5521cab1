"""The station's entry points: the line order of a decision model (docs/model.md section 5).

:func:`order_line` validates its arguments, builds the net-advantage matrix
(:func:`net_advantage_matrix`) and hands it to :func:`order_from_matrix`, which runs one of
the methods of :mod:`regret_search_env.station.orderings`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from regret_search_env._validation import check_choice, check_probabilities, fail
from regret_search_env.decision.models import (
    DecisionModel,
    ExpectedValueModel,
    RegretModel,
    check_cost_scalars,
)
from regret_search_env.decision.schedules import HumanCostLike, as_human_cost
from regret_search_env.station.orderings import (
    order_brute_force,
    order_compiled,
    order_fifo,
    order_optimal,
    order_optimal_compiled,
    order_paper,
    order_sorted,
)

#: The ordering methods accepted by :func:`order_line`.
METHODS: tuple[str, ...] = ("paper", "optimal", "brute_force", "fifo", "sorted")
#: Largest line ``"brute_force"`` accepts.
BRUTE_FORCE_MAX = 8
#: Models whose net advantage has the structure ``"sorted"`` relies on (see
#: :mod:`regret_search_env.station.orderings`).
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
    ``"paper"``, ``"fifo"`` and ``"optimal"`` on short lines run compiled
    (:mod:`~regret_search_env.station.kernels`), with the same results as their numpy
    references in :mod:`~regret_search_env.station.orderings`, which serve otherwise.
    """
    n = p.size
    if n == 0:
        empty = np.zeros(0, dtype=np.int64)
        return LineOrder(empty, empty, 0.0, method)
    if method == "optimal":
        compiled = order_optimal_compiled(e, p)
        if compiled is not None:
            return LineOrder(compiled[0], compiled[1], compiled[2], method)
        line = order_optimal(e, p)
    elif method == "paper":
        line = order_compiled(e, p, method)
        if line is None:
            line = order_paper(e, p)
    elif method == "brute_force":
        line = order_brute_force(e, p)
    elif method == "fifo":
        line = order_compiled(e, p, method)
        if line is None:
            line = order_fifo(e)
    elif method == "sorted":
        line = order_sorted(e, p)
    else:  # pragma: no cover - guarded by check_choice in order_line
        raise fail("method", method, "one of " + ", ".join(METHODS))
    return line_order(e, n, line, method)


def line_order(e: NDArray[np.float64], n: int, line: list[int], method: str) -> LineOrder:
    """The :class:`LineOrder` of ``line``: the others rejected, ``G`` summed by numpy.

    The compiled ``"optimal"`` path (:func:`.order_optimal_compiled`) builds the same three
    values itself; this is the reference it is tested against.
    """
    line_arr = np.asarray(line, dtype=np.int64)
    out = np.ones(n, dtype=bool)
    out[line_arr] = False
    value = float(e[line_arr, np.arange(line_arr.size)].sum()) if line_arr.size else 0.0
    return LineOrder(line_arr, np.flatnonzero(out).astype(np.int64), value, method)


__all__ = [
    "BRUTE_FORCE_MAX",
    "METHODS",
    "SORTED_MODELS",
    "LineOrder",
    "line_order",
    "net_advantage_matrix",
    "order_from_matrix",
    "order_line",
]
