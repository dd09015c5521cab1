"""The paper's comparison (``regret-search reproduce``), under both stop rules.

One bench per stop rule (docs/model.md section 6: ``"declared"``, the paper's, and
``"all_cells"``), each over the three scenarios of :data:`REPRODUCE_SCENARIOS` and the five
teams of :data:`REPRODUCE_TEAMS` on the same evaluation seeds (from 10,000:
:mod:`~regret_search_env.experiments.seeds`), so that every claim of docs/model.md section 9
is checked under each rule and the trivial teams stand beside the paper's two
(docs/model.md section 10). Output directory::

    OUT/declared/    a bench (runs.jsonl, summary.json, table.md, figures): resumable
    OUT/all_cells/   the same under the other stop rule
    OUT/summary.json the seeds, both benches' rows and claims, each claim's outcome under
                     each rule, and the rankings of the teams by mission cost
    OUT/table.md     the headline tables, the cost breakdowns, rankings and claims

A ranking orders the teams of a scenario by mean mission cost (best first) and gives, for
each, the paired difference to the team ranked just above it with its 95% interval
(:func:`rank_teams`): a ranking a reviewer can check, not one read off overlapping means.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from regret_search_env.experiments.bench import (
    TABLE_COLUMNS,
    BenchSpec,
    markdown_tables,
    run_benches,
)
from regret_search_env.experiments.claims import Interval
from regret_search_env.experiments.options import RunOptions
from regret_search_env.experiments.seeds import EVALUATION_SEEDS
from regret_search_env.experiments.studies.common import bench_runs
from regret_search_env.files import write_atomic

__all__ = [
    "COST_PARTS",
    "REPRODUCE_SCENARIOS",
    "REPRODUCE_TEAMS",
    "STOP_RULES",
    "rank_teams",
    "reproduction_tables",
    "run_reproduction",
]

#: Both paper scenarios and the path-planning one.
REPRODUCE_SCENARIOS = ("high_accuracy_low_cost", "low_accuracy_high_cost", "path_planning")
#: The paper's two teams and the three trivial ones (robots that never ask, always ask, ask
#: with probability 1/2; expected-value station).
REPRODUCE_TEAMS = ("regret", "ev", "never", "always", "random")
#: The stop rules every claim is checked under.
STOP_RULES = ("declared", "all_cells")
#: The parts of the mission cost (metric, label): what a ranking is explained by.
COST_PARTS: tuple[tuple[str, str], ...] = (
    ("cost_wrong", "wrong detections"),
    ("cost_missed", "unfound objects"),
    ("cost_human", "human services"),
    ("cost_travel", "travel"),
)


def run_reproduction(
    out: str | Path,
    n_seeds: int = 30,
    first_seed: int = EVALUATION_SEEDS.start,
    regret_preset: str | None = None,
    options: RunOptions | None = None,
) -> dict[str, Any]:
    """Run (or resume) the reproduction into ``out``; write and return its summary.

    Args:
        out: The output directory (one resumable bench per stop rule inside it).
        n_seeds: Paired seeds per team and scenario (>= 1).
        first_seed: The first evaluation seed (the seeds must all be evaluation seeds).
        regret_preset: The regret parameters (``None``: the default preset).
        options: How the benches run (workers, console, progress, engine; ``None``: the
            defaults). The backend is always local processes.

    Raises:
        ValueError: For a bad count or seed (naming it), or a problem with ``out``.
    """
    out = Path(out)
    options = RunOptions.of(options)
    console = options.console
    specs = {
        rule: BenchSpec(
            scenarios=REPRODUCE_SCENARIOS,
            teams=REPRODUCE_TEAMS,
            n_seeds=n_seeds,
            first_seed=first_seed,
            regret_preset=regret_preset,
            overrides={"stop_rule": rule},
        )
        for rule in STOP_RULES
    }  # validated before anything is written
    # One pool plays the episodes of both benches and draws their figures.
    summaries = run_benches(
        [(spec, out / rule) for rule, spec in specs.items()],
        jobs=options.jobs,
        console=console,
        progress=options.progress,
        engine=options.engine,
        labels=[f"stop rule {rule!r}" for rule in specs],
    )
    benches = dict(zip(specs, summaries, strict=True))
    rankings: dict[str, dict[str, list[dict[str, Any]]]] = {}
    for rule, spec in specs.items():
        runs = bench_runs(spec, out / rule)
        rankings[rule] = {s: rank_teams(runs, s) for s in spec.scenarios}
    summary = {
        "seeds": {"first": first_seed, "count": n_seeds, **EVALUATION_SEEDS.to_dict()},
        "teams": list(REPRODUCE_TEAMS),
        "stop_rules": benches,
        "claims": _claims_by_rule(benches),
        "rankings": rankings,
    }
    write_atomic(out / "summary.json", _json(summary))
    write_atomic(out / "table.md", reproduction_tables(summary))
    return summary


def _json(obj: Any) -> str:
    import json

    return json.dumps(obj, indent=2, allow_nan=False)


def _claims_by_rule(benches: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """Every claim once, with its outcome and detail under each stop rule."""
    merged: dict[tuple[str, str], dict[str, Any]] = {}
    for rule, summary in benches.items():
        for c in summary["claims"]:
            entry = merged.setdefault(
                (c["scenario"], c["claim"]),
                {"scenario": c["scenario"], "claim": c["claim"], "outcomes": {}, "details": {}},
            )
            entry["outcomes"][rule] = c.get("outcome", "holds" if c["holds"] else "not shown")
            entry["details"][rule] = c["detail"]
    for entry in merged.values():
        held = [rule for rule, o in entry["outcomes"].items() if o == "holds"]
        entry["holds_under"] = held
        entry["depends_on_stop_rule"] = 0 < len(held) < len(benches)
    return list(merged.values())


def rank_teams(
    runs: Sequence[dict[str, Any]], scenario: str, metric: str = "mission_cost"
) -> list[dict[str, Any]]:
    """The teams of ``scenario`` ordered by mean ``metric`` (higher is better: costs are <= 0).

    Each entry: ``{"team", "mean", "ci95", "vs_above": {"team", "mean", "ci95"} | None,
    "significant", "parts": {cost part: mean}, "dominant"}``. ``vs_above`` is the paired
    difference (this team - the team ranked just above) over the seeds both ran;
    ``significant`` is whether its 95% interval excludes 0 (the step down in the ranking is
    real); ``dominant`` is the cost part of :data:`COST_PARTS` with the largest magnitude.
    """
    by_team: dict[str, dict[int, dict[str, float]]] = {}
    for r in runs:
        if r["scenario"] == scenario:
            by_team.setdefault(r["team"], {}).setdefault(r["seed"], r["metrics"])
    means = {
        team: Interval.of([m[metric] for m in seeds.values()]) for team, seeds in by_team.items()
    }
    order = sorted(means, key=lambda t: (-means[t].mean, t))
    ranked: list[dict[str, Any]] = []
    for i, team in enumerate(order):
        seeds = by_team[team]
        parts = {
            name: Interval.of([m[name] for m in seeds.values()]).mean
            for name, _ in COST_PARTS
            if all(name in m for m in seeds.values())
        }
        entry: dict[str, Any] = {
            "team": team,
            **means[team].to_dict(),
            "vs_above": None,
            "significant": None,
            "parts": parts,
            "dominant": min(parts, key=lambda k: parts[k]) if parts else None,
        }
        if i:
            above = by_team[order[i - 1]]
            common = sorted(set(seeds) & set(above))
            diff = Interval.of([seeds[s][metric] - above[s][metric] for s in common])
            entry["vs_above"] = {"team": order[i - 1], **diff.to_dict()}
            entry["significant"] = bool(diff.n >= 2 and (diff.hi < 0 or diff.lo > 0))
        ranked.append(entry)
    return ranked


def _fmt(mean: float, lo: float, hi: float) -> str:
    return f"{mean:.1f} [{lo:.1f}, {hi:.1f}]"


def reproduction_tables(summary: dict[str, Any]) -> str:
    """The reproduction's ``table.md``: headline tables and rankings, then the claims.

    Per stop rule the headline table of each scenario and its ranking by mission cost, then
    every claim with its outcome under each stop rule.
    """
    seeds = summary["seeds"]
    parts = [
        "# The paper's comparison",
        "",
        f"Evaluation seeds {seeds['first']}..{seeds['first'] + seeds['count'] - 1} "
        f"({seeds['count']} paired seeds; no calibration or training world among them). "
        f"Columns: {', '.join(h for _, h in TABLE_COLUMNS)}; each a mean [95% interval].",
        "",
    ]
    labels = dict(COST_PARTS)
    for rule, bench in summary["stop_rules"].items():
        parts += [f"## Stop rule `{rule}`", "", markdown_tables(bench["rows"])]
        for scenario, ranking in summary["rankings"][rule].items():
            parts += [
                f"### {scenario}: ranking by mission cost (`{rule}`)",
                "",
                "| rank | team | mission cost | paired difference to the team above | "
                + " | ".join(labels[k] for k, _ in COST_PARTS)
                + " |",
                "|---|---|---|---|" + "---|" * len(COST_PARTS),
            ]
            for i, e in enumerate(ranking, start=1):
                above = e["vs_above"]
                step = (
                    "-"
                    if above is None
                    else f"vs {above['team']}: {_fmt(above['mean'], *above['ci95'])}"
                    + ("" if e["significant"] else " (not significant)")
                )
                cells = [f"{e['parts'].get(k, float('nan')):.1f}" for k, _ in COST_PARTS]
                parts.append(
                    f"| {i} | {e['team']} | {_fmt(e['mean'], *e['ci95'])} | {step} | "
                    + " | ".join(cells)
                    + " |"
                )
            parts.append("")
    parts += [
        "## Claims under each stop rule",
        "",
        "| scenario | claim | " + " | ".join(f"`{r}`" for r in summary["stop_rules"]) + " |",
        "|---|---|" + "---|" * len(summary["stop_rules"]),
    ]
    for c in summary["claims"]:
        cells = [c["outcomes"].get(r, "-") for r in summary["stop_rules"]]
        parts.append(f"| {c['scenario']} | {c['claim']} | " + " | ".join(cells) + " |")
    parts.append("")
    return "\n".join(parts)
