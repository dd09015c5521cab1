"""The planners figure: each planner's paired effect against the DP, per scenario and metric."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from regret_search_env.figures.common import PathLike, save_figure, team_colour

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
    scenarios, metrics, teams = summary["scenarios"], summary["metrics"], summary["teams"]
    variants = list(summary["effects"])
    if not (scenarios and metrics and teams and variants):
        raise ValueError("plot_planners needs a scenario, a metric, a team and a planner")
    fig = Figure(
        figsize=(3.0 * len(metrics) + 1.6, 0.5 * len(variants) * len(teams) * len(scenarios) + 2.4),
        layout="constrained",
    )
    axes = fig.subplots(len(scenarios), len(metrics), squeeze=False, sharey=True)
    step = 1.0 / (len(teams) + 1)
    for i, scenario in enumerate(scenarios):
        for j, metric in enumerate(metrics):
            ax = axes[i][j]
            for y, v in enumerate(variants):
                for k, team in enumerate(teams):
                    e = summary["effects"][v][scenario][team][metric]
                    if e is None:
                        continue
                    yy = y + (k + 1) * step - 0.5
                    lo, hi = e["ci95"]
                    colour = team_colour(team, teams)
                    if e["mean"] == lo == hi == 0.0:
                        ax.plot(0.0, yy, marker="x", color=colour, ms=7)
                        continue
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
            ax.set_yticks(range(len(variants)), variants, fontsize=8)
            ax.set_ylim(len(variants) - 0.5, -0.5)
            if i == len(scenarios) - 1:
                ax.set_xlabel(f"{LABELS.get(metric, metric)}\nplanner - dp")
            if j == 0:
                ax.set_ylabel(scenario, fontsize=9)
    seeds = summary["seeds"]
    fig.suptitle(
        f"Path planners against the DP: paired effect (95% CI, {seeds['count']} evaluation "
        "seeds; hollow = contains 0, x = identical on every seed)",
        fontsize=11,
    )
    handles = [
        Line2D([], [], marker="o", ls="", color=team_colour(t, teams), label=t) for t in teams
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=len(teams), frameon=False)
    return save_figure(fig, path)
