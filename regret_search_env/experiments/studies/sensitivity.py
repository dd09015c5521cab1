"""The ``sensitivity`` study: where does the regret team turn from risk-averse to risk-seeking?

The paper shows two corners: a cheap human and a good sensor (risk-averse: regret asks
more), an expensive human and a poor sensor (risk-seeking: regret asks less). The study
fills the square between them: a grid over the human-cost slope (``human_cost``, ``c_H(n) =
slope x n``; :data:`SLOPES`) and the sensor's accuracy (``sensor = (a, d)`` with ``a = d``;
:data:`ACCURACIES`), every other field of the base scenario
(:data:`SENSITIVITY_BASE`, docs/model.md section 8) unchanged. In every cell the regret and
expected-value teams play the same evaluation seeds, and the paired difference regret - ev
of the line, the services, the objects found and the mission cost
(:data:`SENSITIVITY_METRICS`) is reported with its 95% interval.

A cell is *risk-averse* when the regret team's services are significantly more than EV's,
*risk-seeking* when significantly fewer, and *neutral* otherwise (:func:`attitude`); the
figure draws the boundary where the mean difference in services changes sign (a contour at
0, linearly interpolated between the cells).

Output (``regret-search study sensitivity --out DIR``)::

    DIR/slope=S,a=A/       one bench per cell (resumable)
    DIR/summary.json       the grid, every cell's effects and attitude
    DIR/table.md           one table per metric (slopes x accuracies)
    DIR/sensitivity.png    the heat maps, significance marked, the boundary drawn
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rich.console import Console

from regret_search_env._validation import check_real, fail
from regret_search_env.experiments.seeds import EVALUATION_SEEDS
from regret_search_env.files import write_atomic

__all__ = [
    "ACCURACIES",
    "SENSITIVITY_BASE",
    "SENSITIVITY_METRICS",
    "SLOPES",
    "attitude",
    "cell_name",
    "run_sensitivity",
    "sensitivity_table",
]

#: The human-cost slopes of the grid by default (the paper's are -1.5 and -10).
SLOPES: tuple[float, ...] = (-1.0, -1.5, -3.0, -5.0, -7.5, -10.0, -12.0)
#: The sensor accuracies ``a = d`` of the grid by default (the paper's are 0.7 and 0.5).
ACCURACIES: tuple[float, ...] = (0.5, 0.6, 0.7, 0.8, 0.9)
#: The scenario whose other fields every cell keeps.
SENSITIVITY_BASE = "high_accuracy_low_cost"
#: The differences reported: (metric, label).
SENSITIVITY_METRICS: tuple[tuple[str, str], ...] = (
    ("avg_queue_length", "avg line"),
    ("human_services", "services"),
    ("objects_found_pct", "found (%)"),
    ("mission_cost", "mission cost"),
)


def cell_name(slope: float, accuracy: float) -> str:
    """The bench directory of a cell: ``slope=-1.5,a=0.7``."""
    return f"slope={slope:g},a={accuracy:g}"


def attitude(services: dict[str, Any] | None) -> str:
    """``"risk-averse"``, ``"risk-seeking"`` or ``"neutral"`` from the services' difference.

    Risk-averse: regret's services significantly more than EV's (the 95% interval of
    regret - ev above 0); risk-seeking: below 0; neutral: the interval contains 0 (or no
    interval).
    """
    if services is None or not services["significant"]:
        return "neutral"
    return "risk-averse" if services["ci95"][0] > 0 else "risk-seeking"


def _check_grid(name: str, values: Sequence[float], low: float, high: float) -> tuple[float, ...]:
    """The grid's values, checked: at least two, distinct, each in ``[low, high]``."""
    values = tuple(values)
    if len(values) < 2 or len(set(values)) != len(values):
        raise fail(name, values, f"at least two distinct numbers in [{low:g}, {high:g}]")
    return tuple(check_real(name, v, low=low, high=high) for v in values)


def run_sensitivity(
    out: str | Path,
    n_seeds: int = 20,
    first_seed: int = EVALUATION_SEEDS.start,
    slopes: Sequence[float] = SLOPES,
    accuracies: Sequence[float] = ACCURACIES,
    regret_preset: str | None = None,
    jobs: int | None = None,
    backend: str = "process",
    ray_address: str | None = None,
    console: Console | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Run (or resume) the study into ``out``; write and return its summary.

    The summary returned also has ``run`` (this call's work, :class:`~.common.RunStats`).

    Args:
        out: The output directory (a bench per cell inside it).
        n_seeds: Paired seeds (>= 1).
        first_seed: The first evaluation seed.
        slopes: The human-cost slopes (at least two, distinct, in ``[-100, 0]``).
        accuracies: The sensor accuracies ``a = d`` (at least two, distinct, in
            ``[0.5, 1]``).
        regret_preset: The regret parameters (``None``: the default preset).
        jobs: Worker processes (``None``: the CPU cores); cells run side by side.
        backend: ``"process"`` or ``"ray"``.
        ray_address: An existing Ray cluster for ``backend="ray"``.
        console: Where progress and notices go.
        progress: Whether to show progress bars.

    Raises:
        ValueError: Naming the argument, for a bad grid or seed.
    """
    from regret_search_env.experiments.bench import BenchSpec
    from regret_search_env.experiments.studies.common import (
        RunStats,
        paired_contrast,
        run_variants,
    )

    slopes = _check_grid("slopes", slopes, -100.0, 0.0)
    accuracies = _check_grid("accuracies", accuracies, 0.5, 1.0)
    specs = {
        cell_name(s, a): BenchSpec(
            scenarios=(SENSITIVITY_BASE,),
            teams=("regret", "ev"),
            n_seeds=n_seeds,
            first_seed=first_seed,
            regret_preset=regret_preset,
            overrides={"human_cost": s, "sensor": (a, a)},
        )
        for s in slopes
        for a in accuracies
    }
    stats = RunStats()
    runs = run_variants(
        out,
        specs,
        jobs=jobs,
        backend=backend,
        ray_address=ray_address,
        console=console,
        progress=progress,
        stats=stats,
        per_variant=True,
    )
    metrics = [m for m, _ in SENSITIVITY_METRICS]
    cells = []
    for s in slopes:
        for a in accuracies:
            name = cell_name(s, a)
            effects = {
                m: paired_contrast(runs[name], SENSITIVITY_BASE, m, {"regret": 1, "ev": -1})
                for m in metrics
            }
            cells.append(
                {
                    "slope": s,
                    "accuracy": a,
                    "name": name,
                    "effects": effects,
                    "attitude": attitude(effects["human_services"]),
                }
            )
    summary = {
        "study": "sensitivity",
        "seeds": {"first": first_seed, "count": n_seeds, **EVALUATION_SEEDS.to_dict()},
        "base": SENSITIVITY_BASE,
        "regret_preset": regret_preset,
        "slopes": list(slopes),
        "accuracies": list(accuracies),
        "metrics": metrics,
        "cells": cells,
    }
    out = Path(out)
    write_atomic(out / "summary.json", json.dumps(summary, indent=2, allow_nan=False))
    write_atomic(out / "table.md", sensitivity_table(summary))
    from regret_search_env.figures.sensitivity import plot_sensitivity

    plot_sensitivity(summary, out / "sensitivity.png")
    return {**summary, "run": stats.to_dict()}


def sensitivity_table(summary: dict[str, Any]) -> str:
    """The study's ``table.md``: the attitudes, then one slopes x accuracies table per metric."""
    from regret_search_env.experiments.studies.common import format_interval

    labels = dict(SENSITIVITY_METRICS)
    seeds = summary["seeds"]
    by = {(c["slope"], c["accuracy"]): c for c in summary["cells"]}
    head = "| slope \\ a = d | " + " | ".join(f"{a:g}" for a in summary["accuracies"]) + " |"
    rule = "|---|" + "---|" * len(summary["accuracies"])
    parts = [
        "# Sensitivity: regret - ev over the human-cost slope and the sensor accuracy",
        "",
        f"Base scenario `{summary['base']}` with `human_cost` = slope and `sensor` = (a, a); "
        f"paired over evaluation seeds {seeds['first']}.."
        f"{seeds['first'] + seeds['count'] - 1} ({seeds['count']} seeds); mean [95% "
        "interval], (n.s.): the interval contains 0.",
        "",
        "## Attitude (from the services: risk-averse = regret asks significantly more)",
        "",
        head,
        rule,
    ]
    for s in summary["slopes"]:
        cells = [by[(s, a)]["attitude"] for a in summary["accuracies"]]
        parts.append(f"| {s:g} | " + " | ".join(cells) + " |")
    for m in summary["metrics"]:
        parts += ["", f"## {labels.get(m, m)}: regret - ev", "", head, rule]
        for s in summary["slopes"]:
            cells = [format_interval(by[(s, a)]["effects"][m]) for a in summary["accuracies"]]
            parts.append(f"| {s:g} | " + " | ".join(cells) + " |")
    parts.append("")
    return "\n".join(parts)
