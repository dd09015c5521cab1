"""What every figure shares: team colours, scenario markers, saving, the output path check."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from regret_search_env._validation import fail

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


def as_ints(values: Sequence[Any]) -> list[int]:
    """Plain ``int`` list (numpy integers are not JSON-serialisable)."""
    return [int(v) for v in values]


def episode_metrics(env: Any) -> dict[str, float]:
    """The episode's metrics as plain floats."""
    return {k: float(v) for k, v in env.metrics().items()}


def save_figure(fig: Figure, path: PathLike, dpi: int = 120) -> Path:
    """Write ``fig`` as a PNG at ``path`` (creating its folder) and return the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)  # attach an Agg canvas: no display, no pyplot state
    fig.savefig(out, dpi=dpi, format="png")
    return out


def team_colour(team: str, order: Sequence[str]) -> str:
    """The fixed colour of a named team, else one from a spare palette by first appearance."""
    if team in TEAM_COLOURS:
        return TEAM_COLOURS[team]
    unknown = [t for t in order if t not in TEAM_COLOURS]
    return _EXTRA_COLOURS[unknown.index(team) % len(_EXTRA_COLOURS)]


def scenario_marker(scenario: str, order: Sequence[str]) -> str:
    """The fixed marker of a named scenario, else a spare one by first appearance."""
    if scenario in SCENARIO_MARKERS:
        return SCENARIO_MARKERS[scenario]
    unknown = [s for s in order if s not in SCENARIO_MARKERS]
    return _EXTRA_MARKERS[unknown.index(scenario) % len(_EXTRA_MARKERS)]


def interval_errors(stat: Mapping[str, Any]) -> tuple[float, float, float]:
    """``(mean, minus, plus)`` of a ``{"mean", "ci95": [lo, hi]}`` summary; no CI: zeros."""
    mean = float(stat["mean"])
    ci = stat.get("ci95")
    if ci is None:
        return mean, 0.0, 0.0
    lo, hi = float(ci[0]), float(ci[1])
    return mean, max(mean - lo, 0.0), max(hi - mean, 0.0)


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
