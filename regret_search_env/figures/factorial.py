"""The factorial figure: the four robots x station teams per scenario, one panel per metric."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from regret_search_env.figures.common import PathLike, save_figure

#: Labels of the headline figures on the panels' x axes.
LABELS = {
    "objects_found_pct": "objects found (%)",
    "human_services": "human services",
    "avg_queue_length": "average line",
    "duration_steps": "duration (steps)",
    "mission_cost": "mission cost",
}
#: Colours of the teams of the design (the paper's two keep their usual colours).
FACTORIAL_COLOURS = {
    "ev": "#1f77b4",
    "regret_robots": "#ff7f0e",
    "regret_station": "#9467bd",
    "regret": "#d62728",
}


def plot_factorial(summary: dict[str, Any], path: PathLike) -> Path:
    """The ``factorial`` study's teams: mean and 95% interval of each metric, per scenario.

    One row of panels per scenario, one panel per metric; in each, the four teams (rows,
    labelled with their robots' and station's models) with their means over the seeds and
    95% intervals. The title of each panel gives the claim's factor where the metric has a
    paper claim in that scenario.

    Args:
        summary: The summary of
            :func:`~regret_search_env.experiments.studies.factorial.run_factorial`.
        path: Where to write the PNG.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    scenarios, metrics, teams = summary["scenarios"], summary["metrics"], list(summary["teams"])
    if not (scenarios and metrics and teams):
        raise ValueError("plot_factorial needs at least one scenario, metric and team")
    rows = {(r["scenario"], r["team"]): r for r in summary["rows"]}
    produced = {(c["scenario"], c["metric"]): c["produced_by"] for c in summary["claims"]}
    fig = Figure(
        figsize=(3.0 * len(metrics) + 1.8, 1.9 * len(scenarios) + 1.4), layout="constrained"
    )
    axes = fig.subplots(len(scenarios), len(metrics), squeeze=False, sharey=True)
    labels = [
        f"{t}\n(robots {summary['teams'][t]['robots']}, station {summary['teams'][t]['station']})"
        for t in teams
    ]
    for i, scenario in enumerate(scenarios):
        for j, metric in enumerate(metrics):
            ax = axes[i][j]
            for y, team in enumerate(teams):
                row = rows.get((scenario, team))
                if row is None:
                    continue
                stat = row["metrics"][metric]
                lo, hi = stat["ci95"]
                colour = FACTORIAL_COLOURS.get(team, "black")
                ax.errorbar(
                    stat["mean"],
                    y,
                    xerr=[[stat["mean"] - lo], [hi - stat["mean"]]],
                    fmt="o",
                    color=colour,
                    ms=6,
                    capsize=3,
                )
            ax.grid(True, axis="x", alpha=0.3)
            ax.set_yticks(range(len(teams)), labels, fontsize=7)
            ax.set_ylim(len(teams) - 0.5, -0.5)
            if (scenario, metric) in produced:
                ax.set_title(f"claim produced by: {produced[(scenario, metric)]}", fontsize=8)
            if i == len(scenarios) - 1:
                ax.set_xlabel(LABELS.get(metric, metric))
            if j == 0:
                ax.set_ylabel(scenario, fontsize=9)
    fig.suptitle(
        f"Robots x station: the four teams (mean, 95% CI over {summary['seeds']['count']} "
        "evaluation seeds)",
        fontsize=11,
    )
    return save_figure(fig, path)
