"""One validated configuration object for the environment, and the SPEC's named scenarios.

Like highway-env's configuration, every field has a documented default and range, and an
invalid value is refused when the configuration is built, with a message that names the
field, the value and the allowed range (SPEC section 8). Scenarios are plain
:class:`ScenarioConfig` instances; any field can be overridden by name::

    cfg = ScenarioConfig.from_scenario("low_accuracy_high_cost", human_cost=-5.0)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from regret_search_env._validation import check_choice, check_int, check_real, fail
from regret_search_env.decision.schedules import (
    HumanCostSchedule,
    LinearHumanCost,
    as_human_cost,
)
from regret_search_env.human import FatigueModel
from regret_search_env.planners import PLANNER_NAMES as PLANNERS


@dataclass(frozen=True)
class ScenarioConfig:
    """Everything that defines a search task (SPEC sections 1, 3, 6-8).

    Attributes:
        n_robots: Number of robots ``R``, ``>= 1``.
        region_shape: ``(H, W)`` cells of each robot's region, each ``>= 1``.
        layout: ``(rows, cols)`` of the regions on screen; ``rows * cols >= n_robots``.
            ``None``: 2 x 5 for ten robots, else a near-square grid.
        n_objects: Objects ``K`` in the whole domain, in ``[0, R * H * W]`` (and at most
            the cells with a non-zero prior, checked when a world is drawn).
        prior_range: ``(low, high)`` of the i.i.d. uniform cell priors, ``0 <= low <= high <= 1``.
        sensor: ``(a, d)`` for every robot, or one ``(a, d)`` per robot; each in ``[0, 1]``.
        c_wrong: Cost ``c_w`` of a wrong detection, ``< 0``.
        human_cost: ``c_H(n)``: a negative slope or a strictly decreasing schedule with at
            least ``n_robots`` entries. With a ``fatigue`` model it is the schedule at the
            start of an episode, ``c_H(n) = fatigue.slope(fatigue.initial) n``: ``None``
            derives it, anything else must be that linear schedule.
        c_range: Normaliser of the regret model, ``> 0``; ``None`` means ``|c_wrong|``.
        service_rate: Robots ``k`` the human serves per step, ``>= 1``.
        human_accuracy: Probability that the human's check is correct, in ``[0, 1]``.
        planner: ``"dp"``, ``"greedy"`` or ``"lawnmower"``.
        horizon: DP horizon ``h``, ``>= 1``.
        kappa: Transition cost per unit distance, ``<= 0``.
        start_cell: ``(row, col)`` of every robot's start cell inside its region.
        max_steps: Truncation, ``>= 1``; ``None`` means 20 x the cells of one region.
        fatigue: ``None`` (a human whose costs never change, the paper's model) or a
            :class:`~regret_search_env.human.FatigueModel`: the slope of ``c_H(n)`` then
            follows the human's recent workload from ``fresh_slope`` toward
            ``tired_slope``, and the observations gain a ``fatigue`` entry.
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
    #: Name of the scenario this configuration came from (informational).
    name: str = field(default="custom", compare=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        # Fields whose default is derived from others (``layout`` from ``n_robots``,
        # ``max_steps`` from ``region_shape``). :meth:`replace` derives them again unless
        # they are overridden: a scenario's frozen 2 x 5 layout or 20 x 100 steps must not
        # survive an override of ``n_robots`` or ``region_shape`` (it refused n_robots=11 and
        # kept max_steps = 2000 for a 2 x 2 region, against SPEC section 8).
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
        set_(self, "n_objects", check_int("n_objects", self.n_objects, low=0, high=r * h * w))
        lo, hi = _pair_of_reals("prior_range", self.prior_range, 0.0, 1.0)
        if lo > hi:
            raise fail("prior_range", self.prior_range, "low <= high, both in [0, 1]")
        if hi == 0.0 and self.n_objects > 0:
            # Every prior is 0, so no cell can hold an object (SPEC section 1): refuse K > 0
            # here rather than only when the first world is drawn at reset().
            raise fail(
                "n_objects",
                self.n_objects,
                "0 when prior_range = (0, 0) (no cell can hold an object)",
            )
        set_(self, "prior_range", (lo, hi))
        set_(self, "sensor", _check_sensor(self.sensor, r))
        set_(self, "c_wrong", check_real("c_wrong", self.c_wrong, high=0.0, high_open=True))
        schedule = _human_cost_schedule(self.human_cost, self.fatigue)
        if schedule.max_position is not None and schedule.max_position < r:
            # Name the field (the schedule's own message only speaks of "line positions").
            raise fail(
                "human_cost",
                self.human_cost,
                f"a strictly decreasing schedule with at least n_robots = {r} entries",
            )
        schedule.values(r)  # refuses a non-decreasing schedule
        set_(self, "human_cost", schedule)
        if self.c_range is not None:
            set_(self, "c_range", check_real("c_range", self.c_range, low=0.0, low_open=True))
        set_(self, "service_rate", check_int("service_rate", self.service_rate, low=1))
        set_(
            self,
            "human_accuracy",
            check_real("human_accuracy", self.human_accuracy, low=0.0, high=1.0),
        )
        check_choice("planner", self.planner, tuple(PLANNERS))
        set_(self, "horizon", check_int("horizon", self.horizon, low=1))
        set_(self, "kappa", check_real("kappa", self.kappa, high=0.0))
        sr, sc = _pair_of_ints("start_cell", self.start_cell, low=0)
        if sr >= h or sc >= w:
            raise fail("start_cell", self.start_cell, f"(row, col) inside the region {h} x {w}")
        set_(self, "start_cell", (sr, sc))
        steps = 20 * h * w if self.max_steps is None else self.max_steps
        set_(self, "max_steps", check_int("max_steps", steps, low=1))

    # -- derived quantities ----------------------------------------------------------------
    @property
    def schedule(self) -> HumanCostSchedule:
        """The human-cost schedule ``c_H(n)`` as a schedule object."""
        return self.human_cost  # type: ignore[no-any-return]

    @property
    def cost_range(self) -> float:
        """``c_range`` with its default ``|c_wrong|`` applied."""
        return abs(self.c_wrong) if self.c_range is None else float(self.c_range)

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
        derived again from the new fields unless they are overridden too.
        """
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
        """The named scenario of SPEC section 8, with any field overridden."""
        check_choice("scenario", scenario, tuple(SCENARIOS))
        return SCENARIOS[scenario].replace(**overrides)

    def to_dict(self) -> dict[str, Any]:
        """The configuration as JSON-serialisable values (for result files)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "fatigue" and value is None:
                # Left out without a fatigue model: the configurations (and the bench
                # fingerprints, so resumable result directories) of before it stay the same.
                continue
            if isinstance(value, HumanCostSchedule):
                value = describe_schedule(value)
            elif isinstance(value, FatigueModel):
                value = dataclasses.asdict(value)
            out[f.name] = value
        return out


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


#: The named scenarios of SPEC section 8.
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
        # No explicit layout: the default for one robot is 1 x 1 (SPEC section 8), and an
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
