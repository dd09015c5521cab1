"""The ``factorial`` study: robots {regret, ev} x station {regret, ev}, and who makes each claim.

The paper's regret team differs from the expected-value team twice over: its robots decide
whether to ask for the human with the regret model, and its station orders the line with it
(docs/model.md sections 4 and 5). The study plays the 2 x 2 design on the same evaluation
seeds, in both paper scenarios:

==================  ==========  ==========
team                robots      station
==================  ==========  ==========
``ev``              ev          ev
``regret_robots``   regret      ev
``regret_station``  ev          regret
``regret``          regret      regret
==================  ==========  ==========

Per seed (the same world for the four teams), with ``y[robots, station]``:

* robots' main effect ``((y[r, r] + y[r, e]) - (y[e, r] + y[e, e])) / 2``;
* station's main effect ``((y[r, r] + y[e, r]) - (y[r, e] + y[e, e])) / 2``;
* interaction ``y[r, r] - y[r, e] - y[e, r] + y[e, e]`` (how much more the regret station
  changes things with regret robots than with ev robots);

each with its paired 95% interval. The two main effects add up to the paper's comparison,
regret - ev, exactly. A paper claim (:data:`~regret_search_env.experiments.claims.PAPER_CLAIMS`)
is *produced* by a factor whose main effect has the claimed sign and is significant
(:func:`attribute`): ``"robots"``, ``"station"``, ``"both"``; ``"interaction"`` when neither
main effect is but the interaction is (with the claimed sign); ``"neither"`` otherwise.

Output (``regret-search study factorial --out DIR``)::

    DIR/teams/          the bench of the four teams (resumable)
    DIR/summary.json    the effects per scenario and metric, the claims' attribution
    DIR/table.md        the same as tables
    DIR/factorial.png   the four teams per scenario, one panel per metric (95% CIs)
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from regret_search_env._validation import check_choice, fail
from regret_search_env.experiments.options import RunOptions
from regret_search_env.experiments.seeds import EVALUATION_SEEDS

__all__ = [
    "FACTORIAL_SCENARIOS",
    "FACTORIAL_TEAMS",
    "FACTORS",
    "attribute",
    "factorial_effects",
    "factorial_table",
    "run_factorial",
]

#: The four teams: name -> (robots' model, station's model).
FACTORIAL_TEAMS: dict[str, tuple[str, str]] = {
    "ev": ("ev", "ev"),
    "regret_robots": ("regret", "ev"),
    "regret_station": ("ev", "regret"),
    "regret": ("regret", "regret"),
}
#: The contrasts, as weights of the teams' per-seed values.
FACTORS: dict[str, dict[str, float]] = {
    "robots": {"regret": 0.5, "regret_robots": 0.5, "regret_station": -0.5, "ev": -0.5},
    "station": {"regret": 0.5, "regret_station": 0.5, "regret_robots": -0.5, "ev": -0.5},
    "interaction": {"regret": 1.0, "regret_robots": -1.0, "regret_station": -1.0, "ev": 1.0},
    "total": {"regret": 1.0, "ev": -1.0},
}
#: The paper scenarios.
FACTORIAL_SCENARIOS = ("high_accuracy_low_cost", "low_accuracy_high_cost")


def factorial_effects(
    runs: Sequence[dict[str, Any]], scenarios: Sequence[str], metrics: Sequence[str]
) -> dict[str, dict[str, dict[str, Any]]]:
    """``{scenario: {metric: {factor: effect}}}`` for every factor of :data:`FACTORS`.

    Each effect is :func:`~regret_search_env.experiments.studies.common.paired_contrast`'s
    (``None`` without a seed the four teams share).
    """
    from regret_search_env.experiments.studies.common import paired_contrast

    return {
        s: {m: {f: paired_contrast(runs, s, m, w) for f, w in FACTORS.items()} for m in metrics}
        for s in scenarios
    }


def _has_sign(effect: dict[str, Any] | None, sign: int) -> bool:
    """Whether ``effect`` is significant with the sign ``sign``."""
    if effect is None or not effect["significant"]:
        return False
    lo, hi = effect["ci95"]
    return lo > 0 if sign > 0 else hi < 0


def attribute(effects: dict[str, dict[str, Any] | None], sign: int) -> str:
    """Which factor produces an effect of sign ``sign``, given one metric's factor effects.

    Returns ``"robots"`` or ``"station"`` when that main effect alone has the sign and is
    significant, ``"both"`` when both have, ``"interaction"`` when neither main effect has
    but the interaction has, and ``"neither"`` otherwise.
    """
    robots, station = _has_sign(effects["robots"], sign), _has_sign(effects["station"], sign)
    if robots and station:
        return "both"
    if robots or station:
        return "robots" if robots else "station"
    return "interaction" if _has_sign(effects["interaction"], sign) else "neither"


def run_factorial(
    out: str | Path,
    n_seeds: int = 100,
    first_seed: int = EVALUATION_SEEDS.start,
    scenarios: Sequence[str] = FACTORIAL_SCENARIOS,
    regret_preset: str | None = None,
    options: RunOptions | None = None,
) -> dict[str, Any]:
    """Run (or resume) the study into ``out``; write and return its summary.

    The summary returned also has ``run``: this call's work (:class:`~.common.RunStats`);
    the file does not, so that a resumed study writes the same file.

    Args:
        out: The output directory (the bench ``teams`` inside it).
        n_seeds: Paired seeds (>= 1).
        first_seed: The first evaluation seed.
        scenarios: The scenarios (default: both paper scenarios).
        regret_preset: The regret parameters of the regret side (``None``: the default).
        options: How the benches run (:class:`~regret_search_env.experiments.options.RunOptions`:
            workers, backend, console, progress bars; ``None``: its defaults).

    Raises:
        ValueError: Naming the argument, for an unknown scenario or a bad seed.
    """
    from regret_search_env.env.config import SCENARIOS
    from regret_search_env.experiments.bench import BenchSpec
    from regret_search_env.experiments.claims import (
        PAPER_CLAIMS,
        outcome,
        paired_difference,
        summarise,
    )
    from regret_search_env.experiments.studies.common import (
        STUDY_METRICS,
        RunStats,
        run_variants,
        write_study,
    )

    scenarios = tuple(scenarios)
    if not scenarios:
        raise fail("scenario", scenarios, "at least one of " + ", ".join(SCENARIOS))
    for s in scenarios:
        check_choice("scenario", s, tuple(SCENARIOS))
        if SCENARIOS[s].n_robots < 2:
            raise fail("scenario", s, "a scenario with a station (several robots)")
    spec = BenchSpec(
        scenarios=scenarios,
        teams=tuple(FACTORIAL_TEAMS),
        n_seeds=n_seeds,
        first_seed=first_seed,
        regret_preset=regret_preset,
    )
    stats = RunStats()
    runs = run_variants(out, {"teams": spec}, options, stats=stats)["teams"]
    metrics = [m for m, _ in STUDY_METRICS]
    effects = factorial_effects(runs, scenarios, metrics)
    claims = []
    for s in scenarios:
        for metric, sign, wording in PAPER_CLAIMS.get(s, []):
            diff = paired_difference(runs, s, metric)
            claims.append(
                {
                    "scenario": s,
                    "metric": metric,
                    "sign": sign,
                    "claim": wording,
                    "outcome": None if diff is None else outcome(diff, sign),
                    "produced_by": attribute(effects[s][metric], sign),
                }
            )
    summary = {
        "study": "factorial",
        "seeds": {"first": first_seed, "count": n_seeds, **EVALUATION_SEEDS.to_dict()},
        "regret_preset": regret_preset,
        "scenarios": list(scenarios),
        "teams": {t: {"robots": r, "station": st} for t, (r, st) in FACTORIAL_TEAMS.items()},
        "metrics": metrics,
        "rows": summarise(runs),
        "effects": effects,
        "claims": claims,
    }
    write_study(out, summary, factorial_table(summary), "factorial")
    return {**summary, "run": stats.to_dict()}


def factorial_table(summary: dict[str, Any]) -> str:
    """The study's ``table.md``: the teams, the factors' effects and the claims."""
    from regret_search_env.experiments.studies.common import (
        STUDY_METRICS,
        format_interval,
        seeds_line,
    )

    labels = dict(STUDY_METRICS)
    seeds = summary["seeds"]
    parts = [
        "# Robots x station: which factor produces each effect",
        "",
        seeds_line(seeds) + "; mean [95% interval], (n.s.): the interval contains 0.",
        "Main effects average over the other factor (robots + station = total, regret - ev);",
        "the interaction is regret - regret_robots - regret_station + ev.",
        "",
        "| team | robots | station |",
        "|---|---|---|",
    ]
    for team, sides in summary["teams"].items():
        parts.append(f"| `{team}` | {sides['robots']} | {sides['station']} |")
    parts.append("")
    for scenario in summary["scenarios"]:
        parts += [
            f"## {scenario}",
            "",
            "| effect | " + " | ".join(labels[m] for m in summary["metrics"]) + " |",
            "|---|" + "---|" * len(summary["metrics"]),
        ]
        for factor in FACTORS:
            cells = [
                format_interval(summary["effects"][scenario][m][factor]) for m in summary["metrics"]
            ]
            parts.append(f"| {factor} | " + " | ".join(cells) + " |")
        parts.append("")
    parts += [
        "## The paper's claims (regret vs ev) and the factor that produces them",
        "",
        "| scenario | claim | outcome | produced by |",
        "|---|---|---|---|",
    ]
    for c in summary["claims"]:
        parts.append(f"| {c['scenario']} | {c['claim']} | {c['outcome']} | {c['produced_by']} |")
    parts.append("")
    return "\n".join(parts)
