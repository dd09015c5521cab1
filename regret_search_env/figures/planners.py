"""The planners figure: each planner's paired effect against the DP, per scenario and metric."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from regret_search_env.figures.common import PathLike
from regret_search_env.figures.effects import plot_effect_grid

#: Labels of the compared quantities on the panels' x axes.
LABELS = {
    "cost_travel": "travel cost",
    "cost_wrong": "wrong-detection cost",
    "mission_cost": "mission cost",
    "objects_found_pct": "objects found (%)",
    "duration_steps": "duration (steps)",
}


def plot_planners(summary: dict[str, Any], path: PathLike) -> Path:
    """Forest plots of the ``planners`` study: one row of panels per scenario, one per metric.

    Each panel shows, for every planner other than the DP (rows) and every team (colour),
    the paired difference planner - dp with its 95% interval; a filled marker is an
    interval that excludes 0, a hollow one contains it, and a cross an identical result on
    every seed (the path claims per planner are in the study's table).

    Args:
        summary: The summary of
            :func:`~regret_search_env.experiments.studies.planners.run_planners`.
        path: Where to write the PNG.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    variants = list(summary["effects"])
    seeds = summary["seeds"]
    return plot_effect_grid(
        path,
        scenarios=summary["scenarios"],
        metrics=summary["metrics"],
        items=variants,
        teams=summary["teams"],
        effect=lambda v, s, t, m: summary["effects"][v][s][t][m],
        labels=LABELS,
        difference="planner - dp",
        title=f"Path planners against the DP: paired effect (95% CI, {seeds['count']} "
        "evaluation seeds; hollow = contains 0, x = identical on every seed)",
    )
