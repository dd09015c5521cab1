"""The per-episode state of a search: every fact of an episode, stored once.

:class:`SearchState` is what the mechanics (:mod:`regret_search_env.core.mechanics`)
advance, what the observations (:mod:`regret_search_env.env.observation`), the events
(:mod:`regret_search_env.core.events`) and the metrics (:mod:`regret_search_env.core.metrics`)
are computed from, and what the environment's inspection methods read.

Layout. Every per-robot fact is an array whose leading axis is the robot (``(R,)`` or
``(R, H W)``, cells flattened row-major), so that a batched simulator can later add a
leading axis of independent episodes without changing the meaning of any field. Scalars
of the episode (step, counters, fatigue, costs) are plain Python numbers.

Python lists are kept only where the step reads single entries in its hot loop; those lists
*are* the state (there is no numpy twin): the world's per-cell readings and truth that
the step reads when a detection becomes final (``observed``, ``human``, ``objects`` and
``p_present``; their numpy originals are the immutable :class:`~regret_search_env.world.World`
the episode was started from), the line, the paths and the returns.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

from regret_search_env.beliefs import (
    detection_accuracy_unchecked,
    posterior_correct_unchecked,
    posterior_present_unchecked,
)
from regret_search_env.world import World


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


def episode_tables(
    world: World, sensors: NDArray[np.float64], c_wrong: float, decision_p: str = "posterior"
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The per-cell tables an episode derives from its world: priors, ``p_r``, local costs.

    Written once for every simulator of the package (:meth:`SearchState.start` and the
    batched :mod:`regret_search_env.vector`, which starts several episodes at once with
    :func:`start_tables`), so both decide and plan on the same floats.

    Args:
        world: The episode's world.
        sensors: ``(R, 2)`` each robot's ``(a_r, d_r)``, probabilities.
        c_wrong: The cost ``c_w`` of a wrong final detection.
        decision_p: ``"posterior"`` or ``"prior_predictive"`` (docs/model.md section 2).

    Returns:
        ``(R, H W)`` float64 arrays: the priors ``q`` (a view of the world's), the
        ``p_correct`` of every decision and the planner's local cost ``(1 - pbar) c_w``.
    """
    n = world.n_robots
    cells = int(np.prod(world.region_shape))
    priors = world.priors.reshape(n, cells)
    p_correct, local_cost = start_tables(
        priors, world.observations.reshape(n, cells), sensors, c_wrong, decision_p
    )
    return priors, p_correct, local_cost


def start_tables(
    priors: NDArray[np.float64],
    observed: NDArray[np.bool_],
    sensors: NDArray[np.float64],
    c_wrong: float,
    decision_p: str = "posterior",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``p_correct`` and the local cost of every cell, for one episode or a stack of them.

    Every entry is computed elementwise from its cell's prior, reading and robot's sensor,
    so an episode gets the same floats alone or stacked with others. The inputs are not
    checked again (this runs at every episode's start): a world's arrays were validated
    when it was made, and ``sensors`` must be probabilities, as a
    :class:`~regret_search_env.env.config.ScenarioConfig`'s are.

    Args:
        priors: ``(..., R, H W)`` float64 priors ``q``.
        observed: ``(..., R, H W)`` the sensor readings ("present").
        sensors: ``(R, 2)`` each robot's ``(a_r, d_r)``.
        c_wrong: The cost ``c_w`` of a wrong final detection.
        decision_p: ``"posterior"`` or ``"prior_predictive"`` (docs/model.md section 2).

    Returns:
        ``p_correct`` and ``(1 - pbar) c_w``, float64 arrays of ``priors``' shape.
    """
    sensors = np.asarray(sensors, dtype=np.float64)
    a, d = sensors[:, 0:1], sensors[:, 1:2]
    pbar = detection_accuracy_unchecked(priors, a, d)
    if decision_p == "prior_predictive":
        p_correct = pbar.copy()
    else:
        p_correct = posterior_correct_unchecked(priors, a, d, observed)
    return p_correct, (1.0 - pbar) * c_wrong


@dataclass(eq=False, slots=True)
class SearchState:
    """One episode of the search, as the mechanics advance it.

    Build it with :meth:`start`. Arrays have the robot on their leading axis and the
    flattened cell of the robot's region after it.

    Attributes:
        world: The world of the episode (immutable).
        n_robots: ``R``, robots (and regions).
        n_cells: ``H W``, cells per region.
        k_target: The number of "present" declarations that ends the episode.
        priors: ``(R, H W)`` float64 priors ``q`` (a view of the world's).
        p_correct: ``(R, H W)`` float64 probability that each cell's detection is right,
            the ``p_r`` of every decision: the posterior given the reading, or with
            ``decision_p="prior_predictive"`` the reading-free ``a (1 - q) + d q``.
        local_cost: ``(R, H W)`` float64 expected local cost ``(1 - pbar) c_w`` the planner
            uses.
        observed: ``[r][c]`` the sensor of robot ``r`` reads "present" at cell ``c``.
        human: ``[r][c]`` the human's check reads "present".
        objects: ``[r][c]`` the cell holds an object.
        p_present: ``[r][c]`` the posterior that the cell holds an object, given the reading.
        cell: ``(R,)`` int64 each robot's cell.
        status: ``(R,)`` int64 each robot's :class:`RobotStatus`.
        visited: ``(R, H W)`` bool cells each robot has stood on.
        final: ``(R, H W)`` bool cells whose detection is final.
        declared: ``(R, H W)`` bool cells declared "present".
        belief: ``(R, H W)`` float64 belief that each cell holds an object.
        final_count: ``(R,)`` int64 final cells of each region.
        line: Robots waiting in the station's line, position 1 first.
        paths: The cells each robot has stood on, in order.
        returns: Each robot's summed rewards.
        admitted_cost: Each robot's ``c_H(n)`` at the position it was given when last
            admitted (read at its service with ``human_cost_at="service"``).
        human_costs: ``c_H(1..R)`` now, as floats (the fatigue moves it).
        fatigue: The human's fatigue, ``None`` without a fatigue model.
        t: Steps taken.
        n_final: Final cells in all regions (the sum of ``final_count``).
        n_declared: Cells declared "present" (the count of ``declared``).
        services, requests, rejections: Counts of the episode so far.
        queue_sum: Sum over steps of the line length after ordering.
        fatigue_sum: Sum over steps of the fatigue after each step.
        team_cost: The incurred cost: the sum of the costs charged in the steps (numpy's
            summation order per step), without the end-of-episode charge.
        cost_wrong, cost_human, cost_travel: The incurred cost's three parts.
        end_charges: Each robot's end-of-episode charge, ``c_w`` per object in a
            non-finalised cell of its region (docs/model.md section 3); empty until the
            episode ends.
        cost_missed: The sum of ``end_charges`` (0 until the episode ends).
        terminated, truncated: How the episode ended (both False while it runs).
    """

    world: World
    n_robots: int
    n_cells: int
    k_target: int
    priors: NDArray[np.float64]
    p_correct: NDArray[np.float64]
    local_cost: NDArray[np.float64]
    observed: list[list[bool]]
    human: list[list[bool]]
    objects: list[list[bool]]
    p_present: list[list[float]]
    cell: NDArray[np.int64]
    status: NDArray[np.int64]
    visited: NDArray[np.bool_]
    final: NDArray[np.bool_]
    declared: NDArray[np.bool_]
    belief: NDArray[np.float64]
    final_count: NDArray[np.int64]
    line: list[int]
    paths: list[list[int]]
    returns: list[float]
    admitted_cost: list[float]
    human_costs: list[float]
    fatigue: float | None
    t: int = 0
    n_final: int = 0
    n_declared: int = 0
    services: int = 0
    requests: int = 0
    rejections: int = 0
    queue_sum: int = 0
    fatigue_sum: float = 0.0
    team_cost: float = 0.0
    cost_wrong: float = 0.0
    cost_human: float = 0.0
    cost_travel: float = 0.0
    end_charges: tuple[float, ...] = ()
    cost_missed: float = 0.0
    terminated: bool = False
    truncated: bool = False

    @classmethod
    def start(
        cls,
        world: World,
        sensors: NDArray[np.float64],
        c_wrong: float,
        start_cell: int,
        k_target: int,
        human_costs: NDArray[np.float64],
        fatigue: float | None,
        decision_p: str = "posterior",
    ) -> SearchState:
        """The state at the start of an episode: every robot on ``start_cell``, observed.

        Args:
            world: The episode's world.
            sensors: ``(R, 2)`` each robot's ``(a_r, d_r)``.
            c_wrong: The cost ``c_w`` of a wrong final detection.
            start_cell: The flat start cell of every robot.
            k_target: Declarations that end the episode.
            human_costs: ``c_H(1..R)`` at the start.
            fatigue: The human's fatigue at the start (``None`` without a fatigue model).
            decision_p: ``"posterior"`` or ``"prior_predictive"``: what ``p_correct`` holds
                (docs/model.md section 2).
        """
        n = world.n_robots
        cells = int(np.prod(world.region_shape))
        priors, p_correct, local_cost = episode_tables(world, sensors, c_wrong, decision_p)
        observed = world.observations.reshape(n, cells)
        a, d = sensors[:, 0:1], sensors[:, 1:2]
        visited = np.zeros((n, cells), dtype=bool)
        visited[:, start_cell] = True
        return cls(
            world=world,
            n_robots=n,
            n_cells=cells,
            k_target=k_target,
            priors=priors,
            p_correct=p_correct,
            local_cost=local_cost,
            observed=observed.tolist(),
            human=world.human_observations.reshape(n, cells).tolist(),
            objects=world.objects.reshape(n, cells).tolist(),
            p_present=posterior_present_unchecked(priors, a, d, observed).tolist(),
            cell=np.full(n, start_cell, dtype=np.int64),
            status=np.full(n, RobotStatus.PENDING, dtype=np.int64),
            visited=visited,
            final=np.zeros((n, cells), dtype=bool),
            declared=np.zeros((n, cells), dtype=bool),
            belief=priors.copy(),
            final_count=np.zeros(n, dtype=np.int64),
            line=[],
            paths=[[start_cell] for _ in range(n)],
            returns=[0.0] * n,
            admitted_cost=[0.0] * n,
            human_costs=[float(c) for c in human_costs],
            fatigue=fatigue,
        )

    @property
    def done(self) -> bool:
        """Whether the episode ended (terminated or truncated)."""
        return self.terminated or self.truncated


__all__ = ["RobotStatus", "SearchState", "episode_tables", "start_tables"]
