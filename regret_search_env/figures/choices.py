"""The choices figure: each modelling choice's paired effect on each headline figure."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from regret_search_env.figures.common import PathLike, save_figure, team_colour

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
    marker is an interval that excludes 0, a hollow one contains it.

    Args:
        summary: The summary of :func:`~regret_search_env.experiments.studies.choices.run_choices`.
        path: Where to write the PNG.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    scenarios, metrics = summary["scenarios"], summary["metrics"]
    choices, teams = summary["choices"], summary["teams"]
    if not (scenarios and metrics and choices and teams):
        raise ValueError("plot_choices needs at least one scenario, metric, choice and team")
    fig = Figure(
        figsize=(3.0 * len(metrics) + 1.6, 0.55 * len(choices) * len(teams) * len(scenarios) + 1.8),
        layout="constrained",
    )
    axes = fig.subplots(len(scenarios), len(metrics), squeeze=False, sharey=True)
    step = 1.0 / (len(teams) + 1)
    for i, scenario in enumerate(scenarios):
        for j, metric in enumerate(metrics):
            ax = axes[i][j]
            for y, c in enumerate(choices):
                for k, team in enumerate(teams):
                    e = summary["effects"][c["variant"]][scenario][team][metric]
                    if e is None:
                        continue
                    yy = y + (k + 1) * step - 0.5
                    lo, hi = e["ci95"]
                    colour = team_colour(team, teams)
                    ax.errorbar(
                        e["mean"],
                        yy,
                        xerr=[[e["mean"] - lo], [hi - e["mean"]]],
                        fmt="o",
                        color=colour,
                        mfc=colour if e["significant"] else "white",
                        ms=6,
                        capsize=3,
                    )
            ax.axvline(0.0, color="black", lw=0.8)
            ax.grid(True, axis="x", alpha=0.3)
            ax.set_yticks(range(len(choices)), [c["variant"] for c in choices], fontsize=8)
            ax.set_ylim(len(choices) - 0.5, -0.5)
            if i == len(scenarios) - 1:
                ax.set_xlabel(f"{_LABELS.get(metric, metric)}\nalternative - default")
            if j == 0:
                ax.set_ylabel(scenario, fontsize=9)
    seeds = summary["seeds"]
    fig.suptitle(
        f"Modelling choices: paired effect of each alternative (95% CI, {seeds['count']} "
        "evaluation seeds; hollow = contains 0)",
        fontsize=11,
    )
    handles = [
        Line2D([], [], marker="o", ls="", color=team_colour(t, teams), label=t) for t in teams
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=len(teams), frameon=False)
    return save_figure(fig, path)
