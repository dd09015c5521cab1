"""The ``sensitivity`` study: where does the regret team turn from risk-averse to risk-seeking?

The paper shows two corners: a cheap human and a good sensor (risk-averse: regret asks
more), an expensive human and a poor sensor (risk-seeking: regret asks less). The study
fills the square between them: a grid over the human-cost slope (``human_cost``, ``c_H(n) =
slope x n``; :data:`SLOPES`) and the sensor's accuracy (``sensor = (a, d)`` with ``a = d``;
:data:`ACCURACIES`), every other field of the base scenario
(:data:`SENSITIVITY_BASE`, docs/model.md section 8) unchanged. In every cell the regret and
expected-value teams play the same evaluation seeds, and the paired difference regret - ev
of the line, the services, the objects found and the mission cost
(:data:`SENSITIVITY_METRICS`) is reported with its 95% interval. A second grid
(``grid="cw-k"``) does the same over the wrong-detection cost ``c_w`` (:data:`C_WS`; the
regret model's normaliser ``c_range = |c_w|`` follows it) x the human's services per step
``k`` (:data:`KS`). One grid per output directory.

A cell is *risk-averse* when the regret team's services are significantly more than EV's,
*risk-seeking* when significantly fewer, and *neutral* otherwise (:func:`attitude`); the
figure draws the boundary where the mean difference in services changes sign (a contour at
0, linearly interpolated between the cells).

Output (``regret-search study sensitivity --out DIR``)::

    DIR/slope=S,a=A/       one bench per cell (resumable; c_w=C,k=K/ for the cw-k grid)
    DIR/summary.json       the grid, every cell's effects and attitude
    DIR/table.md           one table per metric (rows x columns)
    DIR/sensitivity.png    the heat maps, significance marked, the boundary drawn
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from regret_search_env._validation import check_choice, check_real, fail
from regret_search_env.experiments.options import RunOptions
from regret_search_env.experiments.seeds import EVALUATION_SEEDS

__all__ = [
    "ACCURACIES",
    "C_WS",
    "GRIDS",
    "KS",
    "SENSITIVITY_BASE",
    "SENSITIVITY_METRICS",
    "SLOPES",
    "Axis",
    "attitude",
    "cell_name",
    "run_sensitivity",
    "sensitivity_table",
]

#: The human-cost slopes of the grid by default (the paper's are -1.5 and -10).
SLOPES: tuple[float, ...] = (-1.0, -1.5, -3.0, -5.0, -7.5, -10.0, -12.0)
#: The sensor accuracies ``a = d`` of the grid by default (the paper's are 0.7 and 0.5).
ACCURACIES: tuple[float, ...] = (0.5, 0.6, 0.7, 0.8, 0.9)
#: The wrong-detection costs of the ``cw-k`` grid (the paper's is -30).
C_WS: tuple[float, ...] = (-10.0, -20.0, -30.0, -45.0, -60.0, -90.0)
#: The human's services per step of the ``cw-k`` grid (the paper's is 3).
KS: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0, 5.0)
#: The scenario whose other fields every cell keeps.
SENSITIVITY_BASE = "high_accuracy_low_cost"
#: The differences reported: (metric, label).
SENSITIVITY_METRICS: tuple[tuple[str, str], ...] = (
    ("avg_queue_length", "avg line"),
    ("human_services", "services"),
    ("objects_found_pct", "found (%)"),
    ("mission_cost", "mission cost"),
)


@dataclass(frozen=True)
class Axis:
    """One axis of a grid: a configuration field and the values it takes."""

    #: The short name (in cell names and messages): ``slope``, ``a``, ``c_w``, ``k``.
    name: str
    #: The axis label of the figure.
    label: str
    #: The default values.
    values: tuple[float, ...]
    #: The range each value must lie in.
    low: float
    high: float
    #: The values of the ``--quick`` size.
    quick: tuple[float, float]
    #: Whether every value must be an integer.
    integer: bool = False

    def overrides(self, value: float) -> dict[str, Any]:
        """The :class:`~regret_search_env.env.config.ScenarioConfig` fields of ``value``."""
        if self.name == "slope":
            return {"human_cost": value}
        if self.name == "a":
            return {"sensor": (value, value)}
        if self.name == "c_w":
            return {"c_wrong": value}
        return {"service_rate": int(value)}

    def check(self, values: Sequence[float]) -> tuple[float, ...]:
        """The values, checked: at least two, distinct, each in range (integers if so)."""
        values = tuple(values)
        allowed = f"at least two distinct numbers in [{self.low:g}, {self.high:g}]"
        if len(values) < 2 or len(set(values)) != len(values):
            raise fail(self.name, values, allowed)
        checked = tuple(check_real(self.name, v, low=self.low, high=self.high) for v in values)
        for v in checked:
            if self.integer and v != int(v):
                raise fail(self.name, v, f"an integer in [{self.low:g}, {self.high:g}]")
        return checked


#: The grids: name -> (rows, columns).
GRIDS: dict[str, tuple[Axis, Axis]] = {
    "slope-accuracy": (
        Axis("slope", "human-cost slope", SLOPES, -100.0, 0.0, (-1.5, -10.0)),
        Axis("a", "sensor accuracy a = d", ACCURACIES, 0.5, 1.0, (0.5, 0.7)),
    ),
    "cw-k": (
        Axis("c_w", "wrong-detection cost c_w", C_WS, -1000.0, -0.01, (-10.0, -60.0)),
        Axis("k", "services per step k", KS, 1.0, 10.0, (1.0, 3.0), integer=True),
    ),
}


def cell_name(row: str, r: float, col: str, c: float) -> str:
    """The bench directory of a cell: ``slope=-1.5,a=0.7``."""
    return f"{row}={r:g},{col}={c:g}"


def attitude(services: dict[str, Any] | None) -> str:
    """``"risk-averse"``, ``"risk-seeking"`` or ``"neutral"`` from the services' difference.

    Risk-averse: regret's services significantly more than EV's (the 95% interval of
    regret - ev above 0); risk-seeking: below 0; neutral: the interval contains 0 (or no
    interval).
    """
    if services is None or not services["significant"]:
        return "neutral"
    return "risk-averse" if services["ci95"][0] > 0 else "risk-seeking"


def run_sensitivity(
    out: str | Path,
    n_seeds: int = 20,
    first_seed: int = EVALUATION_SEEDS.start,
    grid: str = "slope-accuracy",
    rows: Sequence[float] | None = None,
    cols: Sequence[float] | None = None,
    regret_preset: str | None = None,
    options: RunOptions | None = None,
) -> dict[str, Any]:
    """Run (or resume) the study into ``out``; write and return its summary.

    The summary returned also has ``run`` (this call's work, :class:`~.common.RunStats`).

    Args:
        out: The output directory (a bench per cell inside it).
        n_seeds: Paired seeds (>= 1).
        first_seed: The first evaluation seed.
        grid: One of :data:`GRIDS`: ``"slope-accuracy"`` (human-cost slope x sensor
            accuracy ``a = d``) or ``"cw-k"`` (wrong-detection cost x services per step).
        rows: The values of the grid's rows (default: the axis's; at least two, distinct,
            in the axis's range: slopes in ``[-100, 0]``, ``c_w`` in ``[-1000, -0.01]``).
        cols: The values of its columns (accuracies in ``[0.5, 1]``, ``k`` integers in
            ``[1, 10]``).
        regret_preset: The regret parameters (``None``: the default preset).
        options: How the benches run (:class:`~regret_search_env.experiments.options.RunOptions`:
            workers, backend, console, progress bars; ``None``: its defaults); with
            several workers the cells run side by side.

    Raises:
        ValueError: Naming the argument, for a bad grid or seed.
    """
    from regret_search_env.experiments.bench import BenchSpec
    from regret_search_env.experiments.store import jsonable
    from regret_search_env.experiments.studies.common import (
        RunStats,
        paired_contrast,
        run_variants,
        write_study,
    )

    check_choice("grid", grid, tuple(GRIDS))
    row_axis, col_axis = GRIDS[grid]
    row_values = row_axis.check(row_axis.values if rows is None else rows)
    col_values = col_axis.check(col_axis.values if cols is None else cols)

    def name(r: float, c: float) -> str:
        return cell_name(row_axis.name, r, col_axis.name, c)

    specs = {
        name(r, c): BenchSpec(
            scenarios=(SENSITIVITY_BASE,),
            teams=("regret", "ev"),
            n_seeds=n_seeds,
            first_seed=first_seed,
            regret_preset=regret_preset,
            overrides={**row_axis.overrides(r), **col_axis.overrides(c)},
        )
        for r in row_values
        for c in col_values
    }
    stats = RunStats()
    runs = run_variants(out, specs, options, stats=stats, per_variant=True)
    metrics = [m for m, _ in SENSITIVITY_METRICS]
    cells = []
    for r in row_values:
        for c in col_values:
            effects = {
                m: paired_contrast(runs[name(r, c)], SENSITIVITY_BASE, m, {"regret": 1, "ev": -1})
                for m in metrics
            }
            cells.append(
                {
                    "row": r,
                    "col": c,
                    "name": name(r, c),
                    "overrides": jsonable({**row_axis.overrides(r), **col_axis.overrides(c)}),
                    "effects": effects,
                    "attitude": attitude(effects["human_services"]),
                }
            )
    summary = {
        "study": "sensitivity",
        "grid": grid,
        "seeds": {"first": first_seed, "count": n_seeds, **EVALUATION_SEEDS.to_dict()},
        "base": SENSITIVITY_BASE,
        "regret_preset": regret_preset,
        "rows": {"name": row_axis.name, "label": row_axis.label, "values": list(row_values)},
        "cols": {"name": col_axis.name, "label": col_axis.label, "values": list(col_values)},
        "metrics": metrics,
        "cells": cells,
    }
    write_study(out, summary, sensitivity_table(summary), "sensitivity")
    return {**summary, "run": stats.to_dict()}


def sensitivity_table(summary: dict[str, Any]) -> str:
    """The study's ``table.md``: the attitudes, then one rows x columns table per metric."""
    from regret_search_env.experiments.studies.common import format_interval

    labels = dict(SENSITIVITY_METRICS)
    seeds, rows, cols = summary["seeds"], summary["rows"], summary["cols"]
    by = {(c["row"], c["col"]): c for c in summary["cells"]}
    head = f"| {rows['name']} \\ {cols['name']} | " + " | ".join(f"{c:g}" for c in cols["values"])
    head += " |"
    rule = "|---|" + "---|" * len(cols["values"])
    parts = [
        f"# Sensitivity: regret - ev over {rows['label']} x {cols['label']}",
        "",
        f"Base scenario `{summary['base']}`, each cell with its own {rows['name']} and "
        f"{cols['name']} (the cell's `overrides` in summary.json); paired over evaluation seeds "
        f"{seeds['first']}..{seeds['first'] + seeds['count'] - 1} ({seeds['count']} seeds); "
        "mean [95% interval], (n.s.): the interval contains 0.",
        "",
        "## Attitude (from the services: risk-averse = regret asks significantly more)",
        "",
        head,
        rule,
    ]
    for r in rows["values"]:
        cells = [by[(r, c)]["attitude"] for c in cols["values"]]
        parts.append(f"| {r:g} | " + " | ".join(cells) + " |")
    for m in summary["metrics"]:
        parts += ["", f"## {labels.get(m, m)}: regret - ev", "", head, rule]
        for r in rows["values"]:
            cells = [format_interval(by[(r, c)]["effects"][m]) for c in cols["values"]]
            parts.append(f"| {r:g} | " + " | ".join(cells) + " |")
    parts.append("")
    return "\n".join(parts)
