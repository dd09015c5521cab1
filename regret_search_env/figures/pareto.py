"""The Pareto figure: objects found against human services, one point per team and scenario."""

from __future__ import annotations

import math
import posixpath
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.text import Text

from regret_search_env.figures.common import (
    PathLike,
    interval_errors,
    save_figure,
    scenario_marker,
    team_colour,
)

#: Teams up to which every point is labelled beside it; beyond, the legend alone names them
#: (dozens of labels would cover the points), set outside the axes in columns.
MAX_LABELLED_TEAMS = 12


def short_team_names(teams: Sequence[str]) -> dict[str, str]:
    """Each team's name as the figure shows it: ``learned:PATH`` without what all share.

    Learned teams are named by their policies' paths, which in a study differ only in their
    last parts (``.../policies/<scenario>/seed=0/lambda=0.1``): with two or more, the
    common directory is dropped (``learned:seed=0/lambda=0.1``); one alone keeps its last
    folder. Other names are kept.
    """
    paths = [t.removeprefix("learned:") for t in teams if t.startswith("learned:")]
    norm = {p: posixpath.normpath(p.replace(chr(92), "/")) for p in paths}
    common = ""
    if len(paths) >= 2:
        try:
            common = posixpath.commonpath(list(norm.values()))
        except ValueError:  # absolute and relative paths mixed
            common = ""
    elif paths:
        common = posixpath.dirname(norm[paths[0]])
    out = {}
    for team in teams:
        if team.startswith("learned:") and common:
            out[team] = "learned:" + posixpath.relpath(norm[team.removeprefix("learned:")], common)
        else:
            out[team] = team
    return out


def plot_pareto(rows: list[dict[str, Any]], path: PathLike) -> Path:
    """Objects found against human services, one point per (team, scenario), with 95% CIs.

    The paper's trade-off (docs/model.md section 9) in one picture: asking the human more finds more
    objects at the price of the human's time. A risk-averse regret team sits up and to the
    right of the expected-value team in ``high_accuracy_low_cost`` and down and to the left
    in ``low_accuracy_high_cost``. Colour encodes the team, the marker the scenario; each
    point is labelled with its team and carries 95% interval error bars on both axes.
    With more than :data:`MAX_LABELLED_TEAMS` teams (a study's learned policies) the points
    are not labelled one by one: the legend, beside the axes, names every team
    (:func:`short_team_names`).

    Args:
        rows: Summary rows of the benchmark, each ``{"scenario", "team", "n_seeds",
            "metrics": {NAME: {"mean", "ci95": [lo, hi]}}}`` with at least the metrics
            ``objects_found_pct`` and ``human_services``.
        path: Where to write the PNG.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    if not rows:
        raise ValueError("plot_pareto needs at least one summary row")
    teams = list(dict.fromkeys(str(r["team"]) for r in rows))
    names = short_team_names(teams)
    crowded = len(teams) > MAX_LABELLED_TEAMS
    scenarios = list(dict.fromkeys(str(r["scenario"]) for r in rows))
    fig = Figure(figsize=(8.0, 5.6), layout="constrained")
    ax = fig.add_subplot()
    points: list[tuple[float, float, str, str]] = []
    for row in rows:
        team, scenario = str(row["team"]), str(row["scenario"])
        x, xm, xp = interval_errors(row["metrics"]["human_services"])
        y, ym, yp = interval_errors(row["metrics"]["objects_found_pct"])
        colour = team_colour(team, teams)
        ax.errorbar(
            x,
            y,
            xerr=[[xm], [xp]],
            yerr=[[ym], [yp]],
            fmt=scenario_marker(scenario, scenarios),
            color=colour,
            mfc=colour,
            mec="black",
            mew=0.6,
            ms=9,
            ecolor=colour,
            elinewidth=1.2,
            capsize=3,
            alpha=0.95,
        )
        points.append((x, y, names[team], colour))
    # The paper's comparison: an arrow from the expected-value team to the regret team.
    means = {
        (str(r["team"]), str(r["scenario"])): (
            float(r["metrics"]["human_services"]["mean"]),
            float(r["metrics"]["objects_found_pct"]["mean"]),
        )
        for r in rows
    }
    shifted = False
    for scenario in scenarios:
        if ("ev", scenario) in means and ("regret", scenario) in means:
            ax.annotate(
                "",
                xy=means["regret", scenario],
                xytext=means["ev", scenario],
                arrowprops={
                    "arrowstyle": "->",
                    "color": "#444444",
                    "lw": 1.0,
                    "ls": "--",
                    "shrinkA": 7,
                    "shrinkB": 7,
                },
                zorder=0,
            )
            shifted = True
    ax.set_xlabel("human services per episode (mean, 95% CI)")
    ax.set_ylabel("objects found (% of K; mean, 95% CI)")
    seeds = sorted({int(r.get("n_seeds", 0)) for r in rows})
    seed_txt = ", ".join(str(s) for s in seeds if s) or "?"
    ax.set_title(f"Objects found vs. human effort  (n seeds = {seed_txt})")
    ax.grid(True, alpha=0.3)
    ax.margins(0.12)
    team_handles = [
        Patch(facecolor=team_colour(t, teams), edgecolor="black", label=names[t]) for t in teams
    ]
    scen_handles = [
        Line2D(
            [],
            [],
            marker=scenario_marker(s, scenarios),
            ls="",
            color="#555555",
            mec="black",
            ms=8,
            label=s,
        )
        for s in scenarios
    ]
    if crowded:  # beside the axes, in columns of at most 30 teams
        columns = math.ceil(len(teams) / 30)
        fig.set_size_inches(8.0 + 2.6 * columns, 5.6)
        fig.legend(
            handles=team_handles, title="team", loc="outside right upper", fontsize=6, ncols=columns
        )
    else:
        first = ax.legend(handles=team_handles, title="team", loc="upper left", fontsize=8)
        ax.add_artist(first)
    if shifted:
        scen_handles.append(
            Line2D([], [], color="#444444", lw=1.0, ls="--", label="ev -> regret (same worlds)")
        )
    ax.legend(handles=scen_handles, title="scenario", loc="lower right", fontsize=8)
    # Objects found is a percentage: keep the axis inside [0, 100] (plus room for markers).
    low, high = ax.get_ylim()
    ax.set_ylim(max(low, -4.0), min(high, 104.0))
    ax.set_xlim(left=max(ax.get_xlim()[0], -0.04 * ax.get_xlim()[1]))
    if not crowded:
        _place_labels(fig, ax, points)
    return save_figure(fig, path)


#: Offsets (points) tried for a point's label, nearest first: right, left, above, below...
_LABEL_OFFSETS = tuple(
    (r * math.cos(a), r * math.sin(a))
    for r in (14.0, 26.0, 40.0, 56.0)
    for a in np.deg2rad((20, 160, 90, 270, -20, 200, 55, 125, 235, 305, 0, 180))
)


def _place_labels(fig: Figure, ax: Axes, points: Sequence[tuple[float, float, str, str]]) -> None:
    """Label each point with its team where the label covers no point, bar or other label.

    The figure is laid out first (drawn without rendering) and its layout then frozen, so
    the pixel positions used here are the saved ones. Each label tries offsets around its
    point, nearest first, and takes the first whose box overlaps no marker, error bar,
    legend or placed label (else the least-overlapping one); a thin leader line joins a
    label set apart to its point. One annotation per point is moved through the offsets
    (the box of each offset measured as a new annotation's would be), and the overlaps with
    the obstacles are counted at once over their extents.
    """
    canvas = FigureCanvasAgg(fig)
    fig.draw_without_rendering()  # runs the constrained layout
    fig.set_layout_engine("none")  # freeze it: the boxes below stay valid when saved
    renderer = canvas.get_renderer()
    obstacles = []
    for line in ax.lines:  # markers and error bar caps
        obstacles.append(line.get_window_extent(renderer).expanded(1.15, 1.15))
    for coll in ax.collections:  # error bars
        for path in coll.get_paths():
            box = path.transformed(coll.get_transform()).get_extents()
            obstacles.append(box.expanded(1.0, 1.0).padded(2.0))
    for legend in [*ax.get_children()]:
        if type(legend).__name__ == "Legend":
            obstacles.append(legend.get_window_extent(renderer))
    blocked = _Extents([o.extents for o in obstacles])
    frame = ax.get_window_extent(renderer)
    scale = fig.dpi / 72.0
    for x, y, team, colour in points:
        px, py = ax.transData.transform((x, y))
        text = ax.annotate(
            team,
            (x, y),
            xytext=_LABEL_OFFSETS[0],
            textcoords="offset points",
            fontsize=8,
            color=colour,
            fontweight="bold",
            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85},
            arrowprops={"arrowstyle": "-", "color": colour, "lw": 0.8, "shrinkA": 0, "shrinkB": 5},
            zorder=6,
        )
        best: tuple[float, tuple[float, float], Any] | None = None
        for dx, dy in _LABEL_OFFSETS:
            _set_offset(text, dx, dy)
            text.update_positions(renderer)  # the text placed at its offset from the point
            box = Text.get_window_extent(text, renderer).padded(2.0)  # without its leader
            hits = blocked.overlapping(box.extents)
            inside = frame.contains(box.x0, box.y0) and frame.contains(box.x1, box.y1)
            cost = hits + (0 if inside else 10) + math.hypot(dx, dy) * scale / 1000.0
            if best is None or cost < best[0]:
                best = (cost, (dx, dy), box)
            if hits == 0 and inside:
                break
        assert best is not None
        _set_offset(text, *best[1])
        if math.hypot(*(np.asarray(best[2].p0) - (px, py))) < 18 * scale:
            text.arrow_patch.set_visible(False)  # right beside its point: no leader line
        blocked.add(best[2].extents)


def _set_offset(text: Text, dx: float, dy: float) -> None:
    """Put a label ``(dx, dy)`` points from its point, aligned away from it."""
    text.set_position((dx, dy))
    text.set_horizontalalignment("left" if dx > 1 else "right" if dx < -1 else "center")
    text.set_verticalalignment("bottom" if dy > 1 else "top" if dy < -1 else "center")


class _Extents:
    """Boxes ``(x0, y0, x1, y1)`` in pixels, for counting those a box overlaps.

    ``overlapping`` counts as :meth:`matplotlib.transforms.BboxBase.overlaps` decides, box
    by box (edges touching count), over all the boxes at once.
    """

    def __init__(self, extents: Sequence[Sequence[float]]) -> None:
        e = np.asarray(extents, dtype=np.float64).reshape(-1, 4)
        self.low = np.minimum(e[:, :2], e[:, 2:])
        self.high = np.maximum(e[:, :2], e[:, 2:])

    def add(self, extents: Sequence[float]) -> None:
        """Add one box."""
        e = np.asarray(extents, dtype=np.float64).reshape(1, 4)
        self.low = np.concatenate([self.low, np.minimum(e[:, :2], e[:, 2:])])
        self.high = np.concatenate([self.high, np.maximum(e[:, :2], e[:, 2:])])

    def overlapping(self, extents: Sequence[float]) -> int:
        """How many of the boxes the box ``extents`` overlaps."""
        x0, y0, x1, y1 = (float(v) for v in extents)
        x0, x1 = min(x0, x1), max(x0, x1)
        y0, y1 = min(y0, y1), max(y0, y1)
        low, high = self.low, self.high
        hit = (x0 <= high[:, 0]) & (low[:, 0] <= x1) & (y0 <= high[:, 1]) & (low[:, 1] <= y1)
        return int(np.count_nonzero(hit))
