"""One validated configuration object for the environment, and the model's named scenarios.

Like highway-env's configuration, every field has a documented default and range, and an
invalid value is refused when the configuration is built, with a message that names the
field, the value and the allowed range (docs/model.md section 8). Scenarios are plain
:class:`ScenarioConfig` instances; any field can be overridden by name::

    cfg = ScenarioConfig.from_scenario("low_accuracy_high_cost", human_cost=-5.0)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from regret_search_env._validation import (
    COST_LIMIT,
    MEMORY_LIMIT_BYTES,
    check_choice,
    check_int,
    check_real,
    fail,
)
from regret_search_env.decision.schedules import (
    HumanCostSchedule,
    LinearHumanCost,
    as_human_cost,
)
from regret_search_env.human import FatigueModel
from regret_search_env.planning import (
    MAX_HORIZON,
    SCAN_TABLE_LIMIT_BYTES,
    check_distinct_memory,
)
from regret_search_env.planning import PLANNER_NAMES as PLANNERS
from regret_search_env.world import World

#: The accounting and mechanics options (docs/model.md sections 3 and 6): field -> allowed
#: values, the first being the default.
MECHANICS_OPTIONS: dict[str, tuple[str, ...]] = {
    "reward": ("mission", "incurred"),
    "human_cost_at": ("service", "admission"),
    "stop_rule": ("declared", "all_cells"),
    "decision_p": ("posterior", "prior_predictive"),
    "exchange": ("next_step", "same_step"),
}
#: The default of each option of :data:`MECHANICS_OPTIONS`.
MECHANICS_DEFAULTS: dict[str, str] = {k: v[0] for k, v in MECHANICS_OPTIONS.items()}

#: Estimated bytes per robot (its agent name, spaces, per-robot lists and tables; measured
#: with ``tracemalloc``: about 3.4 KiB).
BYTES_PER_ROBOT = 4096
#: Estimated bytes per cell of the domain (the world, its draw's temporaries, the beliefs
#: and the state's per-cell lists, the planner's offsets; measured: about 640 B).
BYTES_PER_CELL = 768


@dataclass(frozen=True)
class ScenarioConfig:
    """Everything that defines a search task (docs/model.md sections 1, 3, 6-8).

    Attributes:
        n_robots: Number of robots ``R``, ``>= 1``. Every size (``n_robots``,
            ``region_shape``, ``layout``, ``horizon``, ``max_steps``) is also bounded by
            memory: a configuration whose :func:`estimate_memory` exceeds
            :data:`MEMORY_LIMIT_BYTES` (4 GiB) is refused, naming the field and the estimate.
        region_shape: ``(H, W)`` cells of each robot's region, each ``>= 1``.
        layout: ``(rows, cols)`` of the regions on screen; ``rows * cols >= n_robots``.
            ``None``: 2 x 5 for ten robots, else a near-square grid.
        n_objects: Objects ``K`` in the whole domain, in ``[0, R * H * W]`` (and at most
            the cells with a non-zero prior, checked when a world is drawn).
        prior_range: ``(low, high)`` of the i.i.d. uniform cell priors, ``0 <= low <= high <= 1``.
        sensor: ``(a, d)`` for every robot, or one ``(a, d)`` per robot; each in ``[0, 1]``.
        c_wrong: Cost ``c_w`` of a wrong detection, in ``[-1e12, 0)`` (``COST_LIMIT``).
        human_cost: ``c_H(n)``: a negative slope or a strictly decreasing schedule with at
            least ``n_robots`` entries; ``c_H(1..R)`` (with fatigue also the exhausted
            human's) must stay ``>= -1e12``. With a ``fatigue`` model it is the schedule at the
            start of an episode, ``c_H(n) = fatigue.slope(fatigue.initial) n``: ``None``
            derives it, anything else must be that linear schedule.
        c_range: Normaliser of the regret model, in ``(0, 1e12]``; ``None`` means ``|c_wrong|``.
        service_rate: Robots ``k`` the human serves per step, ``>= 1``.
        human_accuracy: Probability that the human's check is correct, in ``[0, 1]``.
        planner: ``"dp"``, ``"greedy"`` or ``"lawnmower"``.
        horizon: DP horizon ``h``, in ``[1, 1000]`` (``MAX_HORIZON``: the look-ahead may
            revisit cells, so a longer one is not equivalent to ``h = H W``).
        kappa: Transition cost per unit distance, in ``[-1e12, 0]``.
        start_cell: ``(row, col)`` of every robot's start cell inside its region.
        max_steps: Truncation, ``>= 1``; ``None`` means 20 x the cells of one region.
        fatigue: ``None`` (a human whose costs never change, the paper's model) or a
            :class:`~regret_search_env.human.FatigueModel`: the slope of ``c_H(n)`` then
            follows the human's recent workload from ``fresh_slope`` toward
            ``tired_slope``, and the observations gain a ``fatigue`` entry.
        reward: What the rewards sum to (docs/model.md sections 3 and 6): ``"mission"``
            (the default: the final step's rewards also carry the end-of-episode charge,
            ``c_w`` per object in a non-finalised cell of the robot's region, so the
            rewards sum to ``metrics()["mission_cost"]``, and a team that stops early
            does not look cheaper for the objects it never found) or ``"incurred"`` (the
            costs incurred in the steps only, no end-of-episode charge).
        human_cost_at: When ``c_H(n)`` is charged (docs/model.md section 3):
            ``"service"`` (the default: in the step the human serves the robot, at the
            position ``n`` it was given when admitted; a robot pushed out of the line, or
            still waiting when the episode ends, pays no human cost) or ``"admission"``
            (in the step a request is admitted at position ``n``; a waiter rejected later
            keeps that charge).
        stop_rule: When the episode terminates (docs/model.md section 6): ``"declared"``
            (the default, the paper's: the team's "present" declarations, false alarms
            included, reach ``K``, or every cell is finalised) or ``"all_cells"`` (only when
            every cell is finalised). Truncation at ``max_steps`` applies under both.
        decision_p: The probability ``p_r`` every decision uses, the robots' and the
            station's (docs/model.md section 2): ``"posterior"`` (the default: that the
            detection is right given the reading) or ``"prior_predictive"`` (the reading
            ignored: ``pbar_r = a_r (1 - q) + d_r q``). The observation's ``p_correct``
            entry and ``StepEvents.line_p`` then carry that value; the belief map stays the
            posterior.
        exchange: When a robot that leaves the line (served or rejected) moves
            (docs/model.md section 6): ``"next_step"`` (the default: it spends that step on
            the exchange, status ``EXCHANGE``, and moves in the next) or ``"same_step"``
            (it moves in the step it leaves the line; no robot is then ever in
            ``EXCHANGE`` at the start of a step).
        revisits: Whether the DP planner's look-ahead may revisit a planned cell
            (docs/model.md section 7): ``True`` (the default, the recursion as written) or
            ``False`` (distinct planned cells: the greedy-distinct rollout of
            :class:`~regret_search_env.planning.DPPlanner`, exact for ``horizon <= 2``, an
            approximation beyond; numpy, not the compiled kernel). Only ``planner="dp"``
            reads it.
    """

    n_robots: int = 10
    region_shape: tuple[int, int] = (10, 10)
    layout: tuple[int, int] | None = None
    n_objects: int = 100
    prior_range: tuple[float, float] = (0.0, 0.2)
    sensor: tuple[float, float] | tuple[tuple[float, float], ...] = (0.7, 0.7)
    c_wrong: float = -30.0
    human_cost: Any = -1.5
    c_range: float | None = None
    service_rate: int = 3
    human_accuracy: float = 1.0
    planner: str = "dp"
    horizon: int = 10
    kappa: float = -2.0
    start_cell: tuple[int, int] = (0, 0)
    max_steps: int | None = None
    fatigue: FatigueModel | None = None
    reward: str = "mission"
    human_cost_at: str = "service"
    stop_rule: str = "declared"
    decision_p: str = "posterior"
    exchange: str = "next_step"
    revisits: bool = True
    #: Name of the scenario this configuration came from (informational).
    name: str = field(default="custom", compare=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        # Fields whose default is derived from others (``layout`` from ``n_robots``,
        # ``max_steps`` from ``region_shape``). :meth:`replace` derives them again unless
        # they are overridden: a scenario's frozen 2 x 5 layout or 20 x 100 steps must not
        # survive an override of ``n_robots`` or ``region_shape`` (it refused n_robots=11 and
        # kept max_steps = 2000 for a 2 x 2 region, against docs/model.md section 8).
        set_(
            self,
            "_derived",
            frozenset(f for f in ("layout", "max_steps", "human_cost") if getattr(self, f) is None),
        )
        r = check_int("n_robots", self.n_robots, low=1)
        set_(self, "n_robots", r)
        h, w = _pair_of_ints("region_shape", self.region_shape, low=1)
        set_(self, "region_shape", (h, w))
        if self.layout is None:
            layout = (2, 5) if r == 10 else _near_square(r)
        else:
            layout = _pair_of_ints("layout", self.layout, low=1)
            if layout[0] * layout[1] < r:
                raise fail("layout", self.layout, f"rows * cols >= n_robots = {r}")
        set_(self, "layout", layout)
        # Before anything of the robots' size is allocated (the human-cost schedule below).
        check_memory(r, (h, w), layout, None, None)
        set_(self, "n_objects", check_int("n_objects", self.n_objects, low=0, high=r * h * w))
        lo, hi = _pair_of_reals("prior_range", self.prior_range, 0.0, 1.0)
        if lo > hi:
            raise fail("prior_range", self.prior_range, "low <= high, both in [0, 1]")
        if hi == 0.0 and self.n_objects > 0:
            # Every prior is 0, so no cell can hold an object (docs/model.md section 1): refuse
            # K > 0 here rather than only when the first world is drawn at reset().
            raise fail(
                "n_objects",
                self.n_objects,
                "0 when prior_range = (0, 0) (no cell can hold an object)",
            )
        set_(self, "prior_range", (lo, hi))
        set_(self, "sensor", _check_sensor(self.sensor, r))
        set_(
            self,
            "c_wrong",
            check_real("c_wrong", self.c_wrong, low=-COST_LIMIT, high=0.0, high_open=True),
        )
        schedule = _human_cost_schedule(self.human_cost, self.fatigue)
        if schedule.max_position is not None and schedule.max_position < r:
            # Name the field (the schedule's own message only speaks of "line positions").
            raise fail(
                "human_cost",
                self.human_cost,
                f"a strictly decreasing schedule with at least n_robots = {r} entries",
            )
        slope = getattr(schedule, "slope", None)
        if slope is not None and not slope * r >= -COST_LIMIT:  # before numpy overflows
            raise fail(
                "human_cost",
                self.human_cost,
                f"a slope whose costs c_H(1..n_robots) stay >= {-COST_LIMIT:g}, "
                f"so >= {-COST_LIMIT / r:g} with n_robots = {r}",
            )
        costs = schedule.values(r)  # refuses a non-decreasing schedule
        if costs[-1] < -COST_LIMIT:
            raise fail(
                "human_cost",
                self.human_cost,
                f"costs c_H(1..n_robots) >= {-COST_LIMIT:g} (c_H({r}) = {costs[-1]:g})",
            )
        if self.fatigue is not None:
            tired = self.fatigue.slope(1.0) * r  # a Python float: no overflow warning
            if not tired >= -COST_LIMIT:
                raise fail(
                    "fatigue.tired_slope",
                    self.fatigue.tired_slope,
                    f"a slope whose costs c_H(1..n_robots) stay >= {-COST_LIMIT:g} "
                    f"(c_H({r}) of the exhausted human = {tired:g})",
                )
        set_(self, "human_cost", schedule)
        if self.c_range is not None:
            set_(
                self,
                "c_range",
                check_real("c_range", self.c_range, low=0.0, low_open=True, high=COST_LIMIT),
            )
        set_(self, "service_rate", check_int("service_rate", self.service_rate, low=1))
        set_(
            self,
            "human_accuracy",
            check_real("human_accuracy", self.human_accuracy, low=0.0, high=1.0),
        )
        check_choice("planner", self.planner, tuple(PLANNERS))
        set_(self, "horizon", check_int("horizon", self.horizon, low=1, high=MAX_HORIZON))
        set_(self, "kappa", check_real("kappa", self.kappa, low=-COST_LIMIT, high=0.0))
        sr, sc = _pair_of_ints("start_cell", self.start_cell, low=0)
        if sr >= h or sc >= w:
            raise fail("start_cell", self.start_cell, f"(row, col) inside the region {h} x {w}")
        set_(self, "start_cell", (sr, sc))
        steps = 20 * h * w if self.max_steps is None else self.max_steps
        set_(self, "max_steps", check_int("max_steps", steps, low=1))
        check_memory(r, (h, w), layout, self.horizon, self.max_steps)
        for name, choices in MECHANICS_OPTIONS.items():
            check_choice(name, getattr(self, name), choices)
        if not isinstance(self.revisits, (bool, np.bool_)):
            raise fail("revisits", self.revisits, "True or False")
        set_(self, "revisits", bool(self.revisits))
        if self.planner == "dp":
            check_distinct_memory(h * w, self.revisits)

    # -- derived quantities ----------------------------------------------------------------
    @property
    def schedule(self) -> HumanCostSchedule:
        """The human-cost schedule ``c_H(n)`` as a schedule object."""
        return self.human_cost  # type: ignore[no-any-return]

    @property
    def cost_range(self) -> float:
        """``c_range`` with its default ``|c_wrong|`` applied."""
        return abs(self.c_wrong) if self.c_range is None else float(self.c_range)

    def draw_world(self, rng: np.random.Generator) -> World:
        """A random world of this configuration from ``rng`` (docs/model.md section 1).

        The environment's reset and the batched simulator's both draw through this, so a
        seed gives both the same world.
        """
        return World.generate(
            rng,
            n_robots=self.n_robots,
            region_shape=self.region_shape,
            n_objects=self.n_objects,
            prior_range=self.prior_range,
            sensors=self.sensors,
            human_accuracy=self.human_accuracy,
        )

    @property
    def cells_per_region(self) -> int:
        """``H * W``."""
        return self.region_shape[0] * self.region_shape[1]

    @property
    def sensors(self) -> np.ndarray:
        """``(R, 2)`` array of each robot's ``(a_r, d_r)``."""
        arr = np.asarray(self.sensor, dtype=np.float64)
        return np.broadcast_to(arr.reshape(-1, 2), (self.n_robots, 2)).copy()

    @property
    def start_index(self) -> int:
        """Row-major index of the start cell inside a region."""
        return self.start_cell[0] * self.region_shape[1] + self.start_cell[1]

    def replace(self, **overrides: Any) -> ScenarioConfig:
        """A copy with some fields replaced (validated again).

        ``layout`` and ``max_steps``, when they were left at their derived default, are
        derived again from the new fields unless they are overridden too. ``max_cycles``
        (PettingZoo's name, read by its ``max_cycles_test``) is an alias of ``max_steps``.
        """
        if "max_cycles" in overrides:
            cycles = overrides.pop("max_cycles")
            cycles = None if cycles is None else check_int("max_cycles", cycles, low=1)
            steps = overrides.get("max_steps", cycles)
            steps = None if steps is None else check_int("max_steps", steps, low=1)
            if steps != cycles:
                raise fail("max_cycles", cycles, f"the same as max_steps = {steps} (an alias)")
            overrides["max_steps"] = cycles
        unknown = set(overrides) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise fail("override", sorted(unknown)[0], "a field of ScenarioConfig: " + FIELDS)
        for name in getattr(self, "_derived", ()):
            overrides.setdefault(name, None)  # derive it again from the new fields
        return dataclasses.replace(self, **overrides)

    @classmethod
    def from_scenario(
        cls, scenario: str = "high_accuracy_low_cost", **overrides: Any
    ) -> ScenarioConfig:
        """The named scenario of docs/model.md section 8, with any field overridden."""
        check_choice("scenario", scenario, tuple(SCENARIOS))
        return SCENARIOS[scenario].replace(**overrides)

    def to_dict(self) -> dict[str, Any]:
        """The configuration as JSON-serialisable values (for result files)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "fatigue" and value is None:
                continue  # no fatigue model: the paper's human, recorded by its absence
            if isinstance(value, HumanCostSchedule):
                value = describe_schedule(value)
            elif isinstance(value, FatigueModel):
                value = dataclasses.asdict(value)
            out[f.name] = value
        return out


def estimate_memory(
    n_robots: int,
    region_shape: tuple[int, int],
    layout: tuple[int, int] = (1, 1),
    horizon: int = 1,
    max_steps: int = 1,
    render: bool = False,
) -> dict[str, int]:
    """Estimated peak bytes of an environment of this size, by part (validated sizes).

    Parts: ``robots`` (:data:`BYTES_PER_ROBOT` each), ``cells`` (:data:`BYTES_PER_CELL`
    for each of the ``R H W`` cells), ``planner`` (the DP kernel's per-robot tables,
    ``R h H W`` values, links and flags, and the kernel's scan tables: per-row ones up to
    ``SCAN_TABLE_LIMIT_BYTES``, with their build's temporaries), ``history`` (the events of
    the longest possible episode: it ends by ``max_steps`` and, as a step without any
    finalised cell leaves every robot moving, by ``2 R H W + 1`` steps) and, with
    ``render``, ``frame`` (the RGBA canvas and RGB frame of ``render()`` for the
    ``layout``). An upper estimate, within a small
    factor of what ``tracemalloc`` measures, so that a refusal never comes as a surprise.

    Args:
        n_robots: ``R``.
        region_shape: ``(H, W)``.
        layout: ``(rows, cols)`` of the regions on screen.
        horizon: The DP horizon ``h``.
        max_steps: The truncation.
        render: Count the frame of an ``"rgb_array"`` or ``"human"`` render mode.

    Returns:
        ``{part: bytes}``; their sum is compared with :data:`MEMORY_LIMIT_BYTES`.
    """
    cells_per_region = region_shape[0] * region_shape[1]
    cells = n_robots * cells_per_region
    index_bytes = 2 if cells_per_region < 2**15 else 4
    rows, cols = layout
    size = 2.3 if rows * cols > 1 else 4.3
    dpi = 90  # rendering.render_rgb's
    pixels = int(dpi * (size * cols + 3.0)) * int(dpi * max((size + 0.05) * rows + 0.6, 5.0))
    steps = min(max_steps, 2 * cells + 1)
    n_cells = cells_per_region
    per_row = 12 * n_cells * n_cells
    scan = 120 * n_cells  # the shared offsets and the padded grid
    if per_row <= SCAN_TABLE_LIMIT_BYTES:
        scan += per_row + 20 * min(4 * n_cells * n_cells, 2**20)
    parts = {
        "robots": n_robots * BYTES_PER_ROBOT,
        "cells": cells * BYTES_PER_CELL,
        "planner": cells * (horizon * (8 + 4 * index_bytes) + 1) + scan,
        "history": steps * (600 + 40 * n_robots) + cells * 300,
    }
    if render:
        parts["frame"] = pixels * 7
    return parts


def check_memory(
    n_robots: int, region_shape: tuple[int, int], layout: tuple[int, int],
    horizon: int | None, max_steps: int | None, render: bool = False, layout_given: bool = True,
) -> None:  # fmt: skip
    """Refuse a configuration whose :func:`estimate_memory` exceeds the limit.

    The message names the field of the heaviest part (``layout`` for the frame, or
    ``n_robots`` when the layout was derived from it (``layout_given`` False), ``horizon``
    for the planner, ``max_steps`` for the history, else ``n_robots`` or ``region_shape``,
    whichever is larger) and gives the estimate and the sizes. ``horizon`` and
    ``max_steps`` may be ``None`` (not validated yet): they then count as 1.

    Raises:
        ValueError: If the estimate exceeds :data:`MEMORY_LIMIT_BYTES`.
    """
    parts = estimate_memory(n_robots, region_shape, layout, horizon or 1, max_steps or 1, render)
    total = sum(parts.values())
    if total <= MEMORY_LIMIT_BYTES:
        return
    heaviest = max(parts, key=lambda k: parts[k])
    cells = region_shape[0] * region_shape[1]
    name, value = {
        "frame": ("layout", layout) if layout_given else ("n_robots", n_robots),
        "planner": ("horizon", horizon),
        "history": ("max_steps", max_steps),
    }.get(heaviest, ("region_shape", region_shape) if cells >= n_robots else ("n_robots", n_robots))
    detail = ", ".join(f"{k} {v / 2**30:.3g}" for k, v in parts.items() if v >= 2**20)
    sizes = f"n_robots = {n_robots}, region_shape = {tuple(region_shape)}"
    if render:
        sizes += f", layout = {tuple(layout)}"
    if horizon is not None:
        sizes += f", horizon = {horizon}"
    if max_steps is not None:
        sizes += f", max_steps = {max_steps}"
    raise fail(
        name,
        value,
        f"a size whose estimated memory stays under {MEMORY_LIMIT_BYTES / 2**30:g} GiB: "
        f"{sizes} need about {total / 2**30:.3g} GiB ({detail} GiB)",
    )


def describe_schedule(schedule: HumanCostSchedule) -> Any:
    """A JSON-friendly description of a schedule (a slope, a table, or its repr)."""
    slope = getattr(schedule, "slope", None)
    if slope is not None:
        return float(slope)
    table = getattr(schedule, "table", None)
    if table is not None:
        return list(table)
    return repr(schedule)


FIELDS = ", ".join(f.name for f in dataclasses.fields(ScenarioConfig) if f.name != "name")


def _human_cost_schedule(value: Any, fatigue: Any) -> HumanCostSchedule:
    """``human_cost`` as a schedule, consistent with the fatigue model if there is one.

    With fatigue, ``c_H`` is the fatigue model's linear schedule at the initial fatigue;
    ``None`` derives it. Another value is refused rather than silently ignored (which of
    the two would the user have meant?).
    """
    if fatigue is not None and not isinstance(fatigue, FatigueModel):
        raise fail("fatigue", fatigue, "None or a regret_search_env.human.FatigueModel")
    if fatigue is None:
        if value is None:
            raise fail(
                "human_cost", value, "a negative slope or a strictly decreasing schedule "
                "(None only with a fatigue model, which derives it)",
            )  # fmt: skip
        return as_human_cost(value)
    start = LinearHumanCost(fatigue.slope(fatigue.start()))
    if value is None:
        return start
    schedule = as_human_cost(value)
    if not (isinstance(schedule, LinearHumanCost) and schedule.slope == start.slope):
        raise fail(
            "human_cost",
            value,
            f"None or the fatigue model's starting slope {start.slope:g} "
            "(with a fatigue model c_H(n) = fatigue.slope(fatigue.initial) n)",
        )
    return schedule


def _pair_of_ints(name: str, value: Any, low: int) -> tuple[int, int]:
    if not isinstance(value, Sequence) or len(value) != 2:
        raise fail(name, value, f"a pair of integers >= {low}")
    return (check_int(f"{name}[0]", value[0], low=low), check_int(f"{name}[1]", value[1], low=low))


def _pair_of_reals(name: str, value: Any, low: float, high: float) -> tuple[float, float]:
    if not isinstance(value, Sequence) or len(value) != 2:
        raise fail(name, value, f"a pair of reals in [{low:g}, {high:g}]")
    return (
        check_real(f"{name}[0]", value[0], low=low, high=high),
        check_real(f"{name}[1]", value[1], low=low, high=high),
    )


def _check_sensor(value: Any, n_robots: int) -> tuple[Any, ...]:
    arr = np.asarray(value, dtype=object)
    if arr.shape == (2,):
        a, d = _pair_of_reals("sensor", tuple(value), 0.0, 1.0)
        return (a, d)
    if arr.shape == (n_robots, 2):
        return tuple(
            _pair_of_reals(f"sensor[{i}]", tuple(v), 0.0, 1.0) for i, v in enumerate(value)
        )
    raise fail("sensor", value, f"one (a, d) pair or {n_robots} pairs, each in [0, 1]")


def _near_square(n: int) -> tuple[int, int]:
    rows = int(np.floor(np.sqrt(n)))
    return rows, int(np.ceil(n / rows))


#: The named scenarios of docs/model.md section 8.
SCENARIOS: dict[str, ScenarioConfig] = {
    "high_accuracy_low_cost": ScenarioConfig(
        sensor=(0.7, 0.7), human_cost=-1.5, name="high_accuracy_low_cost"
    ),
    "low_accuracy_high_cost": ScenarioConfig(
        sensor=(0.5, 0.5), human_cost=-10.0, name="low_accuracy_high_cost"
    ),
    "path_planning": ScenarioConfig(
        n_robots=1,
        region_shape=(20, 20),
        # No explicit layout: the default for one robot is 1 x 1 (docs/model.md section 8), and an
        # explicit one would refuse an override of n_robots.
        n_objects=40,
        sensor=(0.7, 0.9),
        human_cost=-1.5,
        horizon=50,
        name="path_planning",
    ),
    # A human who tires (issue: the paper's two scenarios stand for a fresh and a tired
    # operator): the robots and the world of high_accuracy_low_cost, and a human whose cost
    # slope starts at that scenario's -1.5 and moves toward low_accuracy_high_cost's -10
    # as their busy fraction accumulates (rate 0.02: a time constant of 50 steps, a fraction
    # of an episode's few hundred steps, so one episode spans fresh to tired).
    "fatigue": ScenarioConfig(
        sensor=(0.7, 0.7),
        human_cost=None,
        fatigue=FatigueModel(fresh_slope=-1.5, tired_slope=-10.0, rate=0.02),
        name="fatigue",
    ),
}
