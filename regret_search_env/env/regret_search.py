"""The regret_search environment: one human, many search robots, a station that orders them.

See :class:`RegretSearchEnv` for the full description (Gymnasium-style), and
:mod:`regret_search_env.regret_search_v0` for the PettingZoo entry points.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from pettingzoo import ParallelEnv

from regret_search_env._validation import check_choice, check_int, fail
from regret_search_env.core.events import EventLog, Finalisation, StepEvents
from regret_search_env.core.mechanics import Mechanics, PlanHook
from regret_search_env.core.metrics import episode_metrics
from regret_search_env.core.state import RobotStatus, SearchState
from regret_search_env.decision.models import DecisionModel, ExpectedValueModel, RegretModel
from regret_search_env.decision.presets import DEFAULT_PRESET
from regret_search_env.env.config import ScenarioConfig, check_memory
from regret_search_env.env.observation import (
    OBSERVATION_FIELDS,
    ObservationBuilder,
    ObservationLayout,
)
from regret_search_env.planning import DPMemo, RegionDistances, make_planner
from regret_search_env.station import BRUTE_FORCE_MAX, METHODS, SORTED_MODELS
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


class RegretSearchEnv(ParallelEnv):
    """Human-multi-robot search where robots ask a human for help with a regret model.

    ## Description

    The model of L. Jiang and Y. Wang, *Respect Your Emotion: Human-Multi-Robot Teaming based
    on Regret Decision Model* (IEEE CASE 2019), as fixed by ``docs/model.md``. ``R`` robots each
    search their own rectangular region of ``H x W`` cells for objects (``K`` in the whole
    domain, a known number). At every cell a robot's noisy sensor gives a detection; the
    robot then either accepts it (option R: free if right, ``c_w`` if wrong) or asks the
    human operator to check the cell (option H: a sure cost ``c_H(n)`` that grows with its
    position ``n`` in the human's line). The station orders the line with its own decision
    model (:mod:`regret_search_env.station`), may reject requests, and the human serves
    ``k`` robots per step. Robots plan their path with a receding-horizon dynamic programme
    that trades expected detection cost against travel (:mod:`regret_search_env.planning`).

    ## Agents

    ``robot_0 ... robot_{R-1}``. All agents live until the episode ends for all of them.

    ## Action Space

    ``Discrete(2)`` per robot: ``0`` = option R (accept own detection), ``1`` = option H
    (request the human). Only a robot with a pending detection acts; every other robot's
    action is ignored, which ``infos[agent]["action_mask"]`` says (``[1, 0]``: only the
    no-op ``0`` is meaningful; ``[1, 1]`` when the robot decides). The masks are int8, like
    PettingZoo Classic's, and fresh writable arrays after every ``reset()`` and ``step()``
    (a client may keep or change one). An action must be given for every live agent.

    ## Observation Space

    A ``Box`` of ``float32``, the same layout for every robot, every entry normalised and
    inside the declared bounds:

    ====  ==================  =========  =====================================================
    idx   name                range      meaning
    ====  ==================  =========  =====================================================
    0     p_correct           [0, 1]     ``p_r``: posterior that the pending detection is
                                         correct (0 when nothing is pending); with
                                         ``decision_p="prior_predictive"`` the
                                         ``pbar_r = a (1 - q) + d q`` decisions use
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

    With ``observation_mode="dict"`` each observation is instead PettingZoo Classic's
    ``{"observation": <that Box vector>, "action_mask": <the int8 mask of the infos>}``
    (space: a ``Dict`` of the ``Box`` and an int8 ``Box(0, 1, (2,))``), for the clients that
    read masks from the observation (Tianshou, TorchRL, PettingZoo's own demos); the
    infos keep their masks. ``state()`` is the concatenated vectors in both modes.

    ``c_scale = max(|c_w|, |c_H(R)|)`` (with fatigue: ``c_H(R)`` of the exhausted human). An
    agent that knows the configuration recovers the exact costs: ``c_H(L + 1)`` from the line
    length (and the fatigue), ``c_w`` and ``c_range`` from the configuration (see
    :meth:`ObservationLayout.human_cost_at
    <regret_search_env.env.observation.ObservationLayout.human_cost_at>`).

    ## Rewards

    Each robot's reward in a step is the cost it incurred in that step: ``c_w`` when a
    detection of its region became final and is wrong (by its own choice, by the station's
    rejection, or by a mistaken human check), ``c_H(n)`` when the human serves it, ``n`` the
    position it was given when admitted (a robot turned away after admission pays none), and
    ``kappa * dist`` for its move: their sum is the episode's incurred cost
    (``metrics()["incurred_cost"]``; ``"team_cost"`` is its alias for one release). In the
    final step each robot is also charged ``c_w`` per object in a non-finalised cell of its
    region (``metrics()["cost_missed"]``), so the rewards of an episode sum to the mission
    cost (``metrics()["mission_cost"]``): a team that stops early is charged for what it
    never found. ``config.reward = "incurred"`` leaves the end charge out of the rewards;
    ``config.human_cost_at = "admission"`` charges ``c_H(n)`` on admission instead.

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

    A robot that leaves the line (served or rejected) spends that step on the exchange and
    moves in the next (``config.exchange = "next_step"``, the default); with
    ``"same_step"`` it moves in the step it leaves the line.

    Termination (for all agents) when the team has declared ``K`` cells "present" (with
    ``K >= 1``) or when every cell is finalised (``config.stop_rule = "declared"``, the
    default); with ``stop_rule = "all_cells"`` only when every cell is finalised. Truncation
    at ``max_steps``.

    ## Arguments

    ``config`` (a :class:`~regret_search_env.env.config.ScenarioConfig`; besides the task
    it holds the accounting and mechanics options, defaults first: ``reward``
    (``"mission"`` | ``"incurred"``: what the rewards sum to), ``human_cost_at``
    (``"service"`` | ``"admission"``: when ``c_H`` is charged), ``stop_rule``
    (``"declared"`` | ``"all_cells"``), ``decision_p`` (``"posterior"`` |
    ``"prior_predictive"``: the ``p_r`` of every decision), ``exchange`` (``"next_step"`` |
    ``"same_step"``: when a robot leaving the line moves) and ``revisits`` (``True`` |
    ``False``: whether the DP's look-ahead may revisit planned cells); docs/model.md
    sections 2, 3, 6 and 7), ``station``
    (``"regret"``, ``"ev"`` or a :class:`~regret_search_env.decision.DecisionModel`),
    ``regret_preset`` (the preset of a ``"regret"`` station), ``ordering`` (a method of
    :func:`~regret_search_env.station.order_line`), ``render_mode`` (``"ansi"``,
    ``"rgb_array"``, ``"human"``), ``world`` (an explicit
    :class:`~regret_search_env.world.World`, used instead of drawing one at every reset),
    ``observation_mode`` (keyword: ``"box"``, the default, or ``"dict"``, see above),
    ``reference`` (keyword, deprecated: accepted and ignored, the environment has one step,
    :mod:`regret_search_env.core.mechanics`; it is removed in the next release). Build
    it through :func:`regret_search_env.regret_search_v0.parallel_env`, which also takes
    ``max_cycles``, PettingZoo's name for the configuration's ``max_steps``.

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
        observation_mode: str = "box",
        reference: bool = False,
    ) -> None:
        """Build the environment; see the class docstring for every argument."""
        #: Ignored (there is one step): kept so that callers passing it still work.
        self.reference = bool(reference)
        #: ``"box"`` (observations are the ``Box`` vectors) or ``"dict"`` (``{"observation":
        #: vector, "action_mask": int8 mask}``, PettingZoo Classic's convention).
        self.observation_mode = check_choice(
            "observation_mode", observation_mode, OBSERVATION_MODES
        )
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
        box = spaces.Box(self.layout.low, self.layout.high, dtype=np.float32)
        if self.observation_mode == "dict":
            mask = spaces.Box(0, 1, shape=(2,), dtype=np.int8)
            self._observation_spaces: dict[str, spaces.Space[Any]] = {
                a: spaces.Dict({"observation": box, "action_mask": mask})
                for a in self.possible_agents
            }
        else:
            self._observation_spaces = {a: box for a in self.possible_agents}
        self._action_spaces = {a: spaces.Discrete(2) for a in self.possible_agents}
        # state() is every observation concatenated; PettingZoo pairs state() with a
        # state_space (its state_test and wrappers read it).
        self.state_space = spaces.Box(
            np.tile(self.layout.low, n), np.tile(self.layout.high, n), dtype=np.float32
        )
        self.planner = make_planner(
            cfg.planner, cfg.region_shape, cfg.horizon, cfg.kappa, revisits=cfg.revisits
        )
        #: The step, with its compiled pieces (one instance for every episode).
        self.mechanics = Mechanics(
            cfg, self.station_model, self.ordering, self.planner, self.layout.c_scale
        )
        self.world: World | None = None
        #: The episode's state (``None`` before the first :meth:`reset`).
        self.search: SearchState | None = None
        self._builder: ObservationBuilder | None = None
        self._renderer: Any = None
        #: The events of every step of the episode (read-only).
        self.history: Sequence[StepEvents] = EventLog()
        self._log = EventLog()  # the same log, as the mechanics append to it

    # -- PettingZoo API ---------------------------------------------------------------------
    def observation_space(self, agent: str) -> spaces.Space[Any]:
        """The observation space of ``agent``: a ``Box`` (the class docstring's table).

        With ``observation_mode="dict"`` a ``Dict`` of that ``Box`` (``"observation"``) and
        ``"action_mask"``, an int8 ``Box(0, 1, (2,))``.
        """
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        """``Discrete(2)``: 0 = accept own detection (R), 1 = request the human (H)."""
        return self._action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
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
            world = self._fixed_world
        else:
            # Gymnasium/PettingZoo convention: a seed re-seeds the generator; ``seed=None``
            # continues it (a fresh one only on the very first reset), so the worlds of a
            # run seeded once, as vectorised trainers do, are reproducible. Drawing a
            # fresh unseeded generator at every reset made them irreproducible.
            if seed is not None or self._np_random is None:
                self._np_random = np.random.default_rng(seed)
            world = cfg.draw_world(self._np_random)
        self.world = world
        fatigue = None if cfg.fatigue is None else cfg.fatigue.start()  # a fresh human
        costs = (
            cfg.schedule.values(cfg.n_robots)
            if cfg.fatigue is None
            else cfg.fatigue.costs(fatigue, cfg.n_robots)
        )
        k_target = int(np.count_nonzero(world.objects)) if self._fixed_world else cfg.n_objects
        state = SearchState.start(
            world,
            cfg.sensors,
            cfg.c_wrong,
            cfg.start_index,
            k_target,
            costs,
            fatigue,
            decision_p=cfg.decision_p,
        )
        self.search = state
        self.history = self._log = self.mechanics.reset(state)
        self._builder = ObservationBuilder(self.layout, state, cfg.c_wrong, cfg.sensors)
        self.agents = list(self.possible_agents)
        if self.render_mode == "human":
            self.render()
        status = state.status.tolist()
        masks = _MASKS.take(state.status, axis=0)
        return self._agent_observations(self._builder.build(), masks), self._infos(status)

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[
        dict[str, Any],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """Advance one step (docs/model.md section 6): decide, order, serve, tire, move, end.

        Raises:
            ResetNeededError: Before :meth:`reset` or after the episode ended.
            ValueError: If ``actions`` misses a live agent, names an unknown one or holds
                anything but 0 and 1 (the message names it).
        """
        state = self.search
        if not self.agents or state is None:
            raise ResetNeededError(
                "step() called after the episode ended (or before reset()): call reset() first"
            )
        rewards, _ = self.mechanics.step(state, self._actions(actions), self._log)
        agents = self.possible_agents
        masks = _MASKS.take(state.status, axis=0)  # a fresh (R, 2) array: its rows are handed out
        vectors = self._builder.build()  # type: ignore[union-attr]
        if self.observation_mode == "box":
            obs = dict(zip(agents, vectors, strict=True))
        else:
            obs = self._agent_observations(vectors, masks)
        infos = {a: {"action_mask": m} for a, m in zip(agents, masks, strict=True)}
        rew = dict(zip(agents, rewards, strict=True))
        term = dict.fromkeys(agents, state.terminated)
        trunc = dict.fromkeys(agents, state.truncated)
        if state.terminated or state.truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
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
        return list(self._state("line").line)

    @property
    def fatigue(self) -> float | None:
        """The human's fatigue ``f`` in ``[0, 1]`` now (``None`` without a fatigue model)."""
        if self.search is None:
            fatigue = self.config.fatigue
            return None if fatigue is None else fatigue.start()
        return self.search.fatigue

    @property
    def human_costs(self) -> NDArray[np.float64]:
        """``c_H(1..R)`` now: the costs of the line's positions in the next step."""
        if self.search is None:
            cfg = self.config
            return cfg.schedule.values(cfg.n_robots)
        return np.array(self.search.human_costs)

    @property
    def fixed_world(self) -> World | None:
        """The explicit world every reset starts from, or ``None`` (a world per seed)."""
        return self._fixed_world

    @property
    def step_count(self) -> int:
        """Steps taken in this episode."""
        return self._state("step_count").t

    @property
    def timings(self) -> dict[str, float]:
        """Seconds spent this episode in the ``station``, the ``planner`` and ``total``."""
        return self.mechanics.timings

    @property
    def plan_hook(self) -> PlanHook | None:
        """``None``, or called as ``hook(robot, cell, unvisited, local_cost)`` before each move.

        For tools that record the planner's inputs (``perf planner``): ``cell`` is the
        robot's flat cell, ``unvisited`` its set ``A`` (a fresh bool array) and
        ``local_cost`` its local costs (read-only use). The hook must not change the state,
        and must not raise: it runs inside the step, after the service, so an exception
        leaves the episode half-stepped (call :meth:`reset`).
        """
        return self.mechanics.plan_hook

    @plan_hook.setter
    def plan_hook(self, hook: PlanHook | None) -> None:
        if hook is not None and not callable(hook):
            raise fail("plan_hook", hook, "None or a callable(robot, cell, unvisited, cost)")
        self.mechanics.plan_hook = hook

    @property
    def planner_memo(self) -> DPMemo | None:
        """The DP planner's per-robot tables and work counters (``None``: not compiled)."""
        return self.mechanics.memo

    def distances(self) -> RegionDistances:
        """Distances between the cells of a region: ``d[a, b]``, ``d[a, mask]`` (flat cells)."""
        return self.mechanics.distances

    def robot_status(self, robot: int) -> RobotStatus:
        """What ``robot`` is doing at the start of the next step."""
        state, robot = self._robot(robot, "robot_status()")
        return RobotStatus(int(state.status[robot]))

    def robot_cell(self, robot: int) -> tuple[int, int]:
        """``(row, col)`` of ``robot`` inside its region."""
        state, robot = self._robot(robot, "robot_cell()")
        return divmod(int(state.cell[robot]), self.config.region_shape[1])

    def robot_path(self, robot: int) -> list[tuple[int, int]]:
        """The cells ``robot`` has visited, in order, as ``(row, col)``."""
        width = self.config.region_shape[1]
        return [divmod(c, width) for c in self.path_cells(robot)]

    def path_cells(self, robot: int) -> list[int]:
        """The flat cells ``robot`` has visited, in order (a copy)."""
        state, robot = self._robot(robot, "path_cells()")
        return list(state.paths[robot])

    def pending_p(self, robot: int) -> float:
        """``p_r`` of ``robot``'s current detection."""
        state, robot = self._robot(robot, "pending_p()")
        return float(state.p_correct[robot, state.cell[robot]])

    def planned_path(self, robot: int) -> list[tuple[int, int]]:
        """The planner's path for ``robot`` from its cell to the horizon's end, ``(row, col)``."""
        state, robot = self._robot(robot, "planned_path()")
        unvisited = ~state.visited[robot]
        path = self.planner.plan(int(state.cell[robot]), unvisited, state.local_cost[robot])
        width = self.config.region_shape[1]
        return [divmod(c, width) for c in path]

    def planned_paths(self) -> list[list[tuple[int, int]]]:
        """:meth:`planned_path` of every robot."""
        return [self.planned_path(r) for r in range(self.config.n_robots)]

    def local_costs(self, robot: int) -> NDArray[np.float64]:
        """``(H W,)`` flat expected local costs of ``robot``'s cells (a copy)."""
        state, robot = self._robot(robot, "local_costs()")
        return state.local_cost[robot].copy()

    def belief_map(self, robot: int) -> NDArray[np.float64]:
        """``(H, W)`` belief that each cell holds an object: prior, posterior, or 0/1."""
        state, robot = self._robot(robot, "belief_map()")
        return state.belief[robot].reshape(self.config.region_shape).copy()

    def expected_cost_map(self, robot: int) -> NDArray[np.float64]:
        """``(H, W)`` expected local cost ``(1 - pbar) c_w`` the planner uses."""
        state, robot = self._robot(robot, "expected_cost_map()")
        return state.local_cost[robot].reshape(self.config.region_shape).copy()

    def finalised_map(self, robot: int) -> NDArray[np.bool_]:
        """``(H, W)`` cells of ``robot``'s region whose detection is final."""
        state, robot = self._robot(robot, "finalised_map()")
        return state.final[robot].reshape(self.config.region_shape).copy()

    def declared_map(self, robot: int) -> NDArray[np.bool_]:
        """``(H, W)`` cells of ``robot``'s region declared "present"."""
        state, robot = self._robot(robot, "declared_map()")
        return state.declared[robot].reshape(self.config.region_shape).copy()

    def returns(self) -> NDArray[np.float64]:
        """``(R,)`` each robot's summed rewards of the episode so far."""
        return np.array(self._state("returns()").returns)

    def metrics(self) -> dict[str, float]:
        """Episode metrics so far; valid during and after an episode.

        See :func:`~regret_search_env.core.metrics.episode_metrics` for the list.
        """
        return episode_metrics(self._state("metrics()"), self.config.service_rate)

    def _state(self, what: str) -> SearchState:
        """The episode's state, or :class:`ResetNeededError` if no episode was started."""
        if self.search is None:
            raise ResetNeededError(f"call reset() before {what}")
        return self.search

    def _require_reset(self, what: str) -> None:
        """Raise :class:`ResetNeededError` if no episode was started yet."""
        self._state(what)

    def _robot(self, robot: Any, what: str) -> tuple[SearchState, int]:
        """The state and ``robot`` as a robot index in ``[0, R)``, or a named error."""
        state = self._state(what)
        return state, check_int("robot", robot, low=0, high=self.config.n_robots - 1)

    def _actions(self, actions: Any) -> list[int]:
        """The actions by robot index; anything unusual goes through :meth:`_check_actions`."""
        if type(actions) is dict and len(actions) == len(self.agents):
            try:
                acts = [actions[a] for a in self.agents]
            except KeyError:
                acts = None
            if acts is not None and len(acts) == self.config.n_robots:
                for a in acts:
                    if type(a) is not int or (a != 0 and a != 1):
                        break
                else:
                    return acts
        return self._check_actions(actions).tolist()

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
        """Every robot's observation vector (whatever the ``observation_mode``)."""
        assert self._builder is not None
        return dict(zip(self.possible_agents, self._builder.build(), strict=True))

    def _agent_observations(
        self, vectors: NDArray[np.float32], masks: NDArray[np.int8]
    ) -> dict[str, Any]:
        """The ``(R, D)`` vectors (and ``(R, 2)`` masks) as the ``observation_mode``'s."""
        agents = self.possible_agents
        if self.observation_mode == "box":
            return dict(zip(agents, vectors, strict=True))
        return {
            a: {"observation": v, "action_mask": m.copy()}
            for a, v, m in zip(agents, vectors, masks, strict=True)
        }

    def _infos(self, status: list[int] | None = None) -> dict[str, dict[str, Any]]:
        """``{"action_mask": ...}`` per agent: ``[1, 1]`` for a pending robot, else ``[1, 0]``.

        The masks are fresh, writable int8 arrays at every call (rows of one new array:
        writing one agent's mask changes no other mask, now or later).
        """
        if status is None:
            status = self._state("infos").status.tolist()
        return {
            a: {"action_mask": m} for a, m in zip(self.possible_agents, _MASKS[status], strict=True)
        }


#: The observation modes of :class:`RegretSearchEnv` (``observation_mode``).
OBSERVATION_MODES = ("box", "dict")
#: The action mask by robot status: only a pending robot decides (``[1, 1]``); for every
#: other status only the no-op ``0`` is meaningful (``[1, 0]``). Indexed by a list of
#: statuses, it gives a fresh ``(R, 2)`` int8 array whose rows are the robots' masks (the
#: table itself is read-only and never handed out).
_MASKS = np.array([[1, int(s == RobotStatus.PENDING)] for s in sorted(RobotStatus)], dtype=np.int8)
_MASKS.setflags(write=False)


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
    "OBSERVATION_MODES",
    "EventLog",
    "Finalisation",
    "RegretSearchEnv",
    "ResetNeededError",
    "RobotStatus",
    "StepEvents",
]
