"""A grid of forest plots: paired effects per scenario (rows), metric (columns) and item.

The figures of the ``choices`` and ``planners`` studies are this one picture with their own
items (a modelling choice switched, a planner against the DP) and labels.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from regret_search_env.figures.common import PathLike, save_figure, team_colour

#: The effect of ``(item, scenario, team, metric)``: ``{"mean", "ci95", "significant"}``
#: or ``None`` (not measured).
EffectOf = Callable[[str, str, str, str], Mapping[str, Any] | None]


def plot_effect_grid(
    path: PathLike,
    *,
    scenarios: Sequence[str],
    metrics: Sequence[str],
    items: Sequence[str],
    teams: Sequence[str],
    effect: EffectOf,
    labels: Mapping[str, str],
    difference: str,
    title: str,
) -> Path:
    """Draw the grid and write the PNG.

    Each panel shows, for every item (rows) and team (colour), the paired difference with
    its 95% interval: a filled marker is an interval that excludes 0, a hollow one contains
    it, a cross an effect that is exactly 0 on every seed.

    Args:
        path: Where to write the PNG.
        scenarios: One row of panels each.
        metrics: One column of panels each (x axis: ``labels[metric]`` and ``difference``).
        items: The rows of every panel.
        teams: One marker per item and team.
        effect: The effect of ``(item, scenario, team, metric)``.
        labels: Axis labels of the metrics (a metric without one is labelled by name).
        difference: What the x axis measures, e.g. ``"alternative - default"``.
        title: The figure's title.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        ValueError: Without a scenario, a metric, an item or a team.
    """
    if not (scenarios and metrics and items and teams):
        raise ValueError("an effect grid needs a scenario, a metric, an item and a team")
    fig = Figure(
        figsize=(3.0 * len(metrics) + 1.6, 0.5 * len(items) * len(teams) * len(scenarios) + 2.2),
        layout="constrained",
    )
    axes = fig.subplots(len(scenarios), len(metrics), squeeze=False, sharey=True)
    step = 1.0 / (len(teams) + 1)
    for i, scenario in enumerate(scenarios):
        for j, metric in enumerate(metrics):
            ax = axes[i][j]
            for y, item in enumerate(items):
                for k, team in enumerate(teams):
                    e = effect(item, scenario, team, metric)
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
            ax.set_yticks(range(len(items)), list(items), fontsize=8)
            ax.set_ylim(len(items) - 0.5, -0.5)
            if i == len(scenarios) - 1:
                ax.set_xlabel(f"{labels.get(metric, metric)}\n{difference}")
            if j == 0:
                ax.set_ylabel(scenario, fontsize=9)
    fig.suptitle(title, fontsize=11)
    handles = [
        Line2D([], [], marker="o", ls="", color=team_colour(t, teams), label=t) for t in teams
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=len(teams), frameon=False)
    return save_figure(fig, path)
