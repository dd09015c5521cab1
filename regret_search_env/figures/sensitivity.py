"""The sensitivity figure: regret - ev over a grid (human-cost slope x sensor accuracy, ...)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from regret_search_env.figures.common import PathLike, save_figure

#: Titles of the panels.
LABELS = {
    "avg_queue_length": "average line",
    "human_services": "human services",
    "objects_found_pct": "objects found (%)",
    "mission_cost": "mission cost (a cost: + is cheaper)",
}


def plot_sensitivity(summary: dict[str, Any], path: PathLike) -> Path:
    """Heat maps of the ``sensitivity`` study, one per metric.

    Rows and columns are the grid's axes (e.g. the human-cost slopes and the sensor
    accuracies ``a = d``); the colour is
    the mean paired difference regret - ev (a diverging scale centred at 0, red above),
    written in each cell, bold where the 95% interval excludes 0 and grey in parentheses
    where it does not. The dashed black line is the boundary where the mean difference in
    services changes sign: risk-averse (regret asks more) on one side, risk-seeking on the
    other.

    Args:
        summary: The summary of
            :func:`~regret_search_env.experiments.studies.sensitivity.run_sensitivity`.
        path: Where to write the PNG.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    rows, cols = summary["rows"], summary["cols"]
    slopes, accs, metrics = rows["values"], cols["values"], summary["metrics"]
    if len(slopes) < 2 or len(accs) < 2 or not metrics:
        raise ValueError("plot_sensitivity needs a grid of at least 2 x 2 and a metric")
    by = {(c["row"], c["col"]): c for c in summary["cells"]}

    def grid(metric: str, key: str = "mean") -> np.ndarray:
        out = np.full((len(slopes), len(accs)), np.nan)
        for i, s in enumerate(slopes):
            for j, a in enumerate(accs):
                e = by[(s, a)]["effects"][metric]
                if e is not None:
                    out[i, j] = e[key] if key == "mean" else float(e["significant"])
        return out

    services = grid("human_services")
    ncols = min(2, len(metrics))
    nrows = -(-len(metrics) // ncols)
    fig = Figure(
        figsize=(1.15 * len(accs) * ncols + 2.6, 0.55 * len(slopes) * nrows + 1.6),
        layout="constrained",
    )
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax in axes[len(metrics) :]:
        ax.set_visible(False)
    for ax, metric in zip(axes, metrics, strict=False):
        z, sig = grid(metric), grid(metric, "significant")
        vmax = float(np.nanmax(np.abs(z))) if np.isfinite(z).any() else 1.0
        vmax = vmax or 1.0
        image = ax.imshow(z, cmap="RdBu_r", vmin=-vmax, vmax=vmax, aspect="auto")
        for i in range(len(slopes)):
            for j in range(len(accs)):
                if np.isnan(z[i, j]):
                    continue
                strong = sig[i, j] == 1.0
                text = f"{z[i, j]:+.1f}" if strong else f"({z[i, j]:+.1f})"
                ax.text(
                    j,
                    i,
                    text,
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="black" if strong else "#555555",
                    fontweight="bold" if strong else "normal",
                )
        finite = services[np.isfinite(services)]
        if finite.size and finite.min() < 0 < finite.max():
            ax.contour(
                np.arange(len(accs)),
                np.arange(len(slopes)),
                services,
                levels=[0.0],
                colors="black",
                linestyles="dashed",
                linewidths=1.5,
            )
        ax.set_xticks(range(len(accs)), [f"{a:g}" for a in accs])
        ax.set_yticks(range(len(slopes)), [f"{s:g}" for s in slopes])
        ax.set_xlabel(cols["label"])
        ax.set_ylabel(rows["label"])
        ax.set_title(f"{LABELS.get(metric, metric)}: regret - ev", fontsize=10)
        fig.colorbar(image, ax=ax, shrink=0.85)
    handle = Line2D([], [], color="black", ls="--", label="services: regret - ev = 0")
    fig.legend(handles=[handle], loc="outside lower center", frameon=False)
    fig.suptitle(
        f"Regret - EV over the grid ({summary['seeds']['count']} evaluation seeds; bold: 95% "
        "interval excludes 0; (grey): not significant)",
        fontsize=11,
    )
    return save_figure(fig, path)
