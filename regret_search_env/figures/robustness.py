"""The robustness figure: per paper claim, the share of parameter sets per outcome."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure
from matplotlib.patches import Patch

from regret_search_env.figures.common import PathLike, save_figure

#: Colours of the outcomes.
OUTCOME_COLOURS = {"holds": "#2ca02c", "not significant": "#c7c7c7", "reversed": "#d62728"}
#: Markers of the presets.
PRESET_MARKERS = {"calibrated": "*", "yg": "D"}


def plot_robustness(summary: dict[str, Any], path: PathLike) -> Path:
    """Stacked horizontal bars: per claim, the share of sets that hold, are n.s., reversed.

    Each preset of the summary is marked by a symbol inside the segment of its own outcome
    (at the segment's middle, below the share).

    Args:
        summary: The summary of
            :func:`~regret_search_env.experiments.studies.robustness.run_robustness`.
        path: Where to write the PNG.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    claims = [c for c in summary["claims"] if c["claim"] in summary["shares"]]
    if not claims:
        raise ValueError("plot_robustness needs at least one claim with outcomes")
    outcomes = list(OUTCOME_COLOURS)
    presets = list(summary["presets"])
    fig = Figure(figsize=(10.0, 0.55 * len(claims) + 2.0), layout="constrained")
    ax = fig.add_subplot()
    labels = []
    for y, c in enumerate(claims):
        shares = summary["shares"][c["claim"]]["shares"]
        left = 0.0
        middles = {}
        for k in outcomes:
            width = 100.0 * shares[k]
            ax.barh(y, width, left=left, color=OUTCOME_COLOURS[k], edgecolor="white")
            if width >= 6:
                ax.text(
                    left + width / 2, y - 0.2, f"{width:.0f}%", ha="center", va="center", fontsize=8
                )
            middles[k] = left + width / 2
            left += width
        for i, p in enumerate(presets):
            got = summary["presets"][p].get(c["claim"])
            if got is None:
                continue
            yy = y + 0.05 + 0.3 * (i + 0.5) / len(presets)
            ax.plot(
                middles[got],
                yy,
                marker=PRESET_MARKERS.get(p, "o"),
                color="black",
                mfc="white",
                ms=10 if PRESET_MARKERS.get(p) == "*" else 6,
                ls="",
            )
        labels.append(f"{c['scenario']}\n{c['wording']}")
    ax.set_yticks(range(len(claims)), labels, fontsize=7)
    ax.set_ylim(len(claims) - 0.5, -0.5)
    ax.set_xlim(0, 100)
    ax.set_xlabel("parameter sets (%)")
    every = summary["shares"].get("all_hold")
    n = len(summary["sets"])
    title = f"Paper claims over {n} regret parameter sets (Latin hypercube of the calibration box)"
    if every is not None:
        title += f"\nevery claim holds for {every['count']} of {every['sets']} sets"
    ax.set_title(title, fontsize=10)
    handles = [Patch(color=OUTCOME_COLOURS[k], label=k) for k in outcomes]
    handles += [
        ax.plot([], [], marker=PRESET_MARKERS.get(p, "o"), color="black", mfc="white", ls="")[0]
        for p in presets
    ]
    for h, p in zip(handles[len(outcomes) :], presets, strict=True):
        h.set_label(f"preset {p}")
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), frameon=False)
    return save_figure(fig, path)
