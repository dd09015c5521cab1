"""Figures of the reproduction: the Pareto front, the station's line, a planned path, a GIF.

The module has two halves, so that expensive episodes are run once and figures can be
redrawn (or restyled) from saved results:

* **Recorders** run one episode and keep only what a figure needs, as plain
  JSON-serialisable dicts and lists (``json.dump`` works on them unchanged):
  :func:`record_queue_timeline` (the station's ordered line at every step, SPEC sections
  5-6) and :func:`record_path` (a snapshot of one robot's planning problem, SPEC section 7).
* **Figures** take such dicts (or the benchmark's summary rows) and write a PNG:
  :func:`plot_pareto` (objects found against human services, SPEC section 9),
  :func:`plot_queue_timeline` (the line's evolution, like the waiting-line figure of the
  paper), :func:`plot_path` (expected local cost, visited cells, the path so far and
  the plan to the horizon's end, like the paper's path-planning figure) and
  :func:`plot_fatigue_trend` (request rate, line length and risk attitude over one
  episode with a tiring human, from
  :func:`regret_search_env.experiments.fatigue.summarise_fatigue`).

:func:`record_gif` renders a whole episode (``render_mode="rgb_array"``) to an animated
GIF. Everything draws on matplotlib's Agg canvas through :class:`~matplotlib.figure.Figure`
objects, never ``pyplot``: no display is needed and no global figure state is touched, so
the functions are safe in tests, scripts and worker processes.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import Colormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from matplotlib.text import Text

from regret_search_env._validation import check_int, check_real, fail
from regret_search_env.agents.teams import make_team

PathLike = str | os.PathLike[str]

#: Fixed colours of the named teams, so every figure uses the same one for a team.
TEAM_COLOURS: dict[str, str] = {
    "regret": "#d62728",
    "ev": "#1f77b4",
    "always": "#2ca02c",
    "never": "#9467bd",
    "random": "#7f7f7f",
    "ppo": "#ff7f0e",
}
#: Fixed markers of the named scenarios (others cycle through ``_EXTRA_MARKERS``).
SCENARIO_MARKERS: dict[str, str] = {
    "high_accuracy_low_cost": "o",
    "low_accuracy_high_cost": "s",
    "path_planning": "^",
}
_EXTRA_MARKERS = ("D", "v", "P", "X", "<", ">", "h")
_EXTRA_COLOURS = ("#8c564b", "#e377c2", "#bcbd22", "#17becf", "#393b79", "#637939")


# ------------------------------------------------------------------------------------------
# Recorders
# ------------------------------------------------------------------------------------------
def _ints(values: Sequence[Any]) -> list[int]:
    """Plain ``int`` list (numpy integers are not JSON-serialisable)."""
    return [int(v) for v in values]


def _metrics(env: Any) -> dict[str, float]:
    """The episode's metrics as plain floats."""
    return {k: float(v) for k, v in env.metrics().items()}


def record_queue_timeline(
    scenario: str,
    team: str,
    seed: int,
    max_steps: int | None = None,
    **make_team_kwargs: Any,
) -> dict[str, Any]:
    """Run one episode and keep the station's line at every step (SPEC sections 5-6).

    The line is recorded *after* the station's ordering (``StepEvents.line``), i.e. what the
    human faces when serving; that is where a newcomer placed ahead of an earlier waiter
    shows, which is the dynamic behaviour :func:`plot_queue_timeline` draws.

    Args:
        scenario: A scenario name (SPEC section 8).
        team: A team name of :func:`~regret_search_env.agents.teams.make_team`.
        seed: The world's seed (``env.reset(seed)``), also the seed of a stochastic agent.
        max_steps: Stop after this many steps (``None``: play the episode to its end,
            i.e. to termination or the scenario's own truncation). Stopping here is the
            same as truncating the episode there: the recorded steps are identical.
        **make_team_kwargs: Forwarded to ``make_team`` (``ordering``, ``regret_preset`` or
            any :class:`~regret_search_env.env.config.ScenarioConfig` field).

    Returns:
        ``{"scenario", "team", "seed", "n_robots", "service_rate", "max_steps", "n_steps",
        "steps", "metrics"}`` where ``steps`` holds one dict per step run, in order:
        ``{"step", "line", "line_p", "requests", "accepted", "services", "rejections",
        "overtaken", "admissions"}`` (robot ids; ``line_p[i]`` is the ``p_r`` of
        ``line[i]``; ``admissions`` are ``[robot, position]`` pairs), and ``metrics`` are
        the episode's metrics when recording stopped. ``n_steps == len(steps)``.
    """
    env, agent = make_team(team, scenario, seed=seed, **make_team_kwargs)
    observations, _ = env.reset(seed=seed)
    agent.reset(seed)
    while env.agents and (max_steps is None or env.step_count < max_steps):
        observations, *_ = env.step(agent.act(observations))
    steps = [
        {
            "step": int(ev.step),
            "line": _ints(ev.line),
            "line_p": [float(p) for p in ev.line_p],
            "requests": _ints(ev.requests),
            "accepted": _ints(ev.accepted),
            "services": _ints(ev.services),
            "rejections": _ints(ev.rejections),
            "overtaken": _ints(ev.overtaken),
            "admissions": [[int(r), int(pos)] for r, pos in ev.admissions],
        }
        for ev in env.history
    ]
    cfg = env.config
    return {
        "scenario": scenario,
        "team": team,
        "seed": int(seed),
        "n_robots": int(cfg.n_robots),
        "service_rate": int(cfg.service_rate),
        "max_steps": int(cfg.max_steps),
        "n_steps": len(steps),
        "steps": steps,
        "metrics": _metrics(env),
    }


def record_path(
    scenario: str = "path_planning",
    team: str = "regret",
    seed: int = 0,
    at_step: int | None = None,
    **kw: Any,
) -> dict[str, Any]:
    """Run an episode to ``at_step`` and snapshot robot 0's planning problem (SPEC section 7).

    Args:
        scenario: A scenario name (default ``"path_planning"``: one robot on 20 x 20 cells).
        team: A team name of :func:`~regret_search_env.agents.teams.make_team`.
        seed: The world's seed.
        at_step: Steps to run before the snapshot; ``None`` means a third of the cells of
            robot 0's region (a path long enough to show, with much left to plan). The
            snapshot is taken earlier if the episode ends first.
        **kw: Forwarded to ``make_team`` (any ScenarioConfig field, ``ordering``, ...).

    Returns:
        ``{"scenario", "team", "seed", "robot", "step", "region_shape", "horizon",
        "kappa", "c_wrong", "expected_cost", "finalised", "objects", "visited_path",
        "current", "planned_path", "metrics"}``. Maps are ``H x W`` nested lists
        (``expected_cost`` floats ``(1 - pbar) c_w``, ``finalised`` and ``objects``
        bools); paths are lists of ``[row, col]``: ``visited_path`` from the start cell to
        ``current`` (included), ``planned_path`` the plan from ``current`` (excluded) to
        the horizon's end.
    """
    env, agent = make_team(team, scenario, seed=seed, **kw)
    cfg = env.config
    target = cfg.cells_per_region // 3 if at_step is None else int(at_step)
    observations, _ = env.reset(seed=seed)
    agent.reset(seed)
    while env.agents and env.step_count < target:
        observations, *_ = env.step(agent.act(observations))
    world = env.world
    assert world is not None  # reset() drew it
    return {
        "scenario": scenario,
        "team": team,
        "seed": int(seed),
        "robot": 0,
        "step": int(env.step_count),
        "region_shape": [int(v) for v in cfg.region_shape],
        "horizon": int(cfg.horizon),
        "kappa": float(cfg.kappa),
        "c_wrong": float(cfg.c_wrong),
        "expected_cost": env.expected_cost_map(0).tolist(),
        "finalised": env.finalised_map(0).tolist(),
        "objects": np.asarray(world.objects[0], dtype=bool).tolist(),
        "visited_path": [[int(r), int(c)] for r, c in env.robot_path(0)],
        "current": [int(v) for v in env.robot_cell(0)],
        "planned_path": [[int(r), int(c)] for r, c in env.planned_path(0)],
        "metrics": _metrics(env),
    }


# ------------------------------------------------------------------------------------------
# Figures
# ------------------------------------------------------------------------------------------
def _save(fig: Figure, path: PathLike, dpi: int = 120) -> Path:
    """Write ``fig`` as a PNG at ``path`` (creating its folder) and return the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)  # attach an Agg canvas: no display, no pyplot state
    fig.savefig(out, dpi=dpi, format="png")
    return out


def _team_colour(team: str, order: Sequence[str]) -> str:
    """The fixed colour of a named team, else one from a spare palette by first appearance."""
    if team in TEAM_COLOURS:
        return TEAM_COLOURS[team]
    unknown = [t for t in order if t not in TEAM_COLOURS]
    return _EXTRA_COLOURS[unknown.index(team) % len(_EXTRA_COLOURS)]


def _scenario_marker(scenario: str, order: Sequence[str]) -> str:
    """The fixed marker of a named scenario, else a spare one by first appearance."""
    if scenario in SCENARIO_MARKERS:
        return SCENARIO_MARKERS[scenario]
    unknown = [s for s in order if s not in SCENARIO_MARKERS]
    return _EXTRA_MARKERS[unknown.index(scenario) % len(_EXTRA_MARKERS)]


def _errors(stat: Mapping[str, Any]) -> tuple[float, float, float]:
    """``(mean, minus, plus)`` of a ``{"mean", "ci95": [lo, hi]}`` summary; no CI: zeros."""
    mean = float(stat["mean"])
    ci = stat.get("ci95")
    if ci is None:
        return mean, 0.0, 0.0
    lo, hi = float(ci[0]), float(ci[1])
    return mean, max(mean - lo, 0.0), max(hi - mean, 0.0)


def plot_pareto(rows: list[dict[str, Any]], path: PathLike) -> Path:
    """Objects found against human services, one point per (team, scenario), with 95% CIs.

    The paper's trade-off (SPEC section 9) in one picture: asking the human more finds more
    objects at the price of the human's time. A risk-averse regret team sits up and to the
    right of the expected-value team in ``high_accuracy_low_cost`` and down and to the left
    in ``low_accuracy_high_cost``. Colour encodes the team, the marker the scenario; each
    point is labelled with its team and carries 95% interval error bars on both axes.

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
    scenarios = list(dict.fromkeys(str(r["scenario"]) for r in rows))
    fig = Figure(figsize=(8.0, 5.6), layout="constrained")
    ax = fig.add_subplot()
    points: list[tuple[float, float, str, str]] = []
    for row in rows:
        team, scenario = str(row["team"]), str(row["scenario"])
        x, xm, xp = _errors(row["metrics"]["human_services"])
        y, ym, yp = _errors(row["metrics"]["objects_found_pct"])
        colour = _team_colour(team, teams)
        ax.errorbar(
            x,
            y,
            xerr=[[xm], [xp]],
            yerr=[[ym], [yp]],
            fmt=_scenario_marker(scenario, scenarios),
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
        points.append((x, y, team, colour))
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
        Patch(facecolor=_team_colour(t, teams), edgecolor="black", label=t) for t in teams
    ]
    scen_handles = [
        Line2D(
            [],
            [],
            marker=_scenario_marker(s, scenarios),
            ls="",
            color="#555555",
            mec="black",
            ms=8,
            label=s,
        )
        for s in scenarios
    ]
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
    _place_labels(fig, ax, points)
    return _save(fig, path)


#: Offsets (points) tried for a point's label, nearest first: right, left, above, below...
_LABEL_OFFSETS = tuple(
    (r * math.cos(a), r * math.sin(a))
    for r in (14.0, 26.0, 40.0, 56.0)
    for a in np.deg2rad((20, 160, 90, 270, -20, 200, 55, 125, 235, 305, 0, 180))
)


def _place_labels(fig: Figure, ax: Axes, points: Sequence[tuple[float, float, str, str]]) -> None:
    """Label each point with its team where the label covers no point, bar or other label.

    The figure is laid out first and its layout then frozen, so the pixel positions used
    here are the saved ones. Each label tries offsets around its point, nearest first, and
    takes the first whose box overlaps no marker, error bar, legend or placed label (else
    the least-overlapping one); a thin leader line joins a label set apart to its point.
    """
    canvas = FigureCanvasAgg(fig)
    canvas.draw()  # runs the constrained layout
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
    frame = ax.get_window_extent(renderer)
    scale = fig.dpi / 72.0
    for x, y, team, colour in points:
        px, py = ax.transData.transform((x, y))
        best = None
        for dx, dy in _LABEL_OFFSETS:
            text = ax.annotate(
                team,
                (x, y),
                xytext=(dx, dy),
                textcoords="offset points",
                ha="left" if dx > 1 else "right" if dx < -1 else "center",
                va="bottom" if dy > 1 else "top" if dy < -1 else "center",
                fontsize=8,
                color=colour,
                fontweight="bold",
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85},
                arrowprops={
                    "arrowstyle": "-",
                    "color": colour,
                    "lw": 0.8,
                    "shrinkA": 0,
                    "shrinkB": 5,
                },
                zorder=6,
            )
            box = Text.get_window_extent(text, renderer).padded(2.0)  # without its leader
            hits = sum(box.overlaps(o) for o in obstacles)
            inside = frame.contains(box.x0, box.y0) and frame.contains(box.x1, box.y1)
            cost = hits + (0 if inside else 10) + math.hypot(dx, dy) * scale / 1000.0
            if best is None or cost < best[0]:
                if best is not None:
                    best[1].remove()
                best = (cost, text, box)
            else:
                text.remove()
            if hits == 0 and inside:
                break
        assert best is not None
        if math.hypot(*(np.asarray(best[2].p0) - (px, py))) < 18 * scale:
            best[1].arrow_patch.set_visible(False)  # right beside its point: no leader line
        obstacles.append(best[2])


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
            color=_team_colour(name, names),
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
    A robot placed behind a newcomer (``overtaken``: the line is dynamic, SPEC sections
    5-6) has a thick red edge. The black step line is the line's length.

    Args:
        timelines: Team name -> :func:`record_queue_timeline` dict (same scenario and seed,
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
    return _save(fig, path)


def _seeds_through(bins: Sequence[Mapping[str, Any]], width: int) -> list[int]:
    """Seeds that run through each bin: those still running in the next bin (0 for the last).

    A bin's ``seeds`` also counts episodes that end inside it, whose last steps (the line
    draining as robots finish) would pull the bin's mean; a bin is drawn on the seeds that
    run through it.
    """
    out = []
    for i, b in enumerate(bins):
        nxt = bins[i + 1] if i + 1 < len(bins) else None
        out.append(int(nxt["seeds"]) if nxt and nxt["start"] == b["start"] + width else 0)
    return out


def _bin_threshold(most: int, min_seeds: int, min_share: float) -> int:
    """Seeds a bin needs to be drawn: ``min_seeds`` (at most all seeds), or the share."""
    return max(min(min_seeds, most), math.ceil(min_share * most), 1)


def plot_fatigue_trend(
    trend: Mapping[str, Any],
    path: PathLike,
    scenario: str = "fatigue",
    min_share: float = 0.75,
    min_seeds: int = 10,
) -> Path:
    """A tiring human within one episode: fatigue, requests, line and risk attitude over time.

    Panels over the step (bins of ``trend["bin_steps"]`` steps), each team's mean over the
    seeds still running in a bin with its 95% interval shaded: (1) the fatigue that prices
    the step; (2) the share of deciding robots that ask the human (the request rate); (3)
    the line's length after ordering; (4) the paired difference regret minus expected value
    of (2) and (3), seed by seed, over the seeds where both still run; (5) for the
    ``regret`` team, the share of its decisions that depart from expected value at the same
    ``p`` and ``c_H``: asking where expected value would not (risk-averse) and not asking
    where it would (risk-seeking); (6) the number of seeds n still running in each bin. A
    regret team turning risk-seeking shows as a difference in (4) crossing from above zero
    to below it, or as (5)'s curves crossing.

    Only bins through which enough seeds run are drawn (late bins hold the few longest
    episodes, whose means and intervals are noise, and a bin where many episodes end
    holds their draining last steps): at least ``min_seeds`` seeds (all of them when fewer
    were run) and at least ``min_share`` of the seeds must still run in the next bin
    (:func:`_seeds_through`). Panel (6) shows n per bin and that threshold. Intervals are
    clipped to the measure's possible range (shares and fatigue in [0, 1], line lengths
    >= 0); the statistics themselves are the trend's.

    Args:
        trend: One scenario of :func:`regret_search_env.experiments.fatigue.summarise_fatigue`.
        path: Where to write the PNG.
        scenario: Shown in the title.
        min_share: Share of the seeds (of the bin with the most) a bin needs, in [0, 1].
        min_seeds: Seeds a bin needs (capped at the seeds run), at least 1.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    teams = trend["teams"]
    if not teams:
        raise ValueError("plot_fatigue_trend needs at least one team")
    min_share = check_real("min_share", min_share, low=0.0, high=1.0)
    min_seeds = check_int("min_seeds", min_seeds, low=1)
    order = list(teams)
    width = int(trend["bin_steps"])
    fig = Figure(figsize=(10.0, 14.0), layout="constrained")
    axes = fig.subplots(6, 1, sharex=True, height_ratios=[1, 1, 1, 1, 1, 0.6])
    # measure -> the range its values can take (intervals are clipped to it)
    limits = {
        "fatigue": (0.0, 1.0),
        "request_share": (0.0, 1.0),
        "line": (0.0, math.inf),
        "averse_share": (0.0, 1.0),
        "seeking_share": (0.0, 1.0),
    }
    panels = (
        ("fatigue", "fatigue f"),
        ("request_share", "share of decisions\nasking the human"),
        ("line", "line length\nafter ordering"),
    )
    most = max((b["seeds"] for t in teams.values() for b in t["bins"]), default=0)
    need = _bin_threshold(most, min_seeds, min_share)

    def series(
        team: str, measure: str, bins: Sequence[Mapping[str, Any]] | None = None, paired=False
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        bins = teams[team]["bins"] if bins is None else bins
        through = _seeds_through(bins, width)
        keep = [
            b
            for b, n in zip(bins, through, strict=True)
            if n >= need and b.get(measure) is not None
        ]
        x = np.array([b["start"] + (width - 1) / 2 for b in keep])
        mean = np.array([b[measure]["mean"] for b in keep], dtype=float)
        lo = np.array([b[measure]["ci95"][0] for b in keep], dtype=float)
        hi = np.array([b[measure]["ci95"][1] for b in keep], dtype=float)
        if not paired:  # a difference may be negative; a level may not leave its range
            low, high = limits.get(measure, (-math.inf, math.inf))
            lo, hi = np.clip(lo, low, high), np.clip(hi, low, high)
        return x, mean, lo, hi

    for ax, (measure, label) in zip(axes[:3], panels, strict=True):
        for team in order:
            x, mean, lo, hi = series(team, measure)
            colour = _team_colour(team, order)
            ax.plot(x, mean, color=colour, lw=2, label=f"{team} team")
            ax.fill_between(x, lo, hi, color=colour, alpha=0.2, lw=0)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="lower right", fontsize=9)
    axes[0].set_ylim(0.0, 1.0)
    axes[1].set_ylim(-0.02, 1.02)
    axes[2].set_ylim(bottom=0.0)
    ax = axes[3]
    paired = trend.get("regret_minus_ev_bins") or []
    if paired:
        for measure, colour, label in (
            ("request_share", "#8c564b", "share asking the human"),
            ("line", "#17becf", "line length"),
        ):
            x, mean, lo, hi = series("regret", measure, paired, paired=True)
            ax.plot(x, mean, color=colour, lw=2, label=label)
            ax.fill_between(x, lo, hi, color=colour, alpha=0.2, lw=0)
        ax.axhline(0.0, color="black", lw=0.8)
        ax.legend(loc="upper right", fontsize=9)
    else:
        ax.text(0.5, 0.5, "needs a regret and an ev team", ha="center", transform=ax.transAxes)
    ax.set_ylabel("regret minus ev\n(paired by seed)")
    ax.grid(True, alpha=0.3)
    ax = axes[4]
    if "regret" in teams:
        for measure, colour, label in (
            ("averse_share", "#9467bd", "asks where EV would not (risk-averse)"),
            ("seeking_share", "#ff7f0e", "does not ask where EV would (risk-seeking)"),
        ):
            x, mean, lo, hi = series("regret", measure)
            ax.plot(x, mean, color=colour, lw=2, label=label)
            ax.fill_between(x, lo, hi, color=colour, alpha=0.2, lw=0)
        ax.legend(loc="upper right", fontsize=9)
        ax.set_ylim(-0.02, 1.02)
    else:
        ax.text(0.5, 0.5, "no regret team benchmarked", ha="center", transform=ax.transAxes)
    ax.set_ylabel("regret team's decisions\nthat differ from EV")
    ax.grid(True, alpha=0.3)
    ax = axes[5]
    for team in order:
        bins = teams[team]["bins"]
        x = np.array([b["start"] + (width - 1) / 2 for b in bins])
        ax.step(
            x,
            [b["seeds"] for b in bins],
            where="mid",
            color=_team_colour(team, order),
            lw=1.6,
            label=f"{team} team",
        )
    ax.axhline(
        need, color="black", lw=0.9, ls="--", label=f"drawn where n >= {need} in the next bin"
    )
    ax.set_ylim(0, most * 1.1 + 0.5)
    ax.set_ylabel("seeds still\nrunning (n)")
    ax.legend(loc="lower left", fontsize=8, ncols=len(order) + 1)
    ax.grid(True, alpha=0.3)
    ax.set_xlabel(f"step (bins of {width})")
    fig.suptitle(
        f"{scenario}: a human who tires during the episode ({most} seeds; mean and 95% CI "
        f"over the seeds still running,\nbins through which at least n = {need} of them run)",
        fontsize=11,
    )
    return _save(fig, path)


def plot_path(snapshot: dict[str, Any], path: PathLike) -> Path:
    """One robot's planning problem: cost shading, visited area, the path and the plan.

    Like the paper's path-planning figure (SPEC section 7): the expected local cost
    ``(1 - pbar) c_w`` of each cell is the shading (dark = costly, colour bar over the
    region's own range, so small differences show); cells already visited are greyed and
    hatched; the visited path is a white line from the start cell (white dot) to the
    current position (a star); the receding-horizon DP's plan from there to the horizon's
    end is a cyan line with arrows, its cells outlined in cyan; green rings are the true
    objects. A good plan stays in the robot's vicinity and favours light cells. The SPEC's
    programme does not remember cells within its look-ahead, so a plan may go back and
    forth between cheap neighbours; the title gives its moves and distinct cells.

    Args:
        snapshot: A :func:`record_path` dict.
        path: Where to write the PNG.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    h, w = (int(v) for v in snapshot["region_shape"])
    cost = np.asarray(snapshot["expected_cost"], dtype=float).reshape(h, w)
    visited = np.asarray(snapshot["visited_path"], dtype=float).reshape(-1, 2)
    planned = np.asarray(snapshot["planned_path"], dtype=float).reshape(-1, 2)
    cur = (float(snapshot["current"][0]), float(snapshot["current"][1]))
    objects = np.asarray(snapshot["objects"], dtype=bool).reshape(h, w)
    side = float(np.clip(0.4 * max(h, w), 4.5, 9.0))
    fig = Figure(figsize=(side * w / max(h, w) + 2.2, side * h / max(h, w) + 2.3))
    fig.set_layout_engine("constrained")
    ax = fig.add_subplot()
    lo, hi = float(cost.min()), float(cost.max())
    if hi - lo < 1e-9:
        lo, hi = lo - 0.5, hi + 0.5
    image = ax.imshow(cost, cmap="magma", vmin=lo, vmax=hi, interpolation="nearest", origin="upper")
    bar = fig.colorbar(image, ax=ax, shrink=0.9, pad=0.02)
    bar.set_label("expected local cost  l_j = (1 - pbar_j) c_w   (dark = costly)")
    # Visited area: every cell the robot has stood on, greyed and hatched.
    for r, c in sorted({(int(r), int(c)) for r, c in visited}):
        ax.add_patch(
            Rectangle(
                (c - 0.5, r - 0.5),
                1,
                1,
                facecolor=(0.8, 0.8, 0.8, 0.85),
                edgecolor=(0.3, 0.3, 0.3, 0.9),
                hatch="////",
                lw=0.0,
                zorder=2,
            )
        )
    oy, ox = np.nonzero(objects)
    ax.scatter(ox, oy, s=60, facecolors="none", edgecolors="#39e75f", linewidths=1.6, zorder=3)
    if len(visited):
        ax.plot(visited[:, 1], visited[:, 0], color="white", lw=1.8, zorder=4)
        ax.scatter(
            visited[:1, 1],
            visited[:1, 0],
            marker="o",
            s=60,
            c="white",
            edgecolors="black",
            zorder=5,
        )
    distinct = sorted({(int(r), int(c)) for r, c in planned})
    for r, c in distinct:
        ax.add_patch(
            Rectangle(
                (c - 0.5, r - 0.5),
                1,
                1,
                facecolor="none",
                edgecolor="#00e5ff",
                lw=1.8,
                zorder=5,
            )
        )
    if len(planned):
        chain = np.vstack([np.asarray([cur]), planned])
        ax.plot(chain[:, 1], chain[:, 0], color="#00e5ff", lw=1.8, zorder=6)
        seen: set[tuple[float, ...]] = set()
        for a, b in itertools.pairwise(chain):
            key = (*a, *b)
            if key in seen:  # a plan that bounces repeats its moves: one arrow each
                continue
            seen.add(key)
            ax.annotate(
                "",
                xy=(b[1], b[0]),
                xytext=(a[1], a[0]),
                arrowprops={
                    "arrowstyle": "-|>",
                    "color": "#00e5ff",
                    "lw": 1.5,
                    "shrinkA": 0,
                    "shrinkB": 4,
                    "mutation_scale": 12,
                },
                zorder=6,
            )
    ax.scatter(
        [cur[1]],
        [cur[0]],
        marker="*",
        s=340,
        c="#ffd400",
        edgecolors="black",
        linewidths=1.0,
        zorder=8,
    )
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    step_x = max(1, w // 10)
    step_y = max(1, h // 10)
    ax.set_xticks(range(0, w, step_x))
    ax.set_yticks(range(0, h, step_y))
    ax.set_xlabel("column")
    ax.set_ylabel("row")
    ax.set_title(
        f"{snapshot['scenario']}: {snapshot['team']} team, seed {snapshot['seed']}, "
        f"robot {snapshot['robot']} at step {snapshot['step']}\n"
        f"{len(visited)} cells visited; plan to the horizon's end (h = "
        f"{snapshot.get('horizon', '?')}, kappa = {snapshot.get('kappa', '?')}): "
        f"{len(planned)} moves over {len(distinct)} distinct cells",
        fontsize=10,
    )
    handles = [
        Patch(facecolor=(0.8, 0.8, 0.8), edgecolor="#444444", hatch="////", label="visited"),
        Line2D([], [], color="white", lw=1.8, marker="o", mec="black", label="path so far"),
        Line2D([], [], marker="*", ls="", ms=14, mfc="#ffd400", mec="black", label="robot now"),
        Line2D(
            [],
            [],
            color="#00e5ff",
            lw=1.8,
            marker="s",
            mfc="none",
            ms=8,
            label="plan to horizon end",
        ),
        Line2D(
            [],
            [],
            marker="o",
            ls="",
            ms=8,
            mfc="none",
            mec="#39e75f",
            mew=1.6,
            label="true object",
        ),
    ]
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=5,
        fontsize=8,
        facecolor="#555555",
        labelcolor="white",
        framealpha=1.0,
    )
    return _save(fig, path)


# ------------------------------------------------------------------------------------------
# Animation
# ------------------------------------------------------------------------------------------
def _frame_steps(n_steps: int, max_frames: int) -> set[int]:
    """Steps (0 = after reset) to render: all, or ``max_frames`` spread evenly, ends kept."""
    if max_frames < 2:
        raise fail("max_frames", max_frames, "an integer >= 2 (the first and the last frame)")
    if n_steps + 1 <= max_frames:
        return set(range(n_steps + 1))
    picks = np.round(np.linspace(0, n_steps, max_frames)).astype(int)
    return {int(v) for v in picks} | {0, n_steps}


def _shared_palette(frames: Sequence[np.ndarray], exact: int = 64) -> Any:
    """One ``P``-mode palette image for all ``frames``, so every frame uses the same colours.

    Quantising each frame on its own (Pillow's default when saving a GIF) picks a palette
    per frame, and a colour shown in every frame (the colour bar, a region's shading) then
    changes from frame to frame. The shared palette keeps the ``exact`` colours that cover
    the most pixels over all frames as they are (the background, flat cells, the markers'
    fill) and fits the other entries (Pillow's octree) to the remaining distinct colours,
    each weighted by the square root of its pixel count, so that small areas (the colour
    bar's ends, anti-aliased edges) keep a near colour instead of yielding to large ones.
    On an episode's frames this is about 1.5 of 765 off per pixel on average (sum over
    R, G, B), under 25 on the colour bar.
    """
    from PIL import Image

    packed, counts = np.unique(
        np.concatenate(
            [
                (
                    f[..., 0].astype(np.uint32) << 16 | f[..., 1].astype(np.uint32) << 8 | f[..., 2]
                ).ravel()
                for f in (np.asarray(f) for f in frames)
            ]
        ),
        return_counts=True,
    )

    def rgb(values: np.ndarray) -> np.ndarray:
        return np.stack([values >> 16, (values >> 8) & 255, values & 255], axis=1).astype(np.uint8)

    if packed.size <= 256:
        chosen = rgb(packed)
    else:
        by_count = np.argsort(-counts, kind="stable")
        keep, rest = by_count[:exact], by_count[exact:]
        weighted = np.repeat(rgb(packed[rest]), np.ceil(np.sqrt(counts[rest])).astype(int), axis=0)
        fitted = Image.fromarray(weighted.reshape(1, -1, 3)).quantize(
            256 - exact, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE
        )
        fitted_rgb = np.asarray(fitted.getpalette()[: 3 * (256 - exact)], np.uint8)
        chosen = np.concatenate([rgb(packed[keep]), fitted_rgb.reshape(-1, 3)])
    flat = np.empty((256, 3), np.uint8)
    flat[: len(chosen)] = chosen
    flat[len(chosen) :] = chosen[0]  # unused entries repeat a used colour
    palette = Image.new("P", (1, 1))
    palette.putpalette(flat.ravel().tolist())
    return palette


def record_gif(
    scenario: str,
    team: str,
    seed: int,
    path: PathLike,
    max_frames: int = 80,
    fps: int = 4,
    console: Any | None = None,
    **kw: Any,
) -> Path:
    """Render one episode (``render_mode="rgb_array"``) to an animated GIF.

    The episode is played twice on the same seed: once without rendering, to learn its
    length, then again rendering only the frames kept (rendering is the expensive part,
    about half a second a frame). Teams and worlds are deterministic given the seed, so
    both plays are the same episode. Episodes longer than ``max_frames`` frames are
    subsampled evenly; the first frame (after reset) and the last one (the final state)
    are always kept. All frames share one palette (:func:`_shared_palette`), so a colour
    means the same in every frame.

    Args:
        scenario: A scenario name.
        team: A team name of :func:`~regret_search_env.agents.teams.make_team`.
        seed: The world's seed.
        path: Where to write the GIF.
        max_frames: Most frames in the GIF (at least 2).
        fps: Frames per second of the animation (at least 1).
        console: A :class:`rich.console.Console` to show a progress bar on while the
            frames are rendered (``None``: no output).
        **kw: Forwarded to ``make_team`` (e.g. ``max_steps=6`` for a short episode).

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    from contextlib import nullcontext

    from PIL import Image
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    max_frames = check_int("max_frames", max_frames, low=2)
    fps = check_int("fps", fps, low=1)
    out = check_writable_file(path)  # before the rendering, not after it
    env, agent = make_team(team, scenario, seed=seed, **kw)
    observations, _ = env.reset(seed=seed)
    agent.reset(seed)
    while env.agents:
        observations, *_ = env.step(agent.act(observations))
    keep = _frame_steps(env.step_count, max_frames)

    bar = (
        Progress(
            "[progress.description]{task.description}",
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=console,
            transient=False,
        )
        if console is not None
        else None
    )
    with bar if bar is not None else nullcontext():
        task = bar.add_task(f"recording {Path(path).name}", total=len(keep)) if bar else None

        def grab() -> np.ndarray:
            frame = np.asarray(env.render())
            if bar is not None and task is not None:
                bar.advance(task)
            return frame

        env, agent = make_team(team, scenario, seed=seed, render_mode="rgb_array", **kw)
        observations, _ = env.reset(seed=seed)
        agent.reset(seed)
        frames = [grab()]
        while env.agents:
            observations, *_ = env.step(agent.act(observations))
            if env.step_count in keep or not env.agents:
                frames.append(grab())
        env.close()
    palette = _shared_palette(frames)
    images = [
        Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames
    ]
    try:
        images[0].save(
            out,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            duration=round(1000 / fps),
            loop=0,
            optimize=False,
        )
    except OSError as err:
        raise fail("path", str(path), f"a writable file ({err.strerror or err})") from err
    return out


def check_writable_file(path: PathLike, name: str = "path") -> Path:
    """``path`` as a Path whose folder exists (created if needed) and is writable.

    Checked before an expensive recording, so a bad path fails at once and not after
    minutes of rendering. Raises a ``ValueError`` naming ``name`` (the argument or flag)
    and the path otherwise.
    """
    out = Path(path)
    if out.is_dir():
        raise fail(name, str(path), "a file to write, not a directory")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise fail(name, str(path), f"a file in a folder that can be made ({err})") from err
    if not os.access(out.parent, os.W_OK):
        raise fail(name, str(path), "a file in a writable folder")
    return out


__all__ = [
    "SCENARIO_MARKERS",
    "TEAM_COLOURS",
    "check_writable_file",
    "plot_fatigue_trend",
    "plot_pareto",
    "plot_path",
    "plot_queue_timeline",
    "record_gif",
    "record_path",
    "record_queue_timeline",
]
