"""The observation vector: a fixed-length, bounded ``float32`` vector per robot.

SPEC section 6 asks that it suffices for the analytic agents to act from the observation
alone. :data:`OBSERVATION_FIELDS` is the single source of truth for the layout; the table
in :class:`~regret_search_env.env.regret_search.RegretSearchEnv`'s docstring documents it
and a test keeps the two in step. Bump :data:`OBSERVATION_VERSION` whenever the layout
changes: saved policies record it and refuse to load against another layout.

A configuration with a fatigue model (:class:`~regret_search_env.human.FatigueModel`)
appends one entry, :data:`FATIGUE_FIELD`, after the sixteen: the human's fatigue, which
sets the costs of the next step. It is appended only there, so the layout of every other
configuration (and the policies trained on it) is unchanged; saved policies record the
field names, so a policy trained with fatigue refuses a layout without it and vice versa.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from regret_search_env.human import FatigueModel

if TYPE_CHECKING:  # pragma: no cover
    from regret_search_env.env.config import ScenarioConfig

#: Version of the observation layout (recorded with saved policies).
OBSERVATION_VERSION = 1

#: ``(name, low, high, meaning)`` of every entry, in order.
OBSERVATION_FIELDS: tuple[tuple[str, float, float, str], ...] = (
    ("p_correct", 0.0, 1.0, "posterior that the pending detection is correct (0 if none)"),
    ("observed_present", 0.0, 1.0, "the pending observation reads 'present'"),
    ("cell_prior", 0.0, 1.0, "prior q of the robot's current cell"),
    ("pending", 0.0, 1.0, "the robot must decide this step"),
    ("waiting", 0.0, 1.0, "the robot stands in the line"),
    ("exchange", 0.0, 1.0, "the robot left the line last step and moves in this one"),
    ("finished", 0.0, 1.0, "the robot's region has no unvisited cell left"),
    ("line_position", 0.0, 1.0, "own line position / R (0 when not in the line)"),
    ("line_length", 0.0, 1.0, "robots in the line / R"),
    ("next_human_cost", -1.0, 0.0, "c_H(L + 1) / c_scale for the line length L"),
    ("c_wrong", -1.0, 0.0, "c_w / c_scale"),
    ("declared_objects", 0.0, 1.0, "cells the team declared 'present' / K"),
    ("region_progress", 0.0, 1.0, "finalised cells of the robot's region / (H W)"),
    ("elapsed", 0.0, 1.0, "steps so far / max_steps"),
    ("sensor_a", 0.0, 1.0, "the robot's true-negative rate a_r"),
    ("sensor_d", 0.0, 1.0, "the robot's true-positive rate d_r"),
)
#: The entry appended after :data:`OBSERVATION_FIELDS` when the configuration has a fatigue
#: model (float32-exact: the environment stores fatigue rounded to float32).
FATIGUE_FIELD: tuple[str, float, float, str] = (
    "fatigue",
    0.0,
    1.0,
    "the human's fatigue f, which sets c_H of the next step (only with a fatigue model)",
)
#: Index of every entry by name (``fatigue`` exists only in layouts with a fatigue model).
INDEX: dict[str, int] = {f[0]: i for i, f in enumerate((*OBSERVATION_FIELDS, FATIGUE_FIELD))}
#: Entries 3..6 (pending, waiting, exchange, finished) for each robot status 0..3.
_ONE_HOT = np.eye(4)


@dataclass(frozen=True)
class ObservationLayout:
    """The observation layout of one configuration, with its normalising constants.

    Attributes:
        n_robots: ``R``, the scale of line positions and lengths.
        c_scale: ``max(|c_w|, |c_H(R)|)``, the scale of the two costs; with a fatigue model
            ``c_H(R)`` of the exhausted human (the costliest schedule it can reach), so that
            ``next_human_cost`` stays in ``[-1, 0]`` at every fatigue.
        human_costs: ``c_H(1..R)`` (with a fatigue model: at the initial fatigue).
        n_objects: ``K``, the scale of declared objects.
        cells: ``H W``, the scale of the region progress.
        max_steps: The scale of the elapsed time.
        fatigue: The configuration's fatigue model (adds the ``fatigue`` entry), or ``None``.
    """

    n_robots: int
    c_scale: float
    human_costs: NDArray[np.float64]
    n_objects: int
    cells: int
    max_steps: int
    version: int = OBSERVATION_VERSION
    fatigue: FatigueModel | None = None

    @classmethod
    def for_config(cls, cfg: ScenarioConfig) -> ObservationLayout:
        """The layout of a configuration."""
        fatigue = cfg.fatigue
        if fatigue is None:
            costs = cfg.schedule.values(cfg.n_robots)
            worst = abs(float(costs[-1]))
        else:
            costs = fatigue.costs(fatigue.start(), cfg.n_robots)
            worst = abs(float(fatigue.costs(1.0, cfg.n_robots)[-1]))
        scale = max(abs(cfg.c_wrong), worst)
        return cls(
            cfg.n_robots,
            scale,
            costs,
            cfg.n_objects,
            cfg.cells_per_region,
            cfg.max_steps,
            fatigue=fatigue,
        )

    @property
    def fields(self) -> tuple[tuple[str, float, float, str], ...]:
        """``(name, low, high, meaning)`` of every entry of this layout, in order."""
        if self.fatigue is None:
            return OBSERVATION_FIELDS
        return (*OBSERVATION_FIELDS, FATIGUE_FIELD)

    @property
    def size(self) -> int:
        """Length of the vector."""
        return len(self.fields)

    @property
    def low(self) -> NDArray[np.float32]:
        """Lower bounds of the ``Box``."""
        return np.array([f[1] for f in self.fields], dtype=np.float32)

    @property
    def high(self) -> NDArray[np.float32]:
        """Upper bounds of the ``Box``."""
        return np.array([f[2] for f in self.fields], dtype=np.float32)

    def next_human_cost(self, line_length: int) -> float:
        """``c_H(L + 1)`` at the initial fatigue, for a line of ``L`` robots.

        With a fatigue model the cost moves during an episode: use :meth:`human_cost_at`.
        """
        return float(self.human_costs[min(line_length, self.n_robots - 1)])

    def human_cost_at(
        self, obs: NDArray[np.floating], position: NDArray[np.integer] | None = None
    ) -> NDArray[np.float64]:
        """``c_H`` of ``position`` (default: the next free one, ``L + 1``) for each row of ``obs``.

        Exact: ``L`` is recovered from the line length, and with a fatigue model the
        fatigue entry holds the environment's fatigue without rounding (it is stored as a
        float32), so this is the very cost the environment charges at that position now.
        Positions beyond ``R`` are read as ``R`` (a line never holds more robots).
        """
        obs = np.asarray(obs)
        if position is None:
            position = self.line_length(obs) + 1
        pos = np.minimum(np.asarray(position, dtype=np.int64), self.n_robots)
        if self.fatigue is None:
            return self.human_costs[pos - 1]
        f = obs[..., INDEX["fatigue"]].astype(np.float64)
        fatigue = self.fatigue
        # The float64 expressions of FatigueModel.slope and FatigueModel.costs, vectorised.
        slope = fatigue.fresh_slope + f * (fatigue.tired_slope - fatigue.fresh_slope)
        return slope * pos.astype(np.float64)

    def line_length(self, obs: NDArray[np.floating]) -> NDArray[np.int64]:
        """Recover the exact line length ``L`` from observations (any leading shape)."""
        return np.rint(np.asarray(obs)[..., INDEX["line_length"]] * self.n_robots).astype(np.int64)

    def build_fast(self, env: Any) -> NDArray[np.float32]:
        """:meth:`build` from the fast path's per-episode tables (the same values).

        Entries 0..6 depend only on the robot, its cell and its status: they are gathered
        from ``env._obs_table`` (:meth:`entry_table`); the rest come from counters the fast
        path keeps. A test compares it with :meth:`build` at every step.
        """
        line = env._line
        buffer = env._line_buffer  # the line as int64, without building an array
        for pos, r in enumerate(line):
            buffer[pos] = r
        k = env._k_target
        out = np.empty((self.n_robots, self.size), dtype=np.float32)
        _fill(
            out, env._obs_table, env._obs_template, env._cell, env._status, buffer, len(line),
            env._line_pos, env._final_frac,
            len(line) / self.n_robots,
            env._next_cost_obs[len(line)],  # c_H(len(line) + 1) / c_scale at this fatigue
            min(1.0, env._n_declared / k) if k else 0.0,
            min(1.0, env._t / self.max_steps),
            -1.0 if env._fatigue is None else env._fatigue,
        )  # fmt: skip
        return out

    def entry_table(self, env: Any) -> NDArray[np.float32]:
        """Entries 0..6 for every robot, cell and status: ``(R, H W, 4, 7)`` float32."""
        n, cells = env._p_correct_map.shape
        table = np.zeros((n, cells, 4, 7))
        table[:, :, 0, 0] = env._p_correct_map  # p_correct and observed_present: pending only
        table[:, :, 0, 1] = env._obs_present
        table[:, :, :, 2] = env._priors[:, :, None]
        table[:, :, :, 3:7] = _ONE_HOT
        return table.astype(np.float32)

    def template(self, env: Any) -> NDArray[np.float32]:
        """The observations' constant part: zeros but ``c_wrong`` (10) and the sensors."""
        out = np.zeros((self.n_robots, self.size))
        out[:, 10] = env.config.c_wrong / self.c_scale
        out[:, 14:16] = env._sensors
        return out.astype(np.float32)

    def build(self, env: Any) -> NDArray[np.float32]:
        """The ``(R, D)`` observations of every robot of ``env`` (a ``RegretSearchEnv``)."""
        from regret_search_env.env.regret_search import RobotStatus

        n = self.n_robots
        rows = np.arange(n)
        cell = env._cell
        status = env._status
        pending = status == RobotStatus.PENDING
        out = np.zeros((n, self.size), dtype=np.float64)
        out[:, 0] = np.where(pending, env._p_correct_map[rows, cell], 0.0)
        out[:, 1] = np.where(pending, env._obs_present[rows, cell], 0.0)
        out[:, 2] = env._priors[rows, cell]
        out[:, 3] = pending
        out[:, 4] = status == RobotStatus.WAITING
        out[:, 5] = status == RobotStatus.EXCHANGE
        out[:, 6] = status == RobotStatus.FINISHED
        line = env._line
        if line:
            out[np.asarray(line), 7] = np.arange(1, len(line) + 1) / n
        out[:, 8] = len(line) / n
        out[:, 9] = float(env._human_costs[min(len(line), n - 1)]) / self.c_scale
        out[:, 10] = env.config.c_wrong / self.c_scale
        k = env._k_target
        out[:, 11] = min(1.0, np.count_nonzero(env._declared) / k) if k else 0.0
        out[:, 12] = env._final.sum(axis=1) / self.cells
        out[:, 13] = min(1.0, env._t / self.max_steps)
        out[:, 14:16] = env._sensors
        if self.fatigue is not None:
            out[:, INDEX["fatigue"]] = env._fatigue
        return out.astype(np.float32)


def _fill(out, table, template, cells, status, line, length, line_pos, final_frac, length_obs,
          next_cost, declared, elapsed, fatigue):  # fmt: skip
    """The observations of :meth:`ObservationLayout.build_fast` (compiled with numba).

    ``fatigue`` is written to entry 16 when the layout has it (``out`` is 17 wide).
    """
    for r in range(out.shape[0]):
        for c in range(out.shape[1]):
            out[r, c] = template[r, c]
        cell, state = cells[r], status[r]
        for c in range(7):
            out[r, c] = table[r, cell, state, c]
        out[r, 8] = length_obs
        out[r, 9] = next_cost
        out[r, 11] = declared
        out[r, 12] = final_frac[r]
        out[r, 13] = elapsed
        if out.shape[1] > 16:
            out[r, 16] = fatigue
    for pos in range(length):
        out[line[pos], 7] = line_pos[pos]


try:
    import numba as _numba
except ImportError:  # pragma: no cover - numba is a core dependency
    pass
else:
    _fill = _numba.njit(cache=True, nogil=True)(_fill)
