"""The state of ``B`` episodes at once: the core's state with a leading episode axis.

The core's state is :class:`~regret_search_env.core.state.SearchState`.

Every field means what the field of the same name means in
:class:`~regret_search_env.core.state.SearchState`, with the episode first: per-episode
scalars become ``(B,)`` arrays, per-robot arrays ``(B, R)`` and per-cell arrays
``(B, R, H W)``. The line is ``line[b, :line_len[b]]``; the paths are
``path[b, r, :path_len[b, r]]`` (a path never holds more cells than a region, as every move
goes to an unvisited cell). What only the environment's events and rendering read (the
belief map, the per-step records) is not kept.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from regret_search_env._validation import fail
from regret_search_env.env.observation import OBSERVATION_FIELDS
from regret_search_env.planning.kernels import index_dtype

__all__ = [
    "BatchState",
    "EpisodeView",
    "batch_memory_limit",
    "check_batch_memory",
    "episode_bytes",
]


@dataclass(eq=False)
class BatchState:
    """``B`` episodes of one configuration; see the module docstring for the layout.

    Build it with :meth:`empty`; :class:`~regret_search_env.vector.VectorSearch` fills an
    episode's slot at its reset and steps the active ones.
    """

    # Per cell, (B, R, H W).
    priors: NDArray[np.float64]
    p_correct: NDArray[np.float64]
    local_cost: NDArray[np.float64]
    weights: NDArray[np.float64]  # the station model's w(p_correct) (its separable form)
    observed: NDArray[np.bool_]
    human: NDArray[np.bool_]
    objects: NDArray[np.bool_]
    visited: NDArray[np.bool_]
    final: NDArray[np.bool_]
    declared: NDArray[np.bool_]
    # Per robot, (B, R).
    cell: NDArray[np.int64]
    status: NDArray[np.int64]
    final_count: NDArray[np.int64]
    line: NDArray[np.int64]
    admitted_cost: NDArray[np.float64]
    human_costs: NDArray[np.float64]
    line_x: NDArray[np.float64]  # the station model's terms of the line positions
    line_y: NDArray[np.float64]
    returns: NDArray[np.float64]
    rewards: NDArray[np.float64]  # the last step's
    moving: NDArray[np.bool_]
    end_charges: NDArray[np.float64]
    path_len: NDArray[np.int64]
    found: NDArray[np.int64]  # cells rightly declared "present" (the reward vector's found)
    served: NDArray[np.int64]  # services received
    path: NDArray[np.int32]  # (B, R, H W)
    # Per episode, (B,).
    active: NDArray[np.bool_]
    monotone: NDArray[np.bool_]
    line_len: NDArray[np.int64]
    k_target: NDArray[np.int64]
    fatigue: NDArray[np.float64]  # -1 without a fatigue model
    fatigue_sum: NDArray[np.float64]
    t: NDArray[np.int64]
    n_final: NDArray[np.int64]
    n_declared: NDArray[np.int64]
    services: NDArray[np.int64]
    requests: NDArray[np.int64]
    rejections: NDArray[np.int64]
    queue_sum: NDArray[np.int64]
    overtakes: NDArray[np.int64]
    team_cost: NDArray[np.float64]
    cost_wrong: NDArray[np.float64]
    cost_human: NDArray[np.float64]
    cost_travel: NDArray[np.float64]
    cost_missed: NDArray[np.float64]
    terminated: NDArray[np.bool_]
    truncated: NDArray[np.bool_]

    @classmethod
    def empty(cls, n_envs: int, n_robots: int, n_cells: int) -> BatchState:
        """Zeroed arrays for ``n_envs`` episodes of ``n_robots`` robots and ``n_cells`` cells."""
        cell_shape, robot_shape = (n_envs, n_robots, n_cells), (n_envs, n_robots)
        out: dict[str, Any] = {}
        for f in fields(cls):
            kind = str(f.type)
            dtype = (
                np.float64 if "float64" in kind
                else np.bool_ if "bool" in kind
                else np.int32 if "int32" in kind
                else np.int64
            )  # fmt: skip
            shape = cell_shape if f.name in _CELL_FIELDS else robot_shape
            if f.name in _EPISODE_FIELDS:
                shape = (n_envs,)
            out[f.name] = np.zeros(shape, dtype=dtype)
        return cls(**out)

    @property
    def n_envs(self) -> int:
        """``B``."""
        return int(self.status.shape[0])

    def nbytes(self) -> int:
        """Bytes held by the arrays."""
        return sum(getattr(self, f.name).nbytes for f in fields(self))


_CELL_FIELDS = frozenset(
    ("priors", "p_correct", "local_cost", "weights", "observed", "human", "objects",
     "visited", "final", "declared", "path")
)  # fmt: skip
_EPISODE_FIELDS = frozenset(
    ("active", "monotone", "line_len", "k_target", "fatigue", "fatigue_sum", "t", "n_final",
     "n_declared", "services", "requests", "rejections", "queue_sum", "overtakes", "team_cost",
     "cost_wrong", "cost_human", "cost_travel", "cost_missed", "terminated", "truncated")
)  # fmt: skip


class _Objects:
    """The ``world.objects`` that :func:`~regret_search_env.core.metrics.episode_metrics` reads."""

    __slots__ = ("objects",)

    def __init__(self, objects: NDArray[np.bool_]) -> None:
        self.objects = objects


class EpisodeView:
    """One episode of a :class:`BatchState`, with the fields the episode metrics read.

    :func:`~regret_search_env.core.metrics.episode_metrics` computes the metrics of a
    :class:`~regret_search_env.core.state.SearchState`; this view gives it the same
    fields, as Python numbers, for episode ``b`` of a batch, so both simulators report
    their metrics through one function.
    """

    def __init__(self, state: BatchState, b: int, has_fatigue: bool) -> None:
        """The view of episode ``b`` (its arrays are copies: the slot may be reset later)."""
        self.n_robots, self.n_cells = state.objects.shape[1:]
        self.world = _Objects(state.objects[b].copy())
        self.declared = state.declared[b].copy()
        self.final = state.final[b].copy()
        self.t = int(state.t[b])
        for name in ("services", "requests", "rejections", "queue_sum"):
            setattr(self, name, int(getattr(state, name)[b]))
        for name in ("team_cost", "cost_wrong", "cost_human", "cost_travel", "cost_missed",
                     "fatigue_sum"):  # fmt: skip
            setattr(self, name, float(getattr(state, name)[b]))
        self.fatigue = float(state.fatigue[b]) if has_fatigue else None


def episode_bytes(config: Any) -> int:
    """The bytes one episode of a batch holds (state, planner tables, observations).

    Per robot and cell: four float64 tables, six flags and the path (the state), the DP
    planner's ``h`` values (float64) and ``4 h`` links (of
    :func:`~regret_search_env.planning.kernels.index_dtype`: one byte below 128 cells);
    per robot: the planner's bounds and about twenty numbers of the state.
    """
    r, n, h = config.n_robots, config.cells_per_region, config.horizon
    link = np.dtype(index_dtype(n)).itemsize
    per_cell = 4 * 8 + 6 + 4 + 8 * h + 4 * h * link + 1
    per_robot = 2 * 8 * h + 22 * 8 + 4 * (len(OBSERVATION_FIELDS) + 1)
    return r * (n * per_cell + per_robot)


def batch_memory_limit() -> int:
    """The most bytes a batch may hold: three quarters of the memory (16 GiB if unknown)."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):  # pragma: no cover - not POSIX
        return 16 * 2**30
    return int(0.75 * total)


def check_batch_memory(config: Any, n_envs: int) -> None:
    """Refuse, naming ``n_envs``, a batch that would not fit in memory (before allocating it)."""
    per_episode = episode_bytes(config)
    limit = batch_memory_limit()
    if per_episode * n_envs > limit:
        raise fail(
            "n_envs",
            n_envs,
            f"at most {limit // per_episode:,} episodes: each holds "
            f"{per_episode / 2**10:,.0f} KiB and a batch may use {limit / 2**30:.1f} GiB "
            "(three quarters of this machine's memory)",
        )
