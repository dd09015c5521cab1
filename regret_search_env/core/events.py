"""What happened in a step: :class:`StepEvents`, and the episode's :class:`EventLog`.

The mechanics (:mod:`regret_search_env.core.mechanics`) append one record per step; the
environment exposes the log as ``history``. The order of the fields is that of the phases
of a step (docs/model.md section 6).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass
class Finalisation:
    """A cell's detection became final."""

    robot: int
    cell: int
    declared_present: bool
    correct: bool
    #: ``"robot"`` (option R), ``"rejected"`` (the station turned it away) or ``"human"``.
    by: str


@dataclass
class StepEvents:
    """Everything that happened in one step, in the order of its phases (docs/model.md 6)."""

    step: int
    #: Robots that asked for the human this step.
    requests: list[int] = field(default_factory=list)
    #: Robots that accepted their own detection (option R) this step.
    accepted: list[int] = field(default_factory=list)
    #: The line after the station's ordering (robot ids, position 1 first) and their ``p_r``.
    line: list[int] = field(default_factory=list)
    line_p: list[float] = field(default_factory=list)
    #: Robots the station turned away this step.
    rejections: list[int] = field(default_factory=list)
    #: ``(robot, position)`` of the robots admitted to the line for the first time.
    admissions: list[tuple[int, int]] = field(default_factory=list)
    #: Robots the human served this step.
    services: list[int] = field(default_factory=list)
    #: Robots that were waiting before this step and were placed behind a newcomer.
    overtaken: list[int] = field(default_factory=list)
    #: ``(robot, from_cell, to_cell, cost)`` of every move.
    moves: list[tuple[int, int, int, float]] = field(default_factory=list)
    finalised: list[Finalisation] = field(default_factory=list)
    #: The human's fatigue after this step (it prices the next one); ``None`` without a
    #: fatigue model.
    fatigue: float | None = None


class EventLog(Sequence[StepEvents]):
    """The environment's ``history``: a read-only sequence of :class:`StepEvents`.

    Each step is stored as one tuple of plain values (:meth:`append_record`); its
    :class:`StepEvents` (lists and :class:`Finalisation` records) is made the first time it
    is read and then kept, so repeated reads return the same object. Tuples of
    plain values cost less to make than the step's dozen containers, and the garbage
    collector stops tracking them, so a long history does not slow collections down.

    Args:
        p_correct: ``None``, or the episode's ``(R, H W)`` posteriors ``p_r`` of every cell
            (constant during an episode): then a record holds the cells of the line's robots
            in place of ``line_p``, which is read from ``p_correct`` when the step's events
            are built (the step itself does no lookups for it).
    """

    __slots__ = ("_built", "_p_correct", "_records")

    def __init__(self, p_correct: NDArray[np.float64] | None = None) -> None:
        """An empty history."""
        self._records: list[tuple[Any, ...]] = []
        self._built: dict[int, StepEvents] = {}
        self._p_correct = p_correct

    def append_record(self, record: tuple[Any, ...]) -> None:
        """Add one step: the values of the fields of :class:`StepEvents`, in their order.

        ``finalised`` is a sequence of ``(robot, cell, declared_present, correct, by)``;
        with ``p_correct`` given, ``line_p`` is the sequence of the line's robots' cells.
        """
        self._records.append(record)

    def __len__(self) -> int:
        return len(self._records)

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self._records)))]
        i = index + len(self._records) if index < 0 else index
        if not 0 <= i < len(self._records):
            raise IndexError("history index out of range")
        ev = self._built.get(i)
        if ev is None:
            t, req, acc, line, line_p, rej, adm, srv, ovt, mov, fin, fat = self._records[i]
            p = self._p_correct
            if p is not None:  # line_p holds the cells
                line_p = [float(p[r, c]) for r, c in zip(line, line_p, strict=True)]
            ev = StepEvents(
                t, list(req), list(acc), list(line), list(line_p), list(rej), list(adm),
                list(srv), list(ovt), list(mov), [Finalisation(*f) for f in fin], fat,
            )  # fmt: skip
            self._built[i] = ev
        return ev

    def __eq__(self, other: object) -> bool:
        if isinstance(other, (EventLog, list, tuple)):
            return len(self) == len(other) and all(a == b for a, b in zip(self, other, strict=True))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"EventLog({len(self)} steps)"


__all__ = ["EventLog", "Finalisation", "StepEvents"]
