"""The queue timeline: the station's ordered line over an episode, like the paper's figure."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import Colormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from regret_search_env._validation import check_int
from regret_search_env.figures.common import PathLike, save_figure, team_colour


def _robot_colours(n_robots: int) -> Colormap:
    """A qualitative colour map with a distinct colour for each of ``n_robots`` robots."""
    from matplotlib import colormaps

    return colormaps["tab10" if n_robots <= 10 else "tab20"]


def _robot_colour(cmap: Colormap, robot: int, n_robots: int) -> Any:
    """The colour of ``robot``: the same in every panel and step."""
    size = 10 if n_robots <= 10 else 20
    return cmap((robot % size) / size + 0.5 / size)


def _marker_size(p: float) -> float:
    """Marker area (points^2) growing with ``p_r``: a confident robot is a big marker."""
    return 70.0 + 230.0 * float(np.clip(p, 0.0, 1.0))


#: The y of the row that collects the requests the station rejected (below length 0).
_REJECTED_ROW = -1


def _window_steps(
    timeline: Mapping[str, Any], start: int, max_steps: int
) -> list[Mapping[str, Any]]:
    """The recorded steps ``start .. start + max_steps - 1`` of a timeline."""
    stop = start + max_steps
    return [s for s in timeline["steps"] if start <= int(s["step"]) < stop]


def _draw_timeline(
    ax: Axes, steps: Sequence[Mapping[str, Any]], n_robots: int, k: int, cmap: Colormap
) -> int:
    """Draw one team's line over the window ``steps`` on ``ax``; return the top position.

    Markers of one kind go into one ``scatter`` call (a collection each), which keeps a
    panel of hundreds of markers quick to draw. A robot placed behind a newcomer gets a
    thick red edge; nothing else is drawn per step (no vertical line, no arrow), so a busy
    window stays readable.
    """
    from matplotlib.collections import LineCollection

    top = k
    # Line length after ordering, as a step line: it traces the top of the line.
    if steps:
        xs = [s["step"] for s in steps]
        lengths = [len(s["line"]) for s in steps]
        top = max(top, *lengths)
        ax.step(xs, lengths, where="mid", color="black", lw=1.0, alpha=0.55, zorder=1)
    segments: list[list[tuple[int, int]]] = []
    seg_colours: list[Any] = []
    # kind -> x, y, size, face colour, edge colour, edge width
    kinds: dict[str, tuple[list[Any], ...]] = {m: ([], [], [], [], [], []) for m in "os"}
    rej_x: list[float] = []
    rej_y: list[float] = []
    rej_c: list[Any] = []
    prev: dict[int, tuple[int, int]] = {}
    for s in steps:
        t = int(s["step"])
        fresh = set(s["requests"])
        overtaken = set(s["overtaken"])
        now = {}
        for i, (r, p) in enumerate(zip(s["line"], s["line_p"], strict=True)):
            r, pos = int(r), i + 1
            colour = _robot_colour(cmap, r, n_robots)
            now[r] = (t, pos)
            # A thin line joins a robot's positions on consecutive steps.
            if r in prev and prev[r][0] == t - 1:
                segments.append([prev[r], (t, pos)])
                seg_colours.append(colour)
            xs_, ys_, ss_, fc_, ec_, lw_ = kinds["o" if r in fresh else "s"]
            xs_.append(t)
            ys_.append(pos)
            ss_.append(_marker_size(p))
            fc_.append(colour)
            ec_.append("#d00000" if r in overtaken else "black")
            lw_.append(2.4 if r in overtaken else 0.6)
            if n_robots <= 20:
                ax.text(
                    t,
                    pos,
                    str(r),
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="white",
                    fontweight="bold",
                    zorder=4,
                )
        prev = now
        rejected = list(s["rejections"])
        for j, r in enumerate(rejected):  # several per step: spread them over the row
            rej_x.append(t)
            rej_y.append(
                _REJECTED_ROW + (0.6 * j / (len(rejected) - 1) - 0.3 if len(rejected) > 1 else 0)
            )
            rej_c.append(_robot_colour(cmap, int(r), n_robots))
    if segments:
        ax.add_collection(LineCollection(segments, colors=seg_colours, lw=1.6, alpha=0.8, zorder=2))
    for marker, (xs_, ys_, ss_, fc_, ec_, lw_) in kinds.items():
        if xs_:
            ax.scatter(
                xs_, ys_, s=ss_, c=fc_, marker=marker, edgecolors=ec_, linewidths=lw_, zorder=3
            )
    if rej_x:
        ax.scatter(rej_x, rej_y, s=30, c=rej_c, marker="x", linewidths=1.5, zorder=3)
    # Positions the human serves this step (1..k), and the rejected row's separator.
    ax.axhspan(0.5, k + 0.5, color="#2ca02c", alpha=0.08, zorder=0)
    ax.axhline(_REJECTED_ROW + 0.5, color="#999999", lw=0.8, zorder=0)
    return top


def _rolling_mean(values: Sequence[float], width: int) -> np.ndarray:
    """Trailing mean over up to ``width`` values (shorter at the start): no lag at the end."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return x
    cum = np.concatenate([[0.0], np.cumsum(x)])
    idx = np.arange(1, x.size + 1)
    lo = np.maximum(idx - width, 0)
    return (cum[idx] - cum[lo]) / (idx - lo)


def _draw_overview(
    ax: Axes,
    timelines: Mapping[str, Mapping[str, Any]],
    start: int,
    stop: int,
    smooth: int,
) -> None:
    """Whole episodes: each team's line length (a ``smooth``-step mean), the window shaded."""
    names = list(timelines)
    for name in names:
        steps = timelines[name]["steps"]
        if not steps:
            continue
        xs = np.array([int(s["step"]) for s in steps])
        lengths = [len(s["line"]) for s in steps]
        ax.plot(
            xs,
            _rolling_mean(lengths, smooth),
            color=team_colour(name, names),
            lw=1.8,
            label=f"{name} team",
        )
    ax.axvspan(start - 0.5, stop + 0.5, color="#ffd400", alpha=0.3, lw=0, zorder=0)
    ax.set_ylim(bottom=0.0)
    ax.set_ylabel(f"line length\n({smooth}-step mean)")
    ax.set_xlabel("step (whole episode; shaded: the window drawn below)")
    ax.grid(True, alpha=0.3)
    if ax.lines:  # no recorded step at all: nothing to label
        ax.legend(loc="upper right", fontsize=8, ncols=len(names))


def plot_queue_timeline(
    timelines: dict[str, dict[str, Any]],
    path: PathLike,
    max_steps: int = 30,
    start: int = 1,
    smooth: int = 10,
) -> Path:
    """The station's line over time: whole episodes on top, one panel per team below.

    The top panel gives each team's line length over its whole episode (a trailing
    ``smooth``-step mean) and shades the window of ``max_steps`` steps from ``start``
    that the panels below draw in detail (a window keeps them readable: a whole episode
    of a busy regret team is hundreds of markers).

    In a team's panel x is the step, y the position in the line after the station's
    ordering (1 at the bottom; the human serves the shaded positions ``1..k``; the lowest
    row collects the requests the station rejected). Every waiting robot is a marker in
    its own colour (the same in every step and panel) with its id written on it, and its
    area grows with its ``p_r``; circles are requests made this step, squares robots that
    were already waiting, and a thin line joins a robot's positions on consecutive steps.
    A robot placed behind a newcomer (``overtaken``: the line is dynamic, docs/model.md sections
    5-6) has a thick red edge. The black step line is the line's length.

    Args:
        timelines: Team name -> :func:`.record_queue_timeline` dict (same scenario and seed,
            so the panels compare paired episodes).
        path: Where to write the PNG.
        max_steps: Steps in the detailed window (at least 1).
        start: First step of the window (at least 1).
        smooth: Steps averaged in the overview's line length (at least 1).

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    if not timelines:
        raise ValueError("plot_queue_timeline needs at least one timeline")
    max_steps = check_int("max_steps", max_steps, low=1)
    start = check_int("start", start, low=1)
    smooth = check_int("smooth", smooth, low=1)
    names = list(timelines)
    stop = start + max_steps - 1
    n_robots = max(int(t["n_robots"]) for t in timelines.values())
    cmap = _robot_colours(n_robots)
    fig = Figure(figsize=(12.0, 3.0 * len(names) + 2.4), layout="constrained")
    axes = fig.subplots(
        len(names) + 1,
        1,
        squeeze=False,
        height_ratios=[0.55] + [1.0] * len(names),
    )[:, 0]
    _draw_overview(axes[0], timelines, start, stop, smooth)
    panels = axes[1:]
    tops = []
    for ax, name in zip(panels, names, strict=True):
        tl = timelines[name]
        window = _window_steps(tl, start, max_steps)
        tops.append(_draw_timeline(ax, window, int(tl["n_robots"]), int(tl["service_rate"]), cmap))
        m = tl["metrics"]
        n_over = sum(1 for s in tl["steps"] if s["overtaken"])
        w_over = sum(1 for s in window if s["overtaken"])
        shown = (
            f"steps {window[0]['step']}-{window[-1]['step']} of {int(tl['n_steps'])}"
            if window
            else f"no step in {start}-{stop} (the episode has {int(tl['n_steps'])})"
        )
        ax.set_title(
            f"{name} team  ({tl['scenario']}, seed {tl['seed']}; {shown}; {w_over} steps "
            f"with an overtaking here)\nwhole episode: avg line "
            f"{m['avg_queue_length']:.2f}, {m['human_services']:.0f} services, "
            f"{m['rejections']:.0f} rejections, {n_over} steps with an overtaking, "
            f"{m['objects_found_pct']:.0f}% objects found",
            fontsize=9,
            loc="left",
        )
        ax.set_ylabel("position in line")
        ax.grid(True, axis="x", alpha=0.25)
        ax.set_xlim(start - 0.7, stop + 0.7)
    top = max(tops)
    for ax in panels:
        ax.set_ylim(_REJECTED_ROW - 0.5, top + 0.7)
        ax.set_yticks([_REJECTED_ROW, *range(1, top + 1)])
        ax.set_yticklabels(["rejected", *(str(i) for i in range(1, top + 1))])
    for ax in panels[:-1]:
        ax.sharex(panels[-1])
        ax.tick_params(labelbottom=False)
    panels[-1].set_xlabel("step")
    legend = [
        Line2D([], [], marker="o", ls="", mfc="#bbbbbb", mec="black", ms=9, label="new request"),
        Line2D([], [], marker="s", ls="", mfc="#bbbbbb", mec="black", ms=9, label="was waiting"),
        Line2D(
            [],
            [],
            marker="s",
            ls="",
            mfc="#bbbbbb",
            mec="#d00000",
            mew=2.4,
            ms=9,
            label="overtaken by a newcomer",
        ),
        Line2D([], [], marker="x", ls="", color="#555555", ms=7, mew=1.5, label="rejected"),
        Line2D([], [], color="black", alpha=0.55, label="line length"),
        Patch(color="#2ca02c", alpha=0.25, label="served this step (1..k)"),
    ]
    legend += [
        Line2D(
            [],
            [],
            marker="o",
            ls="",
            mfc="#bbbbbb",
            mec="black",
            label=f"p_r = {p:g}",
            ms=float(np.sqrt(_marker_size(p))),
        )
        for p in (0.1, 0.5, 0.9)
    ]
    robots = [
        Patch(color=_robot_colour(cmap, r, n_robots), label=f"robot {r}") for r in range(n_robots)
    ]
    fig.legend(
        handles=legend, loc="outside right upper", fontsize=8, title="markers", frameon=False
    )
    if n_robots <= 20:
        fig.legend(
            handles=robots, loc="outside right lower", fontsize=8, title="robot", frameon=False
        )
    fig.suptitle(
        f"The station's line after ordering: whole episodes, then steps {start}-{stop} "
        "(marker area ~ p_r)",
        fontsize=11,
    )
    return save_figure(fig, path)
