"""The regret_search environment: one human, many search robots, a station that orders them.

See :class:`RegretSearchEnv` for the full description (Gymnasium-style), and
:mod:`regret_search_env.regret_search_v0` for the PettingZoo entry points.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from pettingzoo import ParallelEnv

from regret_search_env._validation import check_choice, check_int, fail
from regret_search_env.beliefs import detection_accuracy, posterior_correct, posterior_present
from regret_search_env.decision.models import DecisionModel, ExpectedValueModel, RegretModel
from regret_search_env.decision.presets import DEFAULT_PRESET
from regret_search_env.env.config import ScenarioConfig, check_memory
from regret_search_env.env.observation import OBSERVATION_FIELDS, ObservationLayout
from regret_search_env.planners import (
    HAVE_KERNEL,
    DPPlanner,
    RegionDistances,
    make_planner,
)
from regret_search_env.station import (
    BRUTE_FORCE_MAX,
    HAVE_LINE_KERNEL,
    METHODS,
    SORTED_MODELS,
    LineOrder,
    _line_kernel,
    order_from_matrix,
)
from regret_search_env.world import World

#: Largest seed :meth:`RegretSearchEnv.reset` accepts: seeds are integers in
#: ``[0, 2**63 - 1]`` (they fit an int64 in result files and arrays).
MAX_SEED = 2**63 - 1


class ResetNeededError(gymnasium.error.ResetNeeded, RuntimeError):
    """An inspection method (``state()``, ``line``, ``robot_cell()``, ...) ran before ``reset()``.

    Raised with the message ``call reset() before <method>`` (and by ``step()`` before
    ``reset()`` or after the episode ended). It is Gymnasium's
    :class:`gymnasium.error.ResetNeeded` and a :class:`RuntimeError` (what ``step()``,
    ``render()`` and ``metrics()`` raised before reset), so either ``except`` catches it.
    """


class RobotStatus(IntEnum):
    """What a robot is doing at the start of a step."""

    #: It has observed its cell and must decide: R (0) or H (1).
    PENDING = 0
    #: It stands in the station's line.
    WAITING = 1
    #: It left the line (served or rejected) in the previous step and moves in this one.
    EXCHANGE = 2
    #: Its region has no unvisited cell left.
    FINISHED = 3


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
    """Everything that happened in one step, in the order of SPEC section 6."""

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
    """The fast path's ``history``: a read-only sequence of :class:`StepEvents`.

    Each step is stored as one tuple of plain values; its :class:`StepEvents` (lists and
    :class:`Finalisation` records, as the reference path builds them) is made the first
    time it is read and then kept, so repeated reads return the same object. Tuples of
    plain values cost less to make than the step's dozen containers, and the garbage
    collector stops tracking them, so a long history does not slow collections down.
    """

    __slots__ = ("_built", "_records")

    def __init__(self) -> None:
        """An empty history."""
        self._records: list[tuple[Any, ...]] = []
        self._built: dict[int, StepEvents] = {}

    def _append_record(self, record: tuple[Any, ...]) -> None:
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


class RegretSearchEnv(ParallelEnv):
    """Human-multi-robot search where robots ask a human for help with a regret model.

    ## Description

    The model of L. Jiang and Y. Wang, *Respect Your Emotion: Human-Multi-Robot Teaming based
    on Regret Decision Model* (IEEE CASE 2019), as fixed by ``SPEC.md``. ``R`` robots each
    search their own rectangular region of ``H x W`` cells for objects (``K`` in the whole
    domain, a known number). At every cell a robot's noisy sensor gives a detection; the
    robot then either accepts it (option R: free if right, ``c_w`` if wrong) or asks the
    human operator to check the cell (option H: a sure cost ``c_H(n)`` that grows with its
    position ``n`` in the human's line). The station orders the line with its own decision
    model (:mod:`regret_search_env.station`), may reject requests, and the human serves
    ``k`` robots per step. Robots plan their path with a receding-horizon dynamic programme
    that trades expected detection cost against travel (:mod:`regret_search_env.planners`).

    ## Agents

    ``robot_0 ... robot_{R-1}``. All agents live until the episode ends for all of them.

    ## Action Space

    ``Discrete(2)`` per robot: ``0`` = option R (accept own detection), ``1`` = option H
    (request the human). Only a robot with a pending detection acts; every other robot's
    action is ignored, which ``infos[agent]["action_mask"]`` says (``[1, 0]``: only the
    no-op ``0`` is meaningful; ``[1, 1]`` when the robot decides). An action must be given
    for every live agent.

    ## Observation Space

    A ``Box`` of ``float32``, the same layout for every robot, every entry normalised and
    inside the declared bounds:

    ====  ==================  =========  =====================================================
    idx   name                range      meaning
    ====  ==================  =========  =====================================================
    0     p_correct           [0, 1]     ``p_r``: posterior that the pending detection is
                                         correct (0 when nothing is pending)
    1     observed_present    {0, 1}     the pending observation is ``o_p`` ("present")
    2     cell_prior          [0, 1]     prior ``q`` of the robot's current cell
    3     pending             {0, 1}     the robot must decide this step
    4     waiting             {0, 1}     the robot stands in the line
    5     exchange            {0, 1}     the robot left the line last step (moves this step)
    6     finished            {0, 1}     the robot's region has no unvisited cell left
    7     line_position       [0, 1]     own position / R (0 when not in the line)
    8     line_length         [0, 1]     robots in the line / R
    9     next_human_cost     [-1, 0]    ``c_H(L + 1) / c_scale``, ``L`` the line length
    10    c_wrong             [-1, 0)    ``c_w / c_scale``
    11    declared_objects    [0, 1]     cells the team declared "present" / K
    12    region_progress     [0, 1]     finalised cells of the robot's region / (H W)
    13    elapsed             [0, 1]     steps so far / max_steps
    14    sensor_a            [0, 1]     the robot's true-negative rate ``a_r``
    15    sensor_d            [0, 1]     the robot's true-positive rate ``d_r``
    16    fatigue             [0, 1]     only with a fatigue model: the human's fatigue ``f``,
                                         which sets ``c_H`` in the next step
    ====  ==================  =========  =====================================================

    ``c_scale = max(|c_w|, |c_H(R)|)`` (with fatigue: ``c_H(R)`` of the exhausted human). An
    agent that knows the configuration recovers the exact costs: ``c_H(L + 1)`` from the line
    length (and the fatigue), ``c_w`` and ``c_range`` from the configuration (see
    :meth:`ObservationLayout.human_cost_at
    <regret_search_env.env.observation.ObservationLayout.human_cost_at>`).

    ## Rewards

    Each robot's reward in a step is the cost it incurred in that step: ``c_w`` when a
    detection of its region became final and is wrong (by its own choice, by the station's
    rejection, or by a mistaken human check), ``c_H(n)`` when it is admitted to the line at
    position ``n``, and ``kappa * dist`` for its move. The rewards of an episode sum to its
    team cost (``metrics()["team_cost"]``).

    ## Fatigue

    With ``config.fatigue`` (a :class:`~regret_search_env.human.FatigueModel`) the human
    tires: after the service of each step the fatigue becomes
    ``f <- (1 - rate) f + rate * services / k`` and ``c_H(n) = (fresh + f (tired - fresh)) n``
    prices the next step (the station's ordering, the admissions' costs, the observations).
    ``fatigue`` (property), ``StepEvents.fatigue`` and ``metrics()["fatigue_mean"]`` report it.

    ## Starting State

    A world (priors ``q ~ U[prior_range]``, ``K`` objects drawn proportionally to ``q``, each
    cell's sensor reading and human check) is drawn from the reset seed, or given
    explicitly. Each robot stands on its start cell (default top-left) and has observed it.

    ## Episode End

    Termination (for all agents) when the team has declared ``K`` cells "present" (with
    ``K >= 1``) or when every cell is finalised. Truncation at ``max_steps``.

    ## Arguments

    ``config`` (a :class:`~regret_search_env.env.config.ScenarioConfig`), ``station``
    (``"regret"``, ``"ev"`` or a :class:`~regret_search_env.decision.DecisionModel`),
    ``regret_preset`` (the preset of a ``"regret"`` station), ``ordering`` (a method of
    :func:`~regret_search_env.station.order_line`), ``render_mode`` (``"ansi"``,
    ``"rgb_array"``, ``"human"``), ``world`` (an explicit
    :class:`~regret_search_env.world.World`, used instead of drawing one at every reset),
    ``reference`` (keyword, default False: step with the plain reference implementation
    instead of the fast path, whose numba kernels plan, order the ``paper``/``fifo`` line
    and fill the observations; trajectories are identical, a test checks it). Build it
    through :func:`regret_search_env.regret_search_v0.parallel_env`.

    ## Scenarios

    ``high_accuracy_low_cost`` (a = d = 0.7, ``c_H(n) = -1.5 n``), ``low_accuracy_high_cost``
    (a = d = 0.5, ``c_H(n) = -10 n``), ``path_planning`` (one robot, 20 x 20 cells, h = 50) and
    ``fatigue`` (``high_accuracy_low_cost`` with a human whose slope tires from -1.5 toward
    -10); see :data:`regret_search_env.env.config.SCENARIOS`.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "name": "regret_search_v0",
        "render_modes": ["ansi", "rgb_array", "human"],
        "render_fps": 4,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        config: ScenarioConfig | None = None,
        station: str | DecisionModel = "regret",
        ordering: str = "paper",
        render_mode: str | None = None,
        regret_preset: str | None = None,
        world: World | None = None,
        *,
        reference: bool = False,
    ) -> None:
        """Build the environment; see the class docstring for every argument."""
        #: Step with the plain reference implementation (numpy DP, numpy station, array
        #: bookkeeping) instead of the fast path; both give identical trajectories.
        self.reference = bool(reference)
        self.config = config if config is not None else ScenarioConfig.from_scenario()
        if not isinstance(self.config, ScenarioConfig):
            raise fail("config", config, "a ScenarioConfig")
        self.station_model = _station_model(station, regret_preset)
        self.ordering = check_choice("ordering", ordering, METHODS)
        # The env orders through order_from_matrix, which skips order_line's own guards:
        # repeat them here, or "brute_force" enumerates R! lines at every step (10 robots:
        # millions) and "sorted" silently misorders a model without its structure.
        if ordering == "brute_force" and self.config.n_robots > BRUTE_FORCE_MAX:
            raise fail(
                "ordering",
                ordering,
                f"'brute_force' only with n_robots <= {BRUTE_FORCE_MAX} "
                f"(n_robots = {self.config.n_robots})",
            )
        if ordering == "sorted" and not isinstance(self.station_model, SORTED_MODELS):
            raise fail(
                "ordering", ordering, "'sorted' only with a RegretModel or ExpectedValueModel"
            )
        if render_mode is not None:
            check_choice("render_mode", render_mode, tuple(self.metadata["render_modes"]))
        if render_mode in ("rgb_array", "human"):  # the frame too, before any is drawn
            cfg = self.config
            check_memory(
                cfg.n_robots, cfg.region_shape, cfg.layout, cfg.horizon, cfg.max_steps,
                render=True, layout_given="layout" not in getattr(cfg, "_derived", ()),
            )  # fmt: skip
        self.render_mode = render_mode
        if world is not None:
            _check_world(world, self.config)
        self._fixed_world = world
        self._np_random: np.random.Generator | None = None

        cfg = self.config
        n = cfg.n_robots
        self.possible_agents = [f"robot_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._agent_index = {a: i for i, a in enumerate(self.possible_agents)}
        self.layout = ObservationLayout.for_config(cfg)
        self._observation_spaces = {
            a: spaces.Box(self.layout.low, self.layout.high, dtype=np.float32)
            for a in self.possible_agents
        }
        self._action_spaces = {a: spaces.Discrete(2) for a in self.possible_agents}
        # state() is every observation concatenated; PettingZoo pairs state() with a
        # state_space (its state_test and wrappers read it), which was missing.
        self.state_space = spaces.Box(
            np.tile(self.layout.low, n), np.tile(self.layout.high, n), dtype=np.float32
        )
        self.planner = make_planner(cfg.planner, cfg.region_shape, cfg.horizon, cfg.kappa)
        # Distances by cell offset: O(H W) memory (a full matrix took 8 GiB at 100 x 100).
        self._dist = RegionDistances(cfg.region_shape)
        self._human_costs = cfg.schedule.values(n)  # c_H(1..R), now (fatigue moves it)
        #: The human's fatigue (``None`` without a fatigue model), float32-exact.
        self._fatigue: float | None = None if cfg.fatigue is None else cfg.fatigue.start()
        self._sensors = cfg.sensors
        self.world: World | None = None
        self._renderer: Any = None
        self.timings = {"planner": 0.0, "station": 0.0, "total": 0.0}
        #: The events of every step of the episode (a list on the reference path, an
        #: :class:`EventLog` on the fast path: the same events, read-only).
        self.history: Sequence[StepEvents] = []
        self._setup_fast_path()

    # -- PettingZoo API ---------------------------------------------------------------------
    def observation_space(self, agent: str) -> spaces.Box:
        """The observation space of ``agent`` (see the class docstring's table)."""
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        """``Discrete(2)``: 0 = accept own detection (R), 1 = request the human (H)."""
        return self._action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, NDArray[np.float32]], dict[str, dict[str, Any]]]:
        """Start an episode: draw (or take) the world and observe every start cell.

        Args:
            seed: ``None`` (continue the generator) or an integer in ``[0, MAX_SEED]``.
            options: ``None`` or a dict (no option is read).

        Raises:
            ValueError: If ``seed`` or ``options`` is invalid (the message names it).
        """
        if seed is not None:
            check_int("seed", seed, low=0, high=MAX_SEED)
            seed = int(seed)
        if options is not None and not isinstance(options, dict):
            raise fail("options", options, "None or a dict")
        cfg = self.config
        if self._fixed_world is not None:
            self.world = self._fixed_world
        else:
            # Gymnasium/PettingZoo convention: a seed re-seeds the generator; ``seed=None``
            # continues it (a fresh one only on the very first reset), so the worlds of a
            # run seeded once, as vectorised trainers do, are reproducible. Drawing a
            # fresh unseeded generator at every reset made them irreproducible.
            if seed is not None or self._np_random is None:
                self._np_random = np.random.default_rng(seed)
            self.world = World.generate(
                self._np_random,
                n_robots=cfg.n_robots,
                region_shape=cfg.region_shape,
                n_objects=cfg.n_objects,
                prior_range=cfg.prior_range,
                sensors=self._sensors,
                human_accuracy=cfg.human_accuracy,
            )
        w = self.world
        n, cells = cfg.n_robots, cfg.cells_per_region
        self._priors = w.priors.reshape(n, cells)
        self._objects = w.objects.reshape(n, cells)
        self._obs_present = w.observations.reshape(n, cells)
        self._human_present = w.human_observations.reshape(n, cells)
        a = self._sensors[:, 0:1]
        d = self._sensors[:, 1:2]
        self._p_correct_map = posterior_correct(self._priors, a, d, self._obs_present)
        self._p_present_map = posterior_present(self._priors, a, d, self._obs_present)
        self._local_cost = (1.0 - detection_accuracy(self._priors, a, d)) * cfg.c_wrong
        self._k_target = (
            int(np.count_nonzero(self._objects)) if self._fixed_world else cfg.n_objects
        )

        self._visited = np.zeros((n, cells), dtype=bool)
        self._final = np.zeros((n, cells), dtype=bool)
        self._declared = np.zeros((n, cells), dtype=bool)
        self._belief = self._priors.copy()
        self._cell = np.full(n, cfg.start_index, dtype=np.int64)
        self._visited[:, cfg.start_index] = True
        self._status = np.full(n, RobotStatus.PENDING, dtype=np.int64)
        self._line: list[int] = []
        self._paths: list[list[int]] = [[cfg.start_index] for _ in range(n)]
        self._t = 0
        self._services = 0
        self._requests = 0
        self._rejections = 0
        self._queue_sum = 0
        if cfg.fatigue is not None:  # a fresh human (the last episode tired them)
            self._fatigue = cfg.fatigue.start()
            self._set_human_costs(cfg.fatigue.costs(self._fatigue, n))
        self._fatigue_sum = 0.0
        self._team_cost = 0.0
        self._cost_parts = {"wrong": 0.0, "human": 0.0, "travel": 0.0}
        self._returns = np.zeros(n)
        self._terminated = False
        self._truncated = False
        self.history = []
        self.timings = {"planner": 0.0, "station": 0.0, "total": 0.0}
        self.agents = list(self.possible_agents)
        if not self.reference:
            self.history = EventLog()
        self._reset_fast_path()
        if self.render_mode == "human":
            self.render()
        return self._observations(), self._infos()

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[
        dict[str, NDArray[np.float32]],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """Advance one step (SPEC section 6): decide, order, serve, move."""
        if not self.reference:
            return self._step_fast(actions)
        return self._step_reference(actions)

    def _step_reference(
        self, actions: dict[str, Any]
    ) -> tuple[
        dict[str, NDArray[np.float32]],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """The reference step: the plain implementation the fast path is tested against."""
        start = time.perf_counter()
        if not self.agents:
            raise ResetNeededError(
                "step() called after the episode ended (or before reset()): call reset() first"
            )
        acts = self._check_actions(actions)
        cfg = self.config
        n = cfg.n_robots
        rewards = np.zeros(n)
        self._t += 1
        ev = StepEvents(step=self._t)
        moves_now = list(np.flatnonzero(self._status == RobotStatus.EXCHANGE))

        # 1. Robots with a pending detection act.
        new_requests: list[int] = []
        for r in np.flatnonzero(self._status == RobotStatus.PENDING):
            if acts[r] == 1:
                new_requests.append(int(r))
            else:
                ev.accepted.append(int(r))
                rewards[r] += self._finalise(int(r), "robot", ev)
                moves_now.append(int(r))
        ev.requests = new_requests
        self._requests += len(new_requests)

        # 2. The station re-orders the whole line (earlier waiters first, in their order).
        t0 = time.perf_counter()
        waiting_before = list(self._line)
        candidates = waiting_before + new_requests
        order = self._order(candidates)
        self.timings["station"] += time.perf_counter() - t0
        line = [candidates[i] for i in order.line]
        for i in order.rejected:
            r = candidates[i]
            ev.rejections.append(r)
            rewards[r] += self._finalise(r, "rejected", ev)
            self._status[r] = RobotStatus.EXCHANGE
        self._rejections += len(ev.rejections)
        fresh = set(new_requests)
        for pos, r in enumerate(line, start=1):
            if r in fresh:
                ev.admissions.append((r, pos))
                cost = float(self._human_costs[pos - 1])
                rewards[r] += cost
                self._cost_parts["human"] += cost
                self._status[r] = RobotStatus.WAITING
        first_new = next((i for i, r in enumerate(line) if r in fresh), len(line))
        ev.overtaken = [r for r in line[first_new:] if r not in fresh]
        ev.line = line
        ev.line_p = [float(self._p_correct_map[r, self._cell[r]]) for r in line]

        # 3. Record the line length after ordering.
        self._queue_sum += len(line)

        # 4. The human serves the first k robots.
        served, self._line = line[: cfg.service_rate], line[cfg.service_rate :]
        for r in served:
            ev.services.append(r)
            rewards[r] += self._finalise(r, "human", ev)
            self._status[r] = RobotStatus.EXCHANGE
        self._services += len(served)
        self._tire(len(served))
        ev.fatigue = self._fatigue

        # 5. Movement: robots that chose R now, and robots that left the line last step.
        t0 = time.perf_counter()
        for r in sorted(moves_now):
            rewards[r] += self._move(int(r), ev)
        self.timings["planner"] += time.perf_counter() - t0

        # 6. Termination and truncation.
        declared = int(np.count_nonzero(self._declared))
        self._terminated = bool(
            (self._k_target >= 1 and declared >= self._k_target) or self._final.all()
        )
        self._truncated = (not self._terminated) and self._t >= cfg.max_steps
        self._returns += rewards
        self._team_cost += float(rewards.sum())
        self.history.append(ev)

        obs = self._observations()
        infos = self._infos()
        rew = {a: float(rewards[i]) for i, a in enumerate(self.possible_agents)}
        term = {a: self._terminated for a in self.possible_agents}
        trunc = {a: self._truncated for a in self.possible_agents}
        if self._terminated or self._truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        self.timings["total"] += time.perf_counter() - start
        return obs, rew, term, trunc, infos

    def render(self) -> str | NDArray[np.uint8] | None:
        """Render the current state in the ``render_mode`` given at construction."""
        from regret_search_env.env import rendering

        if self.render_mode is None:
            return None
        self._require_reset("render()")
        if self.render_mode == "ansi":
            return rendering.render_ansi(self)
        frame = rendering.render_rgb(self)
        if self.render_mode == "rgb_array":
            return frame
        if self._renderer is None:
            self._renderer = rendering.HumanWindow(frame.shape, self.metadata["render_fps"])
        self._renderer.show(frame)
        return None

    def close(self) -> None:
        """Close the pygame window, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def state(self) -> NDArray[np.float32]:
        """Global state: every robot's observation, concatenated.

        Raises:
            ResetNeededError: Before the first :meth:`reset` (so do the other inspection methods).
        """
        self._require_reset("state()")
        obs = self._observations()
        return np.concatenate([obs[a] for a in self.possible_agents])

    # -- public inspection ------------------------------------------------------------------
    @property
    def line(self) -> list[int]:
        """Robots waiting in the station's line now (position 1 first)."""
        self._require_reset("line")
        return list(self._line)

    @property
    def fatigue(self) -> float | None:
        """The human's fatigue ``f`` in ``[0, 1]`` now (``None`` without a fatigue model)."""
        return self._fatigue

    @property
    def human_costs(self) -> NDArray[np.float64]:
        """``c_H(1..R)`` now: the costs of the line's positions in the next step."""
        return self._human_costs.copy()

    @property
    def step_count(self) -> int:
        """Steps taken in this episode."""
        self._require_reset("step_count")
        return self._t

    def robot_status(self, robot: int) -> RobotStatus:
        """What ``robot`` is doing at the start of the next step."""
        robot = self._robot(robot, "robot_status()")
        return RobotStatus(int(self._status[robot]))

    def robot_cell(self, robot: int) -> tuple[int, int]:
        """``(row, col)`` of ``robot`` inside its region."""
        robot = self._robot(robot, "robot_cell()")
        return divmod(int(self._cell[robot]), self.config.region_shape[1])

    def robot_path(self, robot: int) -> list[tuple[int, int]]:
        """The cells ``robot`` has visited, in order, as ``(row, col)``."""
        robot = self._robot(robot, "robot_path()")
        width = self.config.region_shape[1]
        return [divmod(c, width) for c in self._paths[robot]]

    def pending_p(self, robot: int) -> float:
        """``p_r`` of ``robot``'s current detection."""
        robot = self._robot(robot, "pending_p()")
        return float(self._p_correct_map[robot, self._cell[robot]])

    def planned_path(self, robot: int) -> list[tuple[int, int]]:
        """The planner's path for ``robot`` from its cell to the horizon's end, ``(row, col)``."""
        robot = self._robot(robot, "planned_path()")
        unvisited = ~self._visited[robot]
        path = self.planner.plan(int(self._cell[robot]), unvisited, self._local_cost[robot])
        width = self.config.region_shape[1]
        return [divmod(c, width) for c in path]

    def belief_map(self, robot: int) -> NDArray[np.float64]:
        """``(H, W)`` belief that each cell holds an object: prior, posterior, or 0/1."""
        robot = self._robot(robot, "belief_map()")
        return self._belief[robot].reshape(self.config.region_shape).copy()

    def expected_cost_map(self, robot: int) -> NDArray[np.float64]:
        """``(H, W)`` expected local cost ``(1 - pbar) c_w`` the planner uses."""
        robot = self._robot(robot, "expected_cost_map()")
        return self._local_cost[robot].reshape(self.config.region_shape).copy()

    def finalised_map(self, robot: int) -> NDArray[np.bool_]:
        """``(H, W)`` cells of ``robot``'s region whose detection is final."""
        robot = self._robot(robot, "finalised_map()")
        return self._final[robot].reshape(self.config.region_shape).copy()

    def declared_map(self, robot: int) -> NDArray[np.bool_]:
        """``(H, W)`` cells of ``robot``'s region declared "present"."""
        robot = self._robot(robot, "declared_map()")
        return self._declared[robot].reshape(self.config.region_shape).copy()

    def metrics(self) -> dict[str, float]:
        """Episode metrics so far (SPEC section 6); valid during and after an episode.

        ``objects_found_pct`` (% of the K objects whose cell was declared present),
        ``false_alarms`` (cells declared present without an object), ``misses`` (object cells
        finalised as absent), ``human_services``, ``avg_queue_length`` (mean over steps of
        the line length after ordering), ``duration_steps``, ``human_utilization``
        (services / (k x steps)), ``team_cost`` (sum of all rewards), plus ``requests``,
        ``rejections``, ``declared``, ``cells_finalised_pct``, ``cost_wrong``,
        ``cost_human``, ``cost_travel``; with a fatigue model also ``fatigue_final`` (the
        human's fatigue now) and ``fatigue_mean`` (its mean over the steps so far).
        """
        self._require_reset("metrics()")
        k = max(int(np.count_nonzero(self._objects)), 1)
        found = int(np.count_nonzero(self._declared & self._objects))
        steps = max(self._t, 1)
        out = {
            "objects_found_pct": 100.0 * found / k,
            "false_alarms": float(np.count_nonzero(self._declared & ~self._objects)),
            "misses": float(np.count_nonzero(self._final & ~self._declared & self._objects)),
            "human_services": float(self._services),
            "avg_queue_length": self._queue_sum / steps if self._t else 0.0,
            "duration_steps": float(self._t),
            "human_utilization": self._services / (self.config.service_rate * steps),
            "team_cost": float(self._team_cost),
            "requests": float(self._requests),
            "rejections": float(self._rejections),
            "declared": float(np.count_nonzero(self._declared)),
            "cells_finalised_pct": 100.0 * float(self._final.mean()),
            "cost_wrong": self._cost_parts["wrong"],
            "cost_human": self._cost_parts["human"],
            "cost_travel": self._cost_parts["travel"],
        }
        if self._fatigue is not None:
            out["fatigue_final"] = float(self._fatigue)
            out["fatigue_mean"] = self._fatigue_sum / steps if self._t else float(self._fatigue)
        return out

    def _require_reset(self, what: str) -> None:
        """Raise :class:`ResetNeededError` if no episode was started yet."""
        if self.world is None:
            raise ResetNeededError(f"call reset() before {what}")

    def _robot(self, robot: Any, what: str) -> int:
        """``robot`` as a robot index in ``[0, R)`` (after :meth:`reset`), or a named error."""
        self._require_reset(what)
        return check_int("robot", robot, low=0, high=self.config.n_robots - 1)

    # -- mechanics --------------------------------------------------------------------------
    def _order(self, candidates: list[int]) -> LineOrder:
        """Let the station order ``candidates`` (arrival order) with its model."""
        idx = np.asarray(candidates, dtype=np.int64)
        p = self._p_correct_map[idx, self._cell[idx]] if idx.size else np.zeros(0)
        cfg = self.config
        e = self.station_model._net_advantage(
            p[:, None],
            self._human_costs[None, : idx.size],
            np.float64(cfg.c_wrong),
            np.float64(cfg.cost_range),
        )
        return order_from_matrix(e, p, self.ordering)

    def _finalise(self, r: int, by: str, ev: StepEvents) -> float:
        """Make robot ``r``'s current detection final; return the cost it incurs."""
        c = int(self._cell[r])
        if by == "human":
            declared = bool(self._human_present[r, c])
            self._belief[r, c] = 1.0 if declared else 0.0
        else:
            declared = bool(self._obs_present[r, c])
            self._belief[r, c] = self._p_present_map[r, c]
        correct = declared == bool(self._objects[r, c])
        self._final[r, c] = True
        self._declared[r, c] = declared
        ev.finalised.append(Finalisation(r, c, declared, correct, by))
        if correct:
            return 0.0
        self._cost_parts["wrong"] += self.config.c_wrong
        return self.config.c_wrong

    def _move(self, r: int, ev: StepEvents) -> float:
        """Move robot ``r`` to its planner's next cell and observe it; return the cost."""
        cur = int(self._cell[r])
        unvisited = ~self._visited[r]
        choose = getattr(self.planner, "reference_next_cell", self.planner.next_cell)
        nxt = choose(cur, unvisited, self._local_cost[r]) if unvisited.any() else None
        if nxt is None:
            self._status[r] = RobotStatus.FINISHED
            return 0.0
        cost = self.config.kappa * float(self._dist[cur, nxt])
        self._cell[r] = nxt
        self._visited[r, nxt] = True
        self._paths[r].append(int(nxt))
        self._status[r] = RobotStatus.PENDING
        self._cost_parts["travel"] += cost
        ev.moves.append((r, cur, int(nxt), cost))
        return cost

    def _check_actions(self, actions: Any) -> NDArray[np.int64]:
        if not isinstance(actions, dict):
            raise fail("actions", actions, "a dict {agent name: 0 or 1} with every live agent")
        unknown = set(actions) - set(self._agent_index)
        if unknown:
            raise fail("actions", sorted(unknown)[0], f"agent names in {self.possible_agents}")
        out = np.zeros(self.config.n_robots, dtype=np.int64)
        for agent in self.agents:
            if agent not in actions:
                raise fail(
                    f"actions[{agent!r}]", "missing", "an action for every live agent (0 or 1)"
                )
            a = actions[agent]
            if isinstance(a, np.ndarray) and a.size == 1:
                a = a.item()
            if isinstance(a, bool) or not isinstance(a, (int, np.integer)) or a not in (0, 1):
                raise fail(f"actions[{agent!r}]", a, "0 (accept own detection) or 1 (ask human)")
            out[self._agent_index[agent]] = int(a)
        return out

    def _observations(self) -> dict[str, NDArray[np.float32]]:
        obs = self.layout.build(self)
        return {a: obs[i] for i, a in enumerate(self.possible_agents)}

    # -- the fast path ----------------------------------------------------------------------
    # The same mechanics as _step_reference, in the same order and with the same float64
    # arithmetic, so trajectories, rewards, metrics and histories are identical (tests check
    # it on many seeds of every scenario). What it saves: the compiled DP kernel for all
    # moving robots in one call, reusing their tables between moves; Python floats and lists
    # for the per-robot bookkeeping; the station's net advantages from w(p) evaluated once per
    # cell and the regrets once per position, and the paper's ordering on Python lists;
    # counters instead of whole-array reductions; observations from a few gathers.
    def _setup_fast_path(self) -> None:
        """Constants of the fast path (built once per environment)."""
        cfg = self.config
        self._n = cfg.n_robots
        self._c_wrong = float(cfg.c_wrong)
        self._kappa = float(cfg.kappa)
        self._distance = self._dist.distance
        self._use_kernel = HAVE_KERNEL and isinstance(self.planner, DPPlanner)
        self._memo = self.planner.memo(cfg.n_robots) if self._use_kernel else None
        model = self.station_model
        # Only the two models whose _net_advantage the fast path mirrors exactly; a subclass
        # (or any other model) is evaluated by its own _net_advantage at every step.
        self._station_kind: str | None = None
        if type(model) is RegretModel:
            self._station_kind = "regret"
        elif type(model) is ExpectedValueModel:
            self._station_kind = "ev"
        self._cw64 = np.float64(cfg.c_wrong)
        # The compiled paper/fifo ordering (station._line_kernel); other orderings go through
        # order_from_matrix on the same matrix as the reference.
        self._line_method = {"paper": 0, "fifo": 1}.get(self.ordering, -1)
        if self._station_kind is None or not HAVE_LINE_KERNEL:
            self._line_method = -1
        self._line_kind = 0 if self._station_kind == "regret" else 1
        self._line_out = np.zeros(cfg.n_robots, dtype=np.int64)
        self._set_human_costs(self._human_costs)

    def _set_human_costs(self, costs: NDArray[np.float64]) -> None:
        """Make ``costs`` the schedule ``c_H(1..R)``, with every table derived from it.

        Called once without fatigue; with a fatigue model at every reset and whenever the
        fatigue changes, so both paths always order, charge and observe the same costs.
        """
        cfg = self.config
        self._human_costs = costs
        self._human_cost_list = [float(c) for c in costs]
        cw, cr = self._cw64, np.float64(cfg.cost_range)
        if self._station_kind == "regret":
            q_right, q_wrong = self.station_model._regrets(costs, cw, cr)
            self._q_right, self._q_wrong = q_right, q_wrong
            # e = w q_right + (1 - w) q_wrong with w >= 0 and 1 - w >= 0 is non-increasing
            # along the line, in floating point too, whenever both regrets are.
            self._monotone = bool(
                (np.diff(q_right) <= 0.0).all() and (np.diff(q_wrong) <= 0.0).all()
            )
        elif self._station_kind == "ev":
            self._monotone = bool((np.diff(costs) <= 0.0).all())
        regret = self._station_kind == "regret"
        self._line_x = self._q_right if regret else costs
        self._line_y = self._q_wrong if regret else costs
        scale = self.layout.c_scale
        n = cfg.n_robots
        # c_H(L + 1) / c_scale for every line length L (the observation's next_human_cost).
        self._next_cost_obs = [float(costs[min(m, n - 1)]) / scale for m in range(n + 1)]

    def _tire(self, served: int) -> None:
        """Update the human's fatigue after a step with ``served`` services (both paths)."""
        fatigue = self.config.fatigue
        if fatigue is None:
            return
        f = fatigue.update(self._fatigue, served / self.config.service_rate)
        if f != self._fatigue:
            self._fatigue = f
            self._set_human_costs(fatigue.costs(f, self.config.n_robots))
        self._fatigue_sum += f  # for metrics()["fatigue_mean"]

    def _reset_fast_path(self) -> None:
        """Per-episode tables of the fast path (the world is fixed for the episode)."""
        n, cells = self._n, self.config.cells_per_region
        self._obs_list = self._obs_present.tolist()
        self._human_list = self._human_present.tolist()
        self._object_list = self._objects.tolist()
        self._p_present_list = self._p_present_map.tolist()
        self._p_list = self._p_correct_map.tolist()
        self._obs_table = self.layout.entry_table(self)
        self._obs_template = self.layout.template(self)
        self._line_pos = (np.arange(1, n + 1) / n).astype(np.float32)
        self._line_buffer = np.zeros(n, dtype=np.int64)
        self._robot_buffer = np.zeros(n, dtype=np.int64)  # robots handed to a kernel
        self._final_frac = np.zeros(n, dtype=np.float32)
        self._rows = np.arange(n)
        self._returns_list = [0.0] * n
        self._final_count = [0] * n
        self._n_final = 0
        self._n_declared = 0
        self._cells = cells
        self._n_cells_total = n * cells
        if self._station_kind == "regret":
            self._w_map = self.station_model._weight(self._p_correct_map)
        self._line_weights = self._w_map if self._station_kind == "regret" else self._p_correct_map
        self._plan_args: tuple[tuple[Any, ...], ...] | None = None
        if self._memo is not None:
            self._memo.clear()
            planner = self.planner
            if planner._kernel_applies(self._local_cost):  # what next_cells checks
                memo = self._memo
                memo.safe = True
                self._plan_args = (
                    planner._batch_kernel(),
                    (*planner._scan_tables(), self._visited, self._local_cost, self._cell),
                    (memo.values, memo.bound, memo.bound_cell, memo.links, memo.previous),
                    (memo.valid, True, True),
                )

    def _step_fast(
        self, actions: dict[str, Any]
    ) -> tuple[
        dict[str, NDArray[np.float32]],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """:meth:`_step_reference`, fast (same results)."""
        start = time.perf_counter()
        if not self.agents:
            raise ResetNeededError(
                "step() called after the episode ended (or before reset()): call reset() first"
            )
        acts = self._fast_actions(actions)
        n = self._n
        rewards = [0.0] * n
        self._t += 1
        finalised: list[tuple[int, int, bool, bool, str]] = []  # StepEvents.finalised
        status = self._status.tolist()  # the truth during the step, written back below
        cells = self._cell.tolist()
        moves_now = [r for r in range(n) if status[r] == _EXCHANGE]
        finalise = self._finalise_fast

        # 1. Robots with a pending detection act.
        new_requests: list[int] = []
        accepted: list[int] = []
        for r in range(n):
            if status[r] == _PENDING:
                if acts[r] == 1:
                    new_requests.append(r)
                else:
                    accepted.append(r)
                    rewards[r] += finalise(r, cells[r], "robot", finalised)
                    moves_now.append(r)
        self._requests += len(new_requests)

        # 2. The station re-orders the whole line (earlier waiters first, in their order).
        t0 = time.perf_counter()
        candidates = self._line + new_requests
        order, rejected = self._order_fast(candidates, cells)
        self.timings["station"] += time.perf_counter() - t0
        line = [candidates[i] for i in order]
        rejections: list[int] = []
        for i in rejected:
            r = candidates[i]
            rejections.append(r)
            rewards[r] += finalise(r, cells[r], "rejected", finalised)
            status[r] = _EXCHANGE
        self._rejections += len(rejections)
        fresh = set(new_requests)
        human = self._cost_parts
        admissions: list[tuple[int, int]] = []
        overtaken: list[int] = []
        for pos, r in enumerate(line, start=1):
            if r in fresh:
                admissions.append((r, pos))
                cost = self._human_cost_list[pos - 1]
                rewards[r] += cost
                human["human"] += cost
                status[r] = _WAITING
            elif admissions:  # a waiting robot behind a newcomer
                overtaken.append(r)
        p_list = self._p_list
        line_p = [p_list[r][cells[r]] for r in line]

        # 3. Record the line length after ordering.
        self._queue_sum += len(line)

        # 4. The human serves the first k robots.
        k = self.config.service_rate
        served, self._line = line[:k], line[k:]
        for r in served:
            rewards[r] += finalise(r, cells[r], "human", finalised)
            status[r] = _EXCHANGE
        self._services += len(served)
        self._tire(len(served))

        # 5. Movement: robots that chose R now, and robots that left the line last step.
        t0 = time.perf_counter()
        robots = sorted(moves_now)
        moves: list[tuple[int, int, int, float]] = []
        if robots:
            nexts = self._plan_fast(robots, cells)  # also moves them (cells, visited)
            kappa, distance, paths = self._kappa, self._distance, self._paths
            travel = human["travel"]
            for r, nxt in zip(robots, nexts, strict=True):
                if nxt < 0:
                    status[r] = _FINISHED
                    rewards[r] += 0.0
                    continue
                cur = cells[r]
                cost = kappa * distance(cur, nxt)
                paths[r].append(nxt)
                status[r] = _PENDING
                travel += cost
                moves.append((r, cur, nxt, cost))
                rewards[r] += cost
            human["travel"] = travel
        self.timings["planner"] += time.perf_counter() - t0
        status_arr = self._status
        status_arr[:] = status

        # 6. Termination and truncation.
        declared = self._n_declared
        self._terminated = bool(
            (self._k_target >= 1 and declared >= self._k_target)
            or self._n_final == self._n_cells_total
        )
        self._truncated = (not self._terminated) and self._t >= self.config.max_steps
        returns = self._returns_list
        for r, x in enumerate(rewards):
            returns[r] += x
        self._team_cost += _numpy_sum(rewards)
        record = (self._t, tuple(new_requests), tuple(accepted), tuple(line), tuple(line_p))
        record += (tuple(rejections), tuple(admissions), tuple(served), tuple(overtaken))
        self.history._append_record((*record, tuple(moves), tuple(finalised), self._fatigue))

        agents = self.possible_agents
        obs = dict(zip(agents, self.layout.build_fast(self), strict=True))
        infos = {a: {"action_mask": _ACTION_MASKS[s]} for a, s in zip(agents, status, strict=True)}
        rew = dict(zip(agents, rewards, strict=True))
        term = dict.fromkeys(agents, self._terminated)
        trunc = dict.fromkeys(agents, self._truncated)
        if self._terminated or self._truncated:
            self.agents = []
            self._returns[:] = returns  # kept on a list during the episode
        if self.render_mode == "human":
            self.render()
        self.timings["total"] += time.perf_counter() - start
        return obs, rew, term, trunc, infos

    def _fast_actions(self, actions: Any) -> list[int]:
        """The actions by robot index; anything unusual goes through :meth:`_check_actions`."""
        if type(actions) is dict and len(actions) == len(self.agents):
            try:
                acts = [actions[a] for a in self.agents]
            except KeyError:
                acts = None
            if acts is not None and len(acts) == self._n:
                for a in acts:
                    if type(a) is not int or (a != 0 and a != 1):
                        break
                else:
                    return acts
        return self._check_actions(actions).tolist()

    def _finalise_fast(
        self, r: int, c: int, by: str, finalised: list[tuple[int, int, bool, bool, str]]
    ) -> float:
        """:meth:`_finalise` on the per-episode lists (same effects, same cost)."""
        if by == "human":
            declared = self._human_list[r][c]
            self._belief[r, c] = 1.0 if declared else 0.0
        else:
            declared = self._obs_list[r][c]
            self._belief[r, c] = self._p_present_list[r][c]
        correct = declared == self._object_list[r][c]
        # A detection is final once: the robot then moves (R, rejected, served) or is done,
        # so the counters need no look at the arrays.
        self._final[r, c] = True
        self._final_count[r] += 1
        self._final_frac[r] = self._final_count[r] / self._cells
        self._n_final += 1
        if declared:
            self._declared[r, c] = True
            self._n_declared += 1
        finalised.append((r, c, declared, correct, by))
        if correct:
            return 0.0
        self._cost_parts["wrong"] += self._c_wrong
        return self._c_wrong

    def _plan_fast(self, robots: list[int], cells: list[int]) -> list[int]:
        """Move each robot of ``robots`` as :meth:`_move` plans; its new cell (``-1``: none).

        Updates ``_cell`` and ``_visited``; the caller does the rest of :meth:`_move`.
        """
        if self._plan_args is not None:  # the kernel itself, without next_cells' checks
            kernel, head, tables, tail = self._plan_args
            buffer = self._robot_buffer
            for q, r in enumerate(robots):
                buffer[q] = r
            rob = buffer[: len(robots)]
            kernel(*head, rob, *tables, *tail, rob, self._memo.counters)  # rob in place
            return rob.tolist()
        if self._use_kernel:
            return self.planner.next_cells(
                self._cell, self._visited, self._local_cost, robots, self._memo, move=True
            ).tolist()
        out = []
        for r in robots:
            unvisited = ~self._visited[r]
            nxt = (
                self.planner.next_cell(cells[r], unvisited, self._local_cost[r])
                if unvisited.any()
                else None
            )
            if nxt is not None:
                self._cell[r] = nxt
                self._visited[r, nxt] = True
            out.append(-1 if nxt is None else int(nxt))
        return out

    def _order_fast(self, candidates: list[int], cells: list[int]) -> tuple[list[int], list[int]]:
        """:meth:`_order`'s line and rejections (indices into ``candidates``), fast."""
        m = len(candidates)
        if m == 0:
            return [], []
        if self._station_kind is None:
            order = self._order(candidates)
            return order.line.tolist(), order.rejected.tolist()
        if self._line_method >= 0:
            buffer = self._robot_buffer
            for q, r in enumerate(candidates):
                buffer[q] = r
            size = _line_kernel(
                self._line_kind, self._line_method, buffer[:m],
                self._cell, self._line_weights, self._p_correct_map, self._line_x,
                self._line_y, self._c_wrong, self._monotone, self._line_out,
            )  # fmt: skip
            both = self._line_out[:m].tolist()
            return both[:size], both[size:]
        p = np.array([self._p_list[r][cells[r]] for r in candidates])
        order = order_from_matrix(self._e_matrix(candidates), p, self.ordering)
        return order.line.tolist(), order.rejected.tolist()

    def _e_matrix(self, candidates: list[int]) -> NDArray[np.float64]:
        """The candidates' net advantages at positions ``1..m``, as :meth:`_order` has them."""
        m = len(candidates)
        idx = np.asarray(candidates, dtype=np.int64)
        where = self._cell[idx]
        if self._station_kind == "regret":
            wp = self._w_map[idx, where][:, None]
            return wp * self._q_right[None, :m] + (1.0 - wp) * self._q_wrong[None, :m]
        p = self._p_correct_map[idx, where][:, None]
        return self._human_costs[None, :m] - (1.0 - p) * self._cw64

    def _infos(self) -> dict[str, dict[str, Any]]:
        pending = self._status == RobotStatus.PENDING
        return {
            a: {"action_mask": np.array([1, int(pending[i])], dtype=np.int8)}
            for i, a in enumerate(self.possible_agents)
        }


_PENDING = int(RobotStatus.PENDING)
_WAITING = int(RobotStatus.WAITING)
_EXCHANGE = int(RobotStatus.EXCHANGE)
_FINISHED = int(RobotStatus.FINISHED)
#: ``infos[agent]["action_mask"]`` by status on the fast path: only a pending robot decides.
#: Shared between steps, hence read-only (the reference path builds new arrays each step).
_ACTION_MASKS = [np.array([1, 1], dtype=np.int8), *[np.array([1, 0], dtype=np.int8)] * 3]
for _mask in _ACTION_MASKS:
    _mask.setflags(write=False)


def _numpy_sum(values: list[float]) -> float:
    """``float(np.array(values).sum())`` on a list: numpy's pairwise summation, same order.

    numpy sums a float64 vector in blocks of eight partial sums (halving above 128
    entries); repeating that order gives the same float without building the array. A
    test compares the two on many random vectors.
    """
    n = len(values)
    if n > 128:
        half = n // 2
        half -= half % 8
        return _numpy_sum(values[:half]) + _numpy_sum(values[half:])
    if n < 8:
        res = -0.0
        for x in values:
            res += x
        return 0.0 + res
    r0, r1, r2, r3, r4, r5, r6, r7 = values[:8]
    i = 8
    stop = n - n % 8
    while i < stop:
        r0 += values[i]
        r1 += values[i + 1]
        r2 += values[i + 2]
        r3 += values[i + 3]
        r4 += values[i + 4]
        r5 += values[i + 5]
        r6 += values[i + 6]
        r7 += values[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += values[i]
        i += 1
    return 0.0 + res


def _station_model(station: str | DecisionModel, regret_preset: str | None) -> DecisionModel:
    if isinstance(station, DecisionModel):
        return station
    check_choice("station", station, ("regret", "ev"))
    if station == "ev":
        return ExpectedValueModel()
    return RegretModel.preset(regret_preset or DEFAULT_PRESET)


def _check_world(world: World, cfg: ScenarioConfig) -> None:
    if not isinstance(world, World):
        raise fail("world", world, "a regret_search_env.world.World")
    if world.n_robots != cfg.n_robots or tuple(world.region_shape) != cfg.region_shape:
        raise fail(
            "world",
            f"{world.n_robots} robots x {world.region_shape}",
            f"{cfg.n_robots} robots x {cfg.region_shape} as configured",
        )


__all__ = [
    "MAX_SEED",
    "OBSERVATION_FIELDS",
    "EventLog",
    "RegretSearchEnv",
    "ResetNeededError",
    "RobotStatus",
    "StepEvents",
]
