"""Human-cost schedules ``c_H(n)``: the sure cost of being served at line position ``n``.

docs/model.md section 3: option ``H_n`` costs ``c_H(n)`` for sure, and every schedule must
be strictly decreasing in ``n`` (a later position costs more, because the robot waits
longer). Theorem 1 of the paper, and with it every ordering of the station, relies on that;
so a schedule that is not strictly decreasing is refused, whether it is given as a slope,
as a table or as a callable.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from regret_search_env._validation import check_real, fail


class HumanCostSchedule(ABC):
    """A strictly decreasing schedule ``n -> c_H(n)`` for positions ``n = 1, 2, ...``."""

    #: The largest position the schedule defines (``None``: every positive position).
    max_position: int | None = None

    @abstractmethod
    def __call__(self, n: ArrayLike) -> NDArray[np.float64]:
        """Return ``c_H(n)`` for an array of positions ``n >= 1`` (vectorised)."""

    def values(self, n_positions: int) -> NDArray[np.float64]:
        """Return ``[c_H(1), ..., c_H(n_positions)]``, checked to be finite and decreasing."""
        if self.max_position is not None and n_positions > self.max_position:
            raise fail(
                "number of line positions",
                n_positions,
                f"at most {self.max_position} (the length of the human-cost schedule)",
            )
        return check_decreasing("human_cost", self(np.arange(1, n_positions + 1)))


@dataclass(frozen=True)
class LinearHumanCost(HumanCostSchedule):
    """``c_H(n) = slope * n`` with ``slope < 0`` (the paper's schedule).

    The paper's two scenarios use ``slope = -1.5`` (a fresh operator) and ``slope = -10``
    (a tired one).
    """

    slope: float

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "slope", check_real("human_cost slope", self.slope, high=0.0, high_open=True)
        )

    def __call__(self, n: ArrayLike) -> NDArray[np.float64]:
        """Return ``slope * n`` (a named ``ValueError`` where it would overflow to ``-inf``)."""
        pos = _positions(n)
        if pos.size:
            self._check_finite(float(pos.max()))
        return self.slope * pos

    def values(self, n_positions: int) -> NDArray[np.float64]:
        """Return ``[c_H(1), ..., c_H(n_positions)]`` (decreasing by construction)."""
        self._check_finite(float(n_positions))
        return self.slope * np.arange(1, n_positions + 1, dtype=np.float64)

    def _check_finite(self, n: float) -> None:
        """Refuse positions up to ``n`` whose cost ``slope * n`` overflows (-1e308 did)."""
        if not math.isfinite(self.slope * n):  # Python floats: no overflow warning
            raise fail(
                "human_cost slope",
                self.slope,
                f"a slope whose c_H({n:g}) = slope * {n:g} is finite (>= {-1.7e308 / n:g})",
            )


@dataclass(frozen=True, init=False)
class TabularHumanCost(HumanCostSchedule):
    """An explicit schedule ``[c_H(1), c_H(2), ...]``: finite, ``<= 0``, strictly decreasing.

    Positions beyond the table are undefined and refused: give at least as many entries as
    there are robots that can stand in the line.
    """

    table: tuple[float, ...]

    def __init__(self, table: Sequence[float] | ArrayLike) -> None:
        arr = check_decreasing("human_cost", table).ravel()
        if arr.size == 0:
            raise fail("human_cost", table, "a non-empty strictly decreasing sequence")
        object.__setattr__(self, "table", tuple(float(v) for v in arr))
        object.__setattr__(self, "_array", arr)

    @property
    def max_position(self) -> int:  # type: ignore[override]
        """The table's length."""
        return len(self.table)

    def __call__(self, n: ArrayLike) -> NDArray[np.float64]:
        """Look ``c_H(n)`` up in the table."""
        pos = _positions(n)
        if pos.size and pos.max() > len(self.table):
            raise fail("n", int(pos.max()), f"a position in [1, {len(self.table)}]")
        return self._array[pos.astype(np.int64) - 1]  # type: ignore[attr-defined]


@dataclass(frozen=True)
class CallableHumanCost(HumanCostSchedule):
    """Wraps any vectorised callable ``n -> c_H(n)``; its values are checked when used."""

    function: Callable[[NDArray[np.int64]], ArrayLike]

    def __call__(self, n: ArrayLike) -> NDArray[np.float64]:
        """Evaluate the wrapped callable on an integer array of positions."""
        pos = _positions(n).astype(np.int64)
        out = np.asarray(self.function(pos), dtype=np.float64)
        if out.shape != pos.shape:
            out = np.broadcast_to(out, pos.shape).astype(np.float64)
        return out


HumanCostLike = Union[float, int, Sequence[float], HumanCostSchedule, Callable[..., Any]]


def as_human_cost(value: HumanCostLike) -> HumanCostSchedule:
    """Turn a slope, a table, a schedule or a callable into a :class:`HumanCostSchedule`.

    A real number is the slope of a :class:`LinearHumanCost`; a sequence or array is a
    :class:`TabularHumanCost`; a callable is wrapped and checked whenever it is evaluated.
    """
    if isinstance(value, HumanCostSchedule):
        return value
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        return LinearHumanCost(float(value))
    if callable(value):
        return CallableHumanCost(value)
    if isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes, bytearray)):
        return TabularHumanCost(value)
    raise fail(
        "human_cost", value, "a negative slope, a strictly decreasing sequence, or a callable"
    )


def check_decreasing(name: str, values: ArrayLike) -> NDArray[np.float64]:
    """Check that a schedule's values are finite, ``<= 0`` and strictly decreasing."""
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise fail(name, values, "a sequence of numbers") from None
    if arr.size and not np.isfinite(arr).all():
        raise fail(name, arr, "finite costs")
    if arr.size and arr.max() > 0.0:
        raise fail(name, arr, "costs <= 0 (c_H(n) is a cost)")
    if arr.size > 1 and not (np.diff(arr) < 0.0).all():
        raise fail(name, arr, "a strictly decreasing schedule c_H(1) > c_H(2) > ...")
    return arr


def _positions(n: ArrayLike) -> NDArray[np.float64]:
    pos = np.asarray(n, dtype=np.float64)
    if pos.size and (pos.min() < 1 or not np.array_equal(pos, np.floor(pos))):
        raise fail("n", n, "line positions: integers >= 1")
    return pos
