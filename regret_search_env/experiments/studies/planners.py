"""The ``planners`` study: the DP path planner against its simpler alternatives.

docs/model.md section 7 plans a robot's path with a finite-horizon dynamic programme (DP)
over the expected local costs. The study replaces it, through the configuration options
``planner`` and ``revisits`` (:class:`~regret_search_env.env.config.ScenarioConfig`), by

==================  ==============================================================
variant             planner
==================  ==============================================================
``dp``              the DP as specified (its look-ahead may revisit a planned cell)
``dp_no_revisits``  the DP whose look-ahead plans distinct cells (``revisits=False``)
``greedy``          the cheapest next cell (``planner="greedy"``)
``lawnmower``       row by row, boustrophedon (``planner="lawnmower"``)
==================  ==============================================================

and reports, per scenario and team, each variant minus ``dp``, paired per seed with its 95%
interval, on the travel cost (``cost_travel``), the wrong-detection cost (``cost_wrong``),
the mission cost, the objects found and the duration (:data:`PLANNER_METRICS`); and the path
claims of docs/model.md section 9 (:func:`~regret_search_env.experiments.claims.check_claims`
on the ``path_planning`` runs of the ``regret`` team) re-checked for each planner: a claim
that holds for the lawnmower too says little about the DP.

``revisits=False`` is slow on ``path_planning`` (seconds per episode): the default size is
modest, and ``--seeds`` caps it.

Output (``regret-search study planners --out DIR``)::

    DIR/<variant>/      one bench per planner (resumable)
    DIR/summary.json    the effects against the DP, the path claims per planner
    DIR/table.md        the same as tables
    DIR/planners.png    the effects, one panel per scenario and metric
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from regret_search_env._validation import check_choice, fail
from regret_search_env.experiments.options import RunOptions
from regret_search_env.experiments.seeds import EVALUATION_SEEDS

__all__ = [
    "PLANNER_METRICS",
    "PLANNER_QUICK_SCENARIOS",
    "PLANNER_SCENARIOS",
    "PLANNER_TEAMS",
    "PLANNER_VARIANTS",
    "path_claims",
    "planners_table",
    "run_planners",
]

#: Variant -> (configuration overrides, description). ``dp`` is the baseline.
PLANNER_VARIANTS: dict[str, tuple[dict[str, Any], str]] = {
    "dp": ({}, "the DP as specified (revisits in the look-ahead)"),
    "dp_no_revisits": ({"revisits": False}, "the DP over distinct cells"),
    "greedy": ({"planner": "greedy"}, "the cheapest next cell"),
    "lawnmower": ({"planner": "lawnmower"}, "row by row (boustrophedon)"),
}
#: The quantities compared: (metric, label).
PLANNER_METRICS: tuple[tuple[str, str], ...] = (
    ("cost_travel", "travel cost"),
    ("cost_wrong", "wrong-detection cost"),
    ("mission_cost", "mission cost"),
    ("objects_found_pct", "found (%)"),
    ("duration_steps", "duration"),
)
#: The one-robot path scenario and both paper scenarios.
PLANNER_SCENARIOS = ("path_planning", "high_accuracy_low_cost", "low_accuracy_high_cost")
#: The scenarios of ``--quick``: the path scenario and one paper scenario.
PLANNER_QUICK_SCENARIOS = ("path_planning", "low_accuracy_high_cost")
#: The teams by default.
PLANNER_TEAMS = ("regret", "ev")


def path_claims(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The path claims (``path_planning``) that :func:`~.claims.check_claims` finds in ``runs``."""
    from regret_search_env.experiments.claims import check_claims

    own = [r for r in runs if r["scenario"] == "path_planning"]
    return [c for c in check_claims(own) if c["scenario"] == "path_planning"]


def run_planners(
    out: str | Path,
    n_seeds: int = 20,
    first_seed: int = EVALUATION_SEEDS.start,
    scenarios: Sequence[str] = PLANNER_SCENARIOS,
    teams: Sequence[str] = PLANNER_TEAMS,
    variants: Sequence[str] | None = None,
    regret_preset: str | None = None,
    options: RunOptions | None = None,
) -> dict[str, Any]:
    """Run (or resume) the study into ``out``; write and return its summary.

    The summary returned also has ``run`` (this call's work, :class:`~.common.RunStats`).

    Args:
        out: The output directory (a bench per planner inside it).
        n_seeds: Paired seeds (>= 1).
        first_seed: The first evaluation seed.
        scenarios: The scenarios (default: :data:`PLANNER_SCENARIOS`).
        teams: The teams (default: ``regret`` and ``ev``; the path claims need ``regret``).
        variants: The planners compared with ``dp`` (default: all of
            :data:`PLANNER_VARIANTS`; ``dp`` is always run).
        regret_preset: The regret parameters (``None``: the default preset).
        options: How the benches run (:class:`~regret_search_env.experiments.options.RunOptions`:
            workers, backend, console, progress bars; ``None``: its defaults).

    Raises:
        ValueError: Naming the argument, for an unknown planner, scenario or team.
    """
    from regret_search_env.experiments.bench import BenchSpec
    from regret_search_env.experiments.studies.common import (
        RunStats,
        paired_effect,
        run_variants,
        write_study,
    )

    names = tuple(PLANNER_VARIANTS)
    chosen = names if variants is None else tuple(variants)
    if not chosen:
        raise fail("planners", chosen, "at least one of " + ", ".join(names))
    for v in chosen:
        check_choice("planner", v, names)
    chosen = tuple(v for v in names if v == "dp" or v in chosen)
    specs = {
        v: BenchSpec(
            scenarios=tuple(scenarios),
            teams=tuple(teams),
            n_seeds=n_seeds,
            first_seed=first_seed,
            regret_preset=regret_preset,
            overrides=PLANNER_VARIANTS[v][0],
        )
        for v in chosen
    }
    stats = RunStats()
    runs = run_variants(out, specs, options, stats=stats)
    metrics = [m for m, _ in PLANNER_METRICS]
    effects = {
        v: {
            s: {t: {m: paired_effect(runs[v], runs["dp"], s, t, m) for m in metrics} for t in teams}
            for s in scenarios
        }
        for v in chosen
        if v != "dp"
    }
    summary = {
        "study": "planners",
        "seeds": {"first": first_seed, "count": n_seeds, **EVALUATION_SEEDS.to_dict()},
        "regret_preset": regret_preset,
        "scenarios": list(scenarios),
        "teams": list(teams),
        "metrics": metrics,
        "variants": [
            {"name": v, "overrides": PLANNER_VARIANTS[v][0], "description": PLANNER_VARIANTS[v][1]}
            for v in chosen
        ],
        "effects": effects,
        "path_claims": {v: path_claims(runs[v]) for v in chosen},
    }
    write_study(out, summary, planners_table(summary), "planners")
    return {**summary, "run": stats.to_dict()}


def planners_table(summary: dict[str, Any]) -> str:
    """The study's ``table.md``: the planners, their effects against the DP, the path claims."""
    from regret_search_env.experiments.studies.common import format_interval, seeds_line

    labels = dict(PLANNER_METRICS)
    seeds = summary["seeds"]
    parts = [
        "# Path planners against the DP",
        "",
        seeds_line(seeds) + ": each effect is planner - dp, mean [95% interval]; "
        "(n.s.): the interval contains 0; 0 (identical): the same value on every seed. "
        "Costs are negative (a cost of -100 is 100 paid): a positive effect costs less.",
        "",
        "| planner | configuration | description |",
        "|---|---|---|",
    ]
    for v in summary["variants"]:
        conf = ", ".join(f"`{k}={val}`" for k, val in v["overrides"].items()) or "defaults"
        parts.append(f"| `{v['name']}` | {conf} | {v['description']} |")
    parts.append("")
    for scenario in summary["scenarios"]:
        parts += [
            f"## {scenario}",
            "",
            "| planner | team | " + " | ".join(labels[m] for m in summary["metrics"]) + " |",
            "|---|---|" + "---|" * len(summary["metrics"]),
        ]
        for v, by_scenario in summary["effects"].items():
            for team in summary["teams"]:
                cells = [
                    format_interval(by_scenario[scenario][team][m]) for m in summary["metrics"]
                ]
                parts.append(f"| `{v}` | {team} | " + " | ".join(cells) + " |")
        parts.append("")
    claims = summary["path_claims"]
    if any(claims.values()):
        parts += [
            "## The path claims (path_planning, regret team), per planner",
            "",
            "| planner | claim | outcome | detail |",
            "|---|---|---|---|",
        ]
        for v, found in claims.items():
            for c in found:
                parts.append(f"| `{v}` | {c['claim']} | {c['outcome']} | {c['detail']} |")
        parts.append("")
    return "\n".join(parts)
