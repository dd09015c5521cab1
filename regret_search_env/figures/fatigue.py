"""The fatigue trend: request rate, line length and risk attitude over a tiring episode."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from regret_search_env._validation import check_int, check_real
from regret_search_env.figures.common import PathLike, save_figure, team_colour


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
            colour = team_colour(team, order)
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
            color=team_colour(team, order),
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
    return save_figure(fig, path)
