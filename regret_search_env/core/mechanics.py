"""The mechanics of one step, once: decide, order, serve, tire, move, end.

:meth:`Mechanics.step` advances a :class:`~regret_search_env.core.state.SearchState` by one
step of docs/model.md section 6 as a sequence of named phases, each a method on the state:

1. :meth:`~Mechanics.decide`: robots with a pending detection accept it (option R, it becomes
   final) or request the human (option H);
2. :meth:`~Mechanics.order`: the station re-orders the whole line (earlier waiters first),
   rejects whom it will not serve and admits the newcomers at their positions;
3. :meth:`~Mechanics.serve`: the human serves the first ``k`` robots of the line;
4. :meth:`~Mechanics.tire`: with a fatigue model the human's fatigue moves, and with it the
   costs of the next step;
5. :meth:`~Mechanics.move`: the robots that accepted now or left the line in the previous
   step move to their planner's next cell and observe it;
6. :meth:`~Mechanics.end`: termination, truncation, returns and the step's events.

Speed comes from compiled pieces, not from a second copy of the step: the planner's batch
DP kernel (:meth:`~regret_search_env.planning.DPPlanner.next_cells`, its numpy reference is
:meth:`~regret_search_env.planning.DPPlanner.reference_next_cell`), the station's compiled
``paper``/``fifo`` ordering (:func:`~regret_search_env.station.line_kernel`, its numpy
reference is :func:`~regret_search_env.station.order_from_matrix`) and the compiled
observation filling. Pieces are tested against their references; the whole step is pinned
by golden trajectory digests (tests/test_golden.py).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from regret_search_env.core.events import EventLog
from regret_search_env.core.metrics import numpy_sum
from regret_search_env.core.state import RobotStatus, SearchState
from regret_search_env.decision.models import DecisionModel, SeparableModel, combine_terms
from regret_search_env.planning import HAVE_KERNEL, DPPlanner, Planner, RegionDistances
from regret_search_env.station import HAVE_LINE_KERNEL, line_kernel, order_from_matrix

if TYPE_CHECKING:  # pragma: no cover - the core does not import the env layer
    from regret_search_env.env.config import ScenarioConfig

_PENDING = int(RobotStatus.PENDING)
_WAITING = int(RobotStatus.WAITING)
_EXCHANGE = int(RobotStatus.EXCHANGE)
_FINISHED = int(RobotStatus.FINISHED)

#: ``(robot, cell, declared_present, correct, by)`` of a detection made final.
FinalRecord = tuple[int, int, bool, bool, str]
#: Called as ``hook(robot, cell, unvisited, local_cost)`` before each planned move.
PlanHook = Callable[[int, int, NDArray[np.bool_], NDArray[np.float64]], None]


def line_terms(
    model: SeparableModel, costs: NDArray[np.float64], c_wrong: float, c_range: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
    """The separable model's terms of the line positions, and what the compiled ordering needs.

    ``costs`` is ``c_H(1..R)`` on its last axis (one schedule, or one per episode of a
    batch: every entry is computed elementwise, so a row of a batch gets the floats of the
    schedule alone). Returns ``qx`` and ``qy`` (float64, C-contiguous, ``costs``' shape),
    whether each schedule's terms are all finite (the kernel's comparisons are numpy's on
    finite values only: a user's model may give NaN or inf terms, and those schedules are
    ordered in numpy) and whether both terms are non-increasing along the line (then
    either rule, with ``w`` and ``1 - w >= 0``, is too, in floating point as well: the
    kernel evaluates only the leading positions someone is willing to take).
    """
    x, y = model.terms_unchecked(costs, np.float64(c_wrong), np.float64(c_range))
    x = np.ascontiguousarray(np.broadcast_to(x, costs.shape), dtype=np.float64)
    y = np.ascontiguousarray(np.broadcast_to(y, costs.shape), dtype=np.float64)
    finite = np.isfinite(x).all(axis=-1) & np.isfinite(y).all(axis=-1)
    with np.errstate(invalid="ignore"):  # inf - inf in a non-finite schedule: not monotone
        monotone = (
            finite
            & (np.diff(x, axis=-1) <= 0.0).all(axis=-1)
            & (np.diff(y, axis=-1) <= 0.0).all(axis=-1)
        )
    return x, y, finite, monotone


class _Step:
    """The working values of one step: rewards, statuses and what the events record."""

    __slots__ = (
        "accepted", "admissions", "cells", "finalised", "line", "moves", "moving",
        "overtaken", "rejections", "requests", "rewards", "served", "status",
    )  # fmt: skip

    def __init__(self, state: SearchState) -> None:
        status: list[int] = state.status.tolist()
        self.status = status  # the truth during the step, written back at its end
        self.rewards = [0.0] * len(status)
        self.cells: list[int] = state.cell.tolist()
        self.moving: list[int] = []  # filled by decide(): the exchange robots and those that accept
        self.finalised: list[FinalRecord] = []
        self.requests: list[int] = []
        self.accepted: list[int] = []
        self.line: list[int] = []
        self.rejections: list[int] = []
        self.admissions: list[tuple[int, int]] = []
        self.overtaken: list[int] = []
        self.served: list[int] = []
        self.moves: list[tuple[int, int, int, float]] = []


class Mechanics:
    """The step of one configuration, station and ordering, with its compiled pieces.

    One instance serves every episode of an environment; the episode itself is the
    :class:`SearchState` passed to :meth:`step`. Cost tables derived from ``c_H`` are
    rebuilt by :meth:`set_human_costs` (at every reset and, with a fatigue model, whenever
    the fatigue changes), so ordering, charging and observing always use the same costs.

    Attributes:
        config: The configuration.
        model: The station's decision model.
        ordering: The station's ordering method.
        planner: The robots' path planner.
        distances: Distances between the cells of a region.
        memo: The DP planner's per-robot tables kept between moves (``None`` when the
            compiled kernel is not used).
        plan_hook: ``None``, or called as ``hook(robot, cell, unvisited, local_cost)`` before
            each planned move (for tools that record the planner's inputs).
        timings: Seconds spent in the station, the planner and whole steps.
    """

    def __init__(
        self,
        config: ScenarioConfig,
        model: DecisionModel,
        ordering: str,
        planner: Planner,
        c_scale: float,
    ) -> None:
        """Build the step; ``c_scale`` is the observation layout's cost scale."""
        self.config = config
        self.model = model
        self.ordering = ordering
        self.planner = planner
        self.distances = RegionDistances(config.region_shape)
        self.plan_hook: PlanHook | None = None
        self.timings = {"planner": 0.0, "station": 0.0, "total": 0.0}
        n = config.n_robots
        self._c_scale = c_scale
        self._kappa = float(config.kappa)
        #: ``kappa * dist`` by cell offset ``(|dr|, |dc|)``: the travel cost of a move.
        self._cost_rows = [[self._kappa * d for d in row] for row in self.distances.table_list]
        self._tires = config.fatigue is not None
        self._c_wrong = float(config.c_wrong)
        self._mission_reward = config.reward == "mission"
        self._charge_at_service = config.human_cost_at == "service"
        self._stop_declared = config.stop_rule == "declared"
        self._same_step = config.exchange == "same_step"
        # The compiled DP kernel plans with revisits; without them the planner's numpy
        # rollout runs, robot by robot (planning.DPPlanner, revisits=False).
        self._use_kernel = HAVE_KERNEL and isinstance(planner, DPPlanner) and planner.revisits
        self.memo = planner.memo(n) if self._use_kernel else None
        self._plan_args: tuple[Any, ...] | None = None
        # The model's separable form (decision/models.py), if it declares one: weights per
        # cell, terms per position, combined by the rule the compiled ordering is told. A
        # model without it (None) is evaluated by its own net advantage every step.
        self._rule = model.separable_rule()
        self._line_method = {"paper": 0, "fifo": 1}.get(ordering, -1)
        if self._rule is None or not HAVE_LINE_KERNEL:
            self._line_method = -1
        self._buffer = np.zeros(n, dtype=np.int64)  # robots handed to a kernel
        self._line_out = np.zeros(n, dtype=np.int64)
        self._w_map: NDArray[np.float64] | None = None
        self._finite_weights = self._finite_terms = False
        self._line_args: tuple[Any, ...] = ()  # set by reset()
        self._n_total = n * config.cells_per_region
        self.set_human_costs(config.schedule.values(n).tolist())

    @property
    def travel_costs(self) -> NDArray[np.float64]:
        """``(H, W)`` the travel cost ``kappa * dist`` of a move by cell offset ``(|dr|, |dc|)``."""
        return np.array(self._cost_rows, dtype=np.float64)

    # -- episode set-up ----------------------------------------------------------------------
    def reset(self, state: SearchState) -> EventLog:
        """Prepare the per-episode tables of ``state`` (a new episode); its empty history."""
        self.timings = {"planner": 0.0, "station": 0.0, "total": 0.0}
        self.set_human_costs(state.human_costs)
        if self._rule is not None:
            assert isinstance(self.model, SeparableModel)
            w = self.model.weight_unchecked(state.p_correct)  # float64 for the built-in models
            w = np.ascontiguousarray(np.broadcast_to(w, state.p_correct.shape), np.float64)
            self._w_map = w
            self._finite_weights = bool(np.isfinite(w).all())
        # The compiled ordering's arguments that are fixed for the episode.
        self._line_args = (self._rule, self._line_method, self._w_map)
        self._n_total = state.n_robots * state.n_cells
        self._plan_args = None
        memo = self.memo
        if memo is not None:
            memo.clear()
            planner = self.planner
            assert isinstance(planner, DPPlanner)
            if planner.kernel_applies(state.local_cost):  # what next_cells checks
                memo.safe = True
                self._plan_args = (
                    planner.batch_kernel(),
                    (*planner.scan_tables(), state.visited, state.local_cost, state.cell),
                    (
                        memo.values, memo.bound, memo.bound_cell, memo.links, memo.previous,
                        memo.valid, memo.scale, True, True,
                    ),
                    memo.counters,
                )  # fmt: skip
        return EventLog(state.p_correct)

    def set_human_costs(self, cost_list: list[float]) -> None:
        """Derive the station's tables from the schedule ``c_H(1..R)`` (the state's list)."""
        costs = np.array(cost_list, dtype=np.float64)
        self._monotone = False
        x = y = costs
        if self._rule is not None:
            assert isinstance(self.model, SeparableModel)
            x, y, finite, monotone = line_terms(
                self.model, costs, self.config.c_wrong, self.config.cost_range
            )
            self._finite_terms, self._monotone = bool(finite), bool(monotone)
        self._line_x, self._line_y = x, y
        self._costs = costs

    # -- the step ---------------------------------------------------------------------------
    def step(
        self, state: SearchState, actions: list[int], history: EventLog
    ) -> tuple[list[float], list[int]]:
        """Advance ``state`` by one step under ``actions`` (0/1 by robot).

        Returns:
            The rewards and the new statuses, by robot (the statuses are also in ``state``).
        """
        start = time.perf_counter()
        state.t += 1
        s = _Step(state)
        self.decide(state, s, actions)
        t0 = time.perf_counter()
        self.order(state, s)
        t1 = time.perf_counter()
        self.serve(state, s)
        if self._tires:
            self.tire(state, len(s.served))
        t2 = time.perf_counter()
        self.move(state, s)
        self.timings["station"] += t1 - t0
        self.timings["planner"] += time.perf_counter() - t2
        self.end(state, s, history)
        self.timings["total"] += time.perf_counter() - start
        return s.rewards, s.status

    def decide(self, state: SearchState, s: _Step, actions: list[int]) -> None:
        """Phase 1: pending robots accept their detection (R) or request the human (H)."""
        rewards, cells, finalised, moving = s.rewards, s.cells, s.finalised, s.moving
        requests, accepted, finalise = s.requests, s.accepted, self.finalise
        for r, x in enumerate(s.status):
            if x == _PENDING:
                if actions[r] == 1:
                    requests.append(r)
                else:
                    accepted.append(r)
                    rewards[r] += finalise(state, r, cells[r], "robot", finalised)
                    moving.append(r)
            elif x == _EXCHANGE:  # it left the line in the previous step: it moves now
                moving.append(r)
        state.requests += len(requests)

    def order(self, state: SearchState, s: _Step) -> None:
        """Phase 2: the station orders waiters and newcomers, rejects, admits at ``c_H(n)``.

        A newcomer's ``c_H(n)`` is charged now (``human_cost_at="admission"``) or recorded
        and charged at its service (``"service"``).
        """
        status, rewards, cells = s.status, s.rewards, s.cells
        candidates = state.line + s.requests
        order, rejected = self.line_order(state, candidates, cells)
        s.line = line = [candidates[i] for i in order]
        for i in rejected:
            r = candidates[i]
            s.rejections.append(r)
            rewards[r] += self.finalise(state, r, cells[r], "rejected", s.finalised)
            status[r] = _EXCHANGE
            if self._same_step:
                s.moving.append(r)
        state.rejections += len(s.rejections)
        fresh = set(s.requests)
        admissions, costs = s.admissions, state.human_costs
        at_service, admitted = self._charge_at_service, state.admitted_cost
        for pos, r in enumerate(line, start=1):
            if r in fresh:
                admissions.append((r, pos))
                cost = costs[pos - 1]
                if at_service:
                    admitted[r] = cost
                else:
                    rewards[r] += cost
                    state.cost_human += cost
                status[r] = _WAITING
            elif admissions:  # a waiting robot behind a newcomer
                s.overtaken.append(r)
        state.queue_sum += len(line)  # the line length after ordering

    def serve(self, state: SearchState, s: _Step) -> None:
        """Phase 3: the human serves the first ``k`` robots of the line.

        With ``human_cost_at="service"`` each served robot also pays the ``c_H(n)`` of the
        position it was admitted at.
        """
        k = self.config.service_rate
        served, state.line = s.line[:k], s.line[k:]
        s.served = served
        at_service, admitted = self._charge_at_service, state.admitted_cost
        rewards, cells, finalised, status = s.rewards, s.cells, s.finalised, s.status
        finalise, same_step = self.finalise, self._same_step
        for r in served:
            rewards[r] += finalise(state, r, cells[r], "human", finalised)
            if at_service:
                cost = admitted[r]
                rewards[r] += cost
                state.cost_human += cost
            status[r] = _EXCHANGE
            if same_step:
                s.moving.append(r)
        state.services += len(served)

    def tire(self, state: SearchState, served: int) -> None:
        """Phase 4: the fatigue after ``served`` services, and the next step's costs."""
        fatigue = self.config.fatigue
        if fatigue is None:
            return
        assert state.fatigue is not None
        f = fatigue.update(state.fatigue, served / self.config.service_rate)
        if f != state.fatigue:
            state.fatigue = f
            state.human_costs = fatigue.costs(f, self.config.n_robots).tolist()
            self.set_human_costs(state.human_costs)
        state.fatigue_sum += f  # for metrics()["fatigue_mean"]

    def move(self, state: SearchState, s: _Step) -> None:
        """Phase 5: robots that accepted now or left the line last step move and observe.

        With ``exchange="same_step"`` the robots that left the line in this step (served
        or rejected) move now instead.
        """
        # decide() lists the robots in index order; the same-step exchange adds more after.
        robots = sorted(s.moving) if self._same_step else s.moving
        if not robots:
            return
        status, rewards, cells, moves, paths = s.status, s.rewards, s.cells, s.moves, state.paths
        nexts = self.next_cells(state, robots, cells)  # also moves them (cell, visited)
        cost_rows, width = self._cost_rows, self.distances.width
        travel = state.cost_travel
        for r, nxt in zip(robots, nexts, strict=True):
            if nxt < 0:
                status[r] = _FINISHED
                continue
            cur = cells[r]
            cost = cost_rows[abs(cur // width - nxt // width)][abs(cur % width - nxt % width)]
            paths[r].append(nxt)
            status[r] = _PENDING
            travel += cost
            moves.append((r, cur, nxt, cost))
            rewards[r] += cost
        state.cost_travel = travel

    def end(self, state: SearchState, s: _Step, history: EventLog) -> None:
        """Phase 6: statuses, termination, truncation, end charges, returns and the events.

        At the episode's end (termination or truncation) each robot's end-of-episode
        charge is computed (:meth:`end_charges`); with ``reward="mission"`` it is added to
        its reward of this final step. ``state.team_cost`` stays the incurred cost.
        """
        state.status[:] = s.status
        k = state.k_target
        state.terminated = bool(
            (self._stop_declared and k >= 1 and state.n_declared >= k)
            or state.n_final == self._n_total
        )
        state.truncated = (not state.terminated) and state.t >= self.config.max_steps
        state.team_cost += numpy_sum(s.rewards)
        if state.terminated or state.truncated:
            charges = self.end_charges(state)
            state.end_charges = tuple(charges)
            state.cost_missed = numpy_sum(charges)
            if self._mission_reward:
                rewards = s.rewards
                for r, c in enumerate(charges):
                    rewards[r] += c
        returns = state.returns
        for r, x in enumerate(s.rewards):
            returns[r] += x
        cells = s.cells
        history.append_record((
            state.t, tuple(s.requests), tuple(s.accepted), tuple(s.line),
            tuple(map(cells.__getitem__, s.line)),  # line_p, read from p_correct by the log
            tuple(s.rejections), tuple(s.admissions), tuple(s.served), tuple(s.overtaken),
            tuple(s.moves), tuple(s.finalised), state.fatigue,
        ))  # fmt: skip

    # -- the pieces ---------------------------------------------------------------------------
    def end_charges(self, state: SearchState) -> list[float]:
        """Each robot's end-of-episode charge: ``c_w`` per object in a non-finalised cell.

        An object in a finalised cell is not charged again: if it was finalised as absent
        it was already charged as a wrong detection (docs/model.md section 3).
        """
        objects = state.world.objects.reshape(state.n_robots, state.n_cells)
        unfound = np.count_nonzero(objects & ~state.final, axis=1).tolist()
        cw = self._c_wrong
        return [cw * n if n else 0.0 for n in unfound]

    def finalise(
        self, state: SearchState, r: int, c: int, by: str, finalised: list[FinalRecord]
    ) -> float:
        """Make robot ``r``'s detection at cell ``c`` final (``by`` whom); its cost."""
        if by == "human":
            declared = state.human[r][c]
            state.belief[r, c] = 1.0 if declared else 0.0
        else:
            declared = state.observed[r][c]
            state.belief[r, c] = state.p_present[r][c]
        correct = declared == state.objects[r][c]
        # A detection is final once: the robot then moves (R, rejected, served) or is done.
        state.final[r, c] = True
        state.final_count[r] += 1
        state.n_final += 1
        if declared:
            state.declared[r, c] = True
            state.n_declared += 1
        finalised.append((r, c, declared, correct, by))
        if correct:
            return 0.0
        state.cost_wrong += self._c_wrong
        return self._c_wrong

    def line_order(
        self, state: SearchState, candidates: list[int], cells: list[int]
    ) -> tuple[list[int], list[int]]:
        """The station's line and rejections, as indices into ``candidates``."""
        m = len(candidates)
        if m == 0:
            return [], []
        if self._line_method >= 0 and self._finite_terms and self._finite_weights:
            buffer = self._buffer
            buffer[:m] = candidates
            kind, method, weights = self._line_args
            size = line_kernel(
                kind, method, buffer[:m], state.cell, weights, state.p_correct,
                self._line_x, self._line_y, self._monotone, self._line_out,
            )  # fmt: skip
            both = self._line_out[:m].tolist()
            return both[:size], both[size:]
        idx = np.asarray(candidates, dtype=np.int64)
        p = state.p_correct[idx, state.cell[idx]]
        order = order_from_matrix(self.net_advantages(state, idx, p), p, self.ordering)
        return order.line.tolist(), order.rejected.tolist()

    def net_advantages(
        self, state: SearchState, idx: NDArray[np.int64], p: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The candidates' ``(m, m)`` net advantages at line positions ``1..m``."""
        m = idx.size
        if self._rule is not None:  # the model's separable form (the kernel's floats)
            assert self._w_map is not None
            wp = self._w_map[idx, state.cell[idx]][:, None]
            return combine_terms(self._rule, wp, self._line_x[None, :m], self._line_y[None, :m])
        cfg = self.config
        return self.model.net_advantage_unchecked(
            p[:, None],
            self._costs[None, :m],
            np.float64(cfg.c_wrong),
            np.float64(cfg.cost_range),
        )

    def next_cells(self, state: SearchState, robots: list[int], cells: list[int]) -> list[int]:
        """Move each robot of ``robots`` to its planner's next cell; the cells (``-1``: none).

        Updates ``state.cell`` and ``state.visited``; :meth:`move` does the rest.
        """
        hook = self.plan_hook
        if hook is not None:
            for r in robots:
                hook(r, cells[r], ~state.visited[r], state.local_cost[r])
        if self._plan_args is not None:  # the kernel itself, without next_cells' checks
            kernel, head, tables, counters = self._plan_args
            rob = self._buffer[: len(robots)]
            rob[:] = robots
            kernel(*head, rob, *tables, rob, counters)  # rob in place
            return rob.tolist()
        planner = self.planner
        if self._use_kernel:
            assert isinstance(planner, DPPlanner)
            return planner.next_cells(
                state.cell, state.visited, state.local_cost, robots, self.memo, move=True
            ).tolist()
        out = []
        for r in robots:
            unvisited = ~state.visited[r]
            nxt = (
                planner.next_cell(cells[r], unvisited, state.local_cost[r])
                if unvisited.any()
                else None
            )
            if nxt is not None:
                state.cell[r] = nxt
                state.visited[r, nxt] = True
            out.append(-1 if nxt is None else int(nxt))
        return out


__all__ = ["FinalRecord", "Mechanics", "PlanHook", "line_terms"]
