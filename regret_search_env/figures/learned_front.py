"""The learned-front figure: PPO policies trained for the trade-off against the analytic teams."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from regret_search_env.figures.common import PathLike, interval_errors, save_figure, team_colour

#: Markers of the analytic teams and the regret presets.
MARKERS = {
    "regret": "*",
    "ev": "o",
    "never": "v",
    "always": "^",
    "random": "s",
    "regret (yg)": "D",
}


#: Up to this many policies every point is labelled with its ``lambda``; beyond it (a
#: weight-conditioned policy evaluated at many weights) only the front's vertices are.
MAX_LABELS = 15


def _label(policy: dict[str, Any], seeds: set[Any]) -> str:
    """``0.15`` (or ``0.15 s1`` when the policies come from several training seeds)."""
    text = f"{policy['workload_weight']:g}"
    return f"{text} s{policy['train_seed']}" if len(seeds) > 1 else text


def _errorbar(ax: Any, m: dict[str, Any], **style: Any) -> None:
    """A point at (services, found) with its 95% intervals."""
    x, x_lo, x_hi = interval_errors(m["human_services"])
    y, y_lo, y_hi = interval_errors(m["objects_found_pct"])
    ax.errorbar(x, y, xerr=[[x_lo], [x_hi]], yerr=[[y_lo], [y_hi]], ls="", capsize=2, **style)


def plot_learned_front(summary: dict[str, Any], path: PathLike) -> Path:
    """One panel per scenario: objects found (%) against human services.

    The learned front joins the policies on it (the summary's ``front``: the vertices of the
    upper concave envelope of the policies' points on the selection worlds, in the order of
    their services there, each drawn at its evaluation point, so the line need not be
    concave); every policy is a point labelled with its
    ``lambda`` (one label for policies that land on the same point; bars: 95% intervals
    over the seeds), hollow when it lies under the front; EV's front (``ev`` deciding with
    ``F c_w``, when the study ran it) is the dashed blue curve; the analytic teams and the
    regret presets are points with their 95% intervals, each baseline's legend entry saying
    whether the learned front dominates it.

    Args:
        summary: The summary of
            :func:`~regret_search_env.experiments.studies.learned_front.run_learned_front`.
        path: Where to write the PNG.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    scenarios = summary["scenarios"]
    if not scenarios:
        raise ValueError("plot_learned_front needs at least one scenario")
    fig = Figure(figsize=(max(6.4 * len(scenarios), 9.0), 7.6), layout="constrained")
    axes = fig.subplots(1, len(scenarios), squeeze=False)[0]
    for ax, scenario in zip(axes, scenarios, strict=True):
        r = summary["results"][scenario]
        curve = r["ev_front"]
        if curve:
            ax.plot(
                [c["human_services"]["mean"] for c in curve],
                [c["objects_found_pct"]["mean"] for c in curve],
                color="#1f77b4",
                ls="--",
                marker=".",
                lw=1.2,
                alpha=0.8,
                label="EV's front (deciding with F x c_w)",
            )
        pols = r["policies"]
        xs = [p["human_services"]["mean"] for p in pols]
        ys = [p["objects_found_pct"]["mean"] for p in pols]
        by_team = {p["team"]: p for p in pols}
        front = [by_team[t] for t in r.get("front", [p["team"] for p in pols])]
        ax.plot(
            [p["human_services"]["mean"] for p in front],
            [p["objects_found_pct"]["mean"] for p in front],
            color="#ff7f0e",
            lw=1.8,
            label="learned front (PPO; vertices picked on selection worlds)"
            + (", conditioned on lambda" if summary.get("recipe") == "conditioned" else ""),
        )
        on_front = {id(p) for p in front}
        span_x = (max(xs) - min(xs)) or 1.0
        span_y = (max(ys) - min(ys)) or 1.0
        groups: list[tuple[float, float, list[str]]] = []  # labels of points that coincide
        for p in sorted(pols, key=lambda p: id(p) in on_front):  # the front's drawn on top
            face = "#ff7f0e" if id(p) in on_front else "white"
            _errorbar(ax, p, color="#ff7f0e", marker="o", ms=5, mfc=face)
        seeds = {p.get("train_seed") for p in pols}
        labelled = [
            (p, x, y)
            for p, x, y in zip(pols, xs, ys, strict=True)
            if len(pols) <= MAX_LABELS or id(p) in on_front
        ]
        for p, x, y in labelled:
            for gx, gy, names in groups:
                if abs(x - gx) / span_x < 0.04 and abs(y - gy) / span_y < 0.04:
                    names.append(_label(p, seeds))
                    break
            else:
                groups.append((x, y, [_label(p, seeds)]))
        for x, y, names in groups:
            ax.annotate(
                "lambda " + ", ".join(names),
                (x, y),
                textcoords="offset points",
                xytext=(5, -10),
                fontsize=7,
                color="#d35400",
            )
        named = {**r["analytic"], **r["presets"]}
        order = list(named)
        for name, m in named.items():
            label = f"regret ({m['preset']})" if "preset" in m else name
            if name in r["dominates"]:
                verdict = r["points"][name]["verdict"]
                label += f": {verdict}" if verdict != "dominated" else ": dominated by the front"
            colour = team_colour(name.split(" ")[0], order) if name != "regret (yg)" else "#e377c2"
            _errorbar(
                ax,
                m,
                color=colour,
                marker=MARKERS.get(name, "o"),
                ms=12 if name == "regret" else 7,
                label=label,
            )
        ax.set_xlabel("human services (per episode)")
        ax.set_ylabel("objects found (%)")
        ax.set_title(scenario, fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(
            fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), frameon=False, ncol=2
        )
    fig.suptitle(
        f"Learned front: PPO evaluated per workload weight lambda ({summary['seeds']['count']} "
        "evaluation seeds, 95% CIs)",
        fontsize=11,
    )
    return save_figure(fig, path)
