"""The front figure: the expected-value curve as its decision cost varies, and the points."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from regret_search_env.figures.common import PathLike, save_figure

#: Style of each kind of point: (colour, marker).
POINT_STYLES = {
    "regret (calibrated)": ("#d62728", "*"),
    "regret (yg)": ("#ff7f0e", "D"),
    "never": ("#9467bd", "v"),
    "always": ("#2ca02c", "^"),
    "random": ("#7f7f7f", "s"),
}


def plot_front(summary: dict[str, Any], path: PathLike) -> Path:
    """One panel per scenario: objects found (%) against human services.

    The expected-value curve joins its teams in the order of the decision-cost factor ``F``
    (labelled with ``F``, ``F = 1`` in bold above its point, except labels that would overlap;
    bars: 95%
    intervals over the seeds); the regret presets and
    the baselines are points with their 95% intervals, each labelled in the legend with its
    verdict against the curve (``dominated``: the curve passes above it); the calibrated
    regret team with its risk attitude swept (``alpha2``) is the dashed red curve, its
    points' verdicts in the legend.

    Args:
        summary: The summary of :func:`~regret_search_env.experiments.studies.front.run_front`.
        path: Where to write the PNG.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    scenarios = summary["scenarios"]
    if not scenarios:
        raise ValueError("plot_front needs at least one scenario")
    fig = Figure(figsize=(6.2 * len(scenarios), 7.0), layout="constrained")
    axes = fig.subplots(1, len(scenarios), squeeze=False)[0]
    for ax, scenario in zip(axes, scenarios, strict=True):
        curve = summary["curve"][scenario]
        xs = [c["services"]["mean"] for c in curve]
        ys = [c["found"]["mean"] for c in curve]
        ax.errorbar(
            xs,
            ys,
            xerr=[
                [x - c["services"]["ci95"][0] for x, c in zip(xs, curve, strict=True)],
                [c["services"]["ci95"][1] - x for x, c in zip(xs, curve, strict=True)],
            ],
            yerr=[
                [y - c["found"]["ci95"][0] for y, c in zip(ys, curve, strict=True)],
                [c["found"]["ci95"][1] - y for y, c in zip(ys, curve, strict=True)],
            ],
            color="#1f77b4",
            ecolor="#9ecae1",
            marker="o",
            ms=4,
            lw=1.5,
            capsize=0,
            label="expected value, deciding with F x c_w",
        )
        # Labels of F, leaving out those that would sit on the last one drawn.
        span_x = (max(xs) - min(xs)) or 1.0
        span_y = (max(ys) - min(ys)) or 1.0
        last: tuple[float, float] | None = None
        for x, y, c in zip(xs, ys, curve, strict=True):
            if last is not None and c["team"] != "ev":
                if abs(x - last[0]) / span_x < 0.05 and abs(y - last[1]) / span_y < 0.05:
                    continue
            last = (x, y)
            ax.annotate(
                f"{c['factor']:g}",
                (x, y),
                textcoords="offset points",
                xytext=(4, 5) if c["team"] == "ev" else (4, -9),
                fontsize=7,
                color="#1f77b4",
                fontweight="bold" if c["team"] == "ev" else "normal",
            )
        sweep = summary.get("attitude_sweep", {}).get("curve", {}).get(scenario, [])
        if sweep:
            ax.plot(
                [p["services"] for p in sweep],
                [p["found"] for p in sweep],
                color="#d62728",
                ls="--",
                marker=".",
                lw=1.2,
                alpha=0.8,
                label=f"regret (calibrated), alpha2 {sweep[0]['alpha2']:g} .. "
                f"{sweep[-1]['alpha2']:g}: "
                + ", ".join(
                    f"{sum(p['verdict'] == v for p in sweep)} {v}"
                    for v in dict.fromkeys(p["verdict"] for p in sweep)
                ),
            )
        for name, p in summary["points"][scenario].items():
            colour, marker = POINT_STYLES.get(name, ("black", "o"))
            lo_x, hi_x = p["services_ci95"]
            lo_y, hi_y = p["found_ci95"]
            diff = p["difference"]
            verdict = p["verdict"]
            if diff is not None and diff["mean"] == diff["ci95"][0] == diff["ci95"][1] == 0.0:
                verdict += " (identical on every seed)"
            elif diff is not None:
                verdict += f", curve - point {diff['mean']:+.1f} [{diff['ci95'][0]:+.1f}, "
                verdict += f"{diff['ci95'][1]:+.1f}]"
            ax.errorbar(
                p["services"],
                p["found"],
                xerr=[[p["services"] - lo_x], [hi_x - p["services"]]],
                yerr=[[p["found"] - lo_y], [hi_y - p["found"]]],
                color=colour,
                marker=marker,
                ms=12 if marker == "*" else 7,
                ls="",
                capsize=2,
                label=f"{name}: {verdict}",
            )
        ax.set_xlabel("human services (per episode)")
        ax.set_ylabel("objects found (%)")
        ax.set_title(scenario, fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), frameon=False)
    fig.suptitle(
        f"Is regret beyond the expected-value front? ({summary['seeds']['count']} evaluation "
        "seeds, 95% CIs; F = decision c_w / charged c_w)",
        fontsize=11,
    )
    return save_figure(fig, path)
