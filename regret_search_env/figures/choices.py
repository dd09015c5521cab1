"""The choices figure: each modelling choice's paired effect on each headline figure."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from regret_search_env.figures.common import PathLike
from regret_search_env.figures.effects import plot_effect_grid

#: Labels of the headline figures on the panels' x axes.
_LABELS = {
    "objects_found_pct": "objects found (%)",
    "human_services": "human services",
    "avg_queue_length": "average line",
    "duration_steps": "duration (steps)",
    "mission_cost": "mission cost",
}


def plot_choices(summary: dict[str, Any], path: PathLike) -> Path:
    """Forest plots of the ``choices`` study: one row of panels per scenario, one per metric.

    Each panel shows, for every choice switched to its alternative (rows) and every team
    (colour), the paired difference alternative - default with its 95% interval; a filled
    marker is an interval that excludes 0, a hollow one contains it, a cross an effect that
    is exactly 0 on every seed (:func:`~regret_search_env.figures.effects.plot_effect_grid`).

    Args:
        summary: The summary of :func:`~regret_search_env.experiments.studies.choices.run_choices`.
        path: Where to write the PNG.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    seeds = summary["seeds"]
    return plot_effect_grid(
        path,
        scenarios=summary["scenarios"],
        metrics=summary["metrics"],
        items=[c["variant"] for c in summary["choices"]],
        teams=summary["teams"],
        effect=lambda v, s, t, m: summary["effects"][v][s][t][m],
        labels=_LABELS,
        difference="alternative - default",
        title=f"Modelling choices: paired effect of each alternative (95% CI, {seeds['count']} "
        "evaluation seeds; hollow = contains 0, x = identical on every seed)",
    )
