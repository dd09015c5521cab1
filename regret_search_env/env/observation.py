"""The observation vector: a fixed-length, bounded ``float32`` vector per robot.

docs/model.md section 6 asks that it suffices for the analytic agents to act from the observation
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

import gymnasium
import numpy as np
from numpy.typing import NDArray

from regret_search_env.core.state import RobotStatus, SearchState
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
#: The one-hot status entries, in the order of :class:`RobotStatus`'s values (the compiled
#: filling writes entry ``pending + status``: they must be contiguous, in that order).
STATUS_FIELDS = ("pending", "waiting", "exchange", "finished")
if [s.name.lower() for s in sorted(RobotStatus)] != list(STATUS_FIELDS) or [
    INDEX[f] for f in STATUS_FIELDS
] != list(range(INDEX["pending"], INDEX["pending"] + len(STATUS_FIELDS))):
    raise AssertionError("STATUS_FIELDS must follow RobotStatus")  # pragma: no cover

# Indices the compiled filling writes (read as constants when it is compiled).
_PENDING = int(RobotStatus.PENDING)
_P = INDEX["p_correct"]
_OBSERVED = INDEX["observed_present"]
_PRIOR = INDEX["cell_prior"]
_STATUS0 = INDEX[STATUS_FIELDS[0]]
_N_STATUS = len(STATUS_FIELDS)
_LINE_POSITION = INDEX["line_position"]
_LINE_LENGTH = INDEX["line_length"]
_NEXT_HUMAN_COST = INDEX["next_human_cost"]
_DECLARED = INDEX["declared_objects"]
_PROGRESS = INDEX["region_progress"]
_ELAPSED = INDEX["elapsed"]
_FATIGUE = INDEX["fatigue"]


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


def vector_space(space: Any) -> Any:
    """The ``Box`` of the observation vectors inside an observation space of either mode.

    ``space`` itself in the ``"box"`` mode; the ``"observation"`` entry of the ``Dict`` in
    the ``"dict"`` mode (``{"observation": Box, "action_mask": Box}``). Saved policies
    record and check this ``Box``, so a policy acts in both modes.
    """
    if isinstance(space, gymnasium.spaces.Dict):
        return space["observation"]
    return space


class ObservationBuilder:
    """Builds the ``(R, D)`` observations of an episode from its :class:`SearchState`.

    One builder per episode: at construction it gathers the constant entries
    (``c_wrong``, ``sensor_a``, ``sensor_d``) into a template; :meth:`build` then fills the
    rest from the state with :func:`fill_observations`, the compiled filling that the
    batched simulator (:mod:`regret_search_env.vector`) calls for each of its episodes too.
    Every index comes from :data:`INDEX`, i.e. from :data:`OBSERVATION_FIELDS`.
    """

    def __init__(
        self,
        layout: ObservationLayout,
        state: SearchState,
        c_wrong: float,
        sensors: NDArray[np.float64],
    ) -> None:
        """The builder of ``state``'s episode under ``layout``."""
        self.layout = layout
        self.state = state
        n, cells = state.p_correct.shape
        self._observed = state.world.observations.reshape(n, cells)
        self.template = self.constant_part(layout, c_wrong, sensors)
        self._line_pos = line_positions(layout.n_robots)
        self._line_buffer = np.zeros(layout.n_robots, dtype=np.int64)
        self._shape = (layout.n_robots, layout.size)

    @staticmethod
    def constant_part(
        layout: ObservationLayout, c_wrong: float, sensors: NDArray[np.float64]
    ) -> NDArray[np.float32]:
        """The observations' constant part: zeros but ``c_wrong`` and the sensors."""
        out = np.zeros((layout.n_robots, layout.size))
        out[:, INDEX["c_wrong"]] = c_wrong / layout.c_scale
        out[:, INDEX["sensor_a"]] = sensors[:, 0]
        out[:, INDEX["sensor_d"]] = sensors[:, 1]
        return out.astype(np.float32)

    def build(self) -> NDArray[np.float32]:
        """The ``(R, D)`` float32 observations of every robot now."""
        state, layout = self.state, self.layout
        line = state.line
        length = len(line)
        buffer = self._line_buffer  # the line as int64, without building an array
        buffer[:length] = line
        out = np.empty(self._shape, dtype=np.float32)
        fill_observations(
            out, self.template, state.p_correct, self._observed, state.priors, state.cell,
            state.status, buffer, length, self._line_pos, state.final_count,
            float(layout.cells), state.human_costs[min(length, layout.n_robots - 1)],
            layout.c_scale, state.n_declared, state.k_target, state.t, layout.max_steps,
            -1.0 if state.fatigue is None else state.fatigue,
        )  # fmt: skip
        return out


def line_positions(n_robots: int) -> NDArray[np.float32]:
    """The ``line_position`` entry of positions ``1..R``: ``position / R`` as float32."""
    return (np.arange(1, n_robots + 1) / n_robots).astype(np.float32)


def fill_observations(out, template, p_correct, observed, priors, cells, status, line, length,
                      line_pos, final_count, n_cells, next_cost, c_scale, n_declared,
                      k_target, t, max_steps, fatigue):  # fmt: skip
    """Write one episode's ``(R, D)`` observations into ``out`` (compiled with numba).

    The one filling of the package: :class:`ObservationBuilder` calls it for the
    environment and :mod:`regret_search_env.vector` for each episode of a batch. Entries
    are cast to float32 from the same float64 values either way. ``p_correct``, ``observed``
    and ``priors`` are ``(R, H W)``; ``line[:length]`` the line; ``next_cost`` is
    ``c_H(L + 1)`` (or ``c_H(R)`` for a full line); ``fatigue`` is written only when the
    layout has the entry (``out`` is wide enough).
    """
    n = out.shape[0]
    length_obs = length / n
    next_obs = next_cost / c_scale
    declared = min(1.0, n_declared / k_target) if k_target else 0.0
    elapsed = min(1.0, t / max_steps)
    for r in range(n):
        for c in range(out.shape[1]):
            out[r, c] = template[r, c]
        cell, x = cells[r], status[r]
        if x == _PENDING:  # p_correct and observed_present: pending robots only
            out[r, _P] = p_correct[r, cell]
            out[r, _OBSERVED] = 1.0 if observed[r, cell] else 0.0
        else:
            out[r, _P] = 0.0
            out[r, _OBSERVED] = 0.0
        out[r, _PRIOR] = priors[r, cell]
        for s in range(_N_STATUS):
            out[r, _STATUS0 + s] = 1.0 if s == x else 0.0
        out[r, _LINE_LENGTH] = length_obs
        out[r, _NEXT_HUMAN_COST] = next_obs
        out[r, _DECLARED] = declared
        out[r, _PROGRESS] = final_count[r] / n_cells
        out[r, _ELAPSED] = elapsed
        if out.shape[1] > _FATIGUE:
            out[r, _FATIGUE] = fatigue
    for pos in range(length):
        out[line[pos], _LINE_POSITION] = line_pos[pos]


try:
    import numba as _numba
except ImportError:  # pragma: no cover - numba is a core dependency
    pass
else:
    fill_observations = _numba.njit(cache=True, nogil=True)(fill_observations)
