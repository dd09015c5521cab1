"""``regret-search bench`` and ``reproduce``: teams over paired worlds, tables and claims."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from rich.console import Console

from regret_search_env.cli.args import (
    HelpLists,
    add_decision_options,
    add_seeds,
    add_workers,
    csv_list,
    profile_model,
)
from regret_search_env.tables import FitTable, fmt_interval


def add_parsers(sub: Any, lists: HelpLists) -> None:
    """Add ``bench`` and ``reproduce`` to the sub-commands ``sub``."""
    scenarios = lists.scenarios
    teams = lists.teams
    presets = lists.presets
    fmt = lists.fmt
    bench = sub.add_parser("bench", help="compare teams over paired worlds (resumable)", **fmt)
    bench.add_argument(
        "--scenario",
        type=csv_list,
        default="high_accuracy_low_cost",
        metavar="S[,S...]",
        help=f"comma-separated scenarios: {scenarios}",
    )
    bench.add_argument(
        "--teams", type=csv_list, default="regret,ev", metavar="T[,T...]", help=f"teams: {teams}"
    )
    add_seeds(bench)
    add_workers(bench)
    add_decision_options(bench, lists)
    bench.add_argument(
        "--out", type=Path, required=True, help="directory of the results (required; resumed)"
    )
    bench.add_argument(
        "--json", action="store_true", help="print the summary as one JSON object, no tables"
    )
    bench.add_argument(
        "--trust-policy-file",
        action="store_true",
        help="load a raw SB3 model.zip / RLlib checkpoint: EXECUTES CODE FROM THE FILE",
    )

    rep = sub.add_parser(
        "reproduce", help="the paper's comparison, tables, claims and plots", **fmt
    )
    add_seeds(rep)
    rep.add_argument(
        "--out", type=Path, default=Path("results/reproduce"), help="directory of the results"
    )
    add_workers(rep, backend=False)
    rep.add_argument(
        "--regret-preset", default=None, metavar="PRESET", help=f"regret parameters: {presets}"
    )
    rep.add_argument(
        "--json", action="store_true", help="print the summary as one JSON object, no tables"
    )


def cmd_bench(args: argparse.Namespace, console: Console) -> int:
    """``regret-search bench``."""
    from regret_search_env.experiments.bench import BenchSpec, run_bench

    model = profile_model(args)
    spec = BenchSpec(
        scenarios=args.scenario,
        teams=args.teams,
        n_seeds=args.seeds,
        first_seed=args.first_seed,
        ordering=args.ordering,
        regret_preset=args.regret_preset,
        regret_params=None if model is None else model.params(),
        trust_policy_files=args.trust_policy_file,
    )
    summary = run_bench(
        spec,
        args.out,
        jobs=args.jobs,
        backend=args.backend,
        ray_address=args.ray_address,
        console=console,
        engine=args.engine,
    )
    if args.json:
        print(json.dumps({**summary, "out": str(args.out)}, indent=2))
    else:
        print_summary(summary, args.out, console)
    return 0


def cmd_reproduce(args: argparse.Namespace, console: Console) -> int:
    """``regret-search reproduce``: the paper's comparison, every claim under both stop rules."""
    from regret_search_env.experiments.options import RunOptions
    from regret_search_env.experiments.reproduce import run_reproduction

    start = time.perf_counter()
    summary = run_reproduction(
        args.out,
        n_seeds=args.seeds,
        first_seed=args.first_seed,
        regret_preset=args.regret_preset,
        options=RunOptions(jobs=args.jobs, console=console, engine=args.engine),
    )
    claims = summary["claims"]
    seconds = time.perf_counter() - start
    held = {rule: sum(rule in c["holds_under"] for c in claims) for rule in summary["stop_rules"]}
    if args.json:
        extra = {"out": str(args.out), "claims_held": held, "seconds": seconds}
        print(json.dumps({**summary, **extra}, indent=2))
        return 0
    for rule, bench in summary["stop_rules"].items():
        console.rule(f"stop rule {rule!r}")
        print_summary({**bench, "claims": []}, args.out / rule, console)
        for scenario, ranking in summary["rankings"][rule].items():
            console.print(ranking_table(scenario, rule, ranking))
    console.print(claims_table(summary))
    console.print(
        "; ".join(f"{held[r]} of {len(claims)} claims hold under {r!r}" for r in held)
        + f"; results in {args.out}/ (summary.json, table.md, one bench per stop rule); "
        f"finished in {seconds:.1f} s"
    )
    return 0


def ranking_table(scenario: str, rule: str, ranking: list[dict[str, Any]]) -> FitTable:
    """The teams of ``scenario`` by mission cost (experiments.reproduce.rank_teams)."""
    from regret_search_env.experiments.reproduce import COST_PARTS

    table = FitTable(
        f"{scenario}, stop rule {rule!r}: teams by mission cost (mean [95% CI]; paired "
        "difference to the team above)",
        transposed_label="rank",
    )
    for heading in ("rank", "team", "mission cost", "vs the team above"):
        table.add_column(heading)
    for _, label in COST_PARTS:
        table.add_column(label)
    for i, e in enumerate(ranking, start=1):
        above = e["vs_above"]
        step = (
            "-"
            if above is None
            else fmt_interval(above["mean"], *above["ci95"])
            + ("" if e["significant"] else " (n.s.)")
        )
        parts = [f"{e['parts'].get(k, float('nan')):.1f}" for k, _ in COST_PARTS]
        table.add_row(str(i), e["team"], fmt_interval(e["mean"], *e["ci95"]), step, *parts)
    return table


def claims_table(summary: dict[str, Any]) -> FitTable:
    """Every claim of docs/model.md section 9 with its outcome under each stop rule."""
    rules = list(summary["stop_rules"])
    table = FitTable("Claims of the paper (docs/model.md section 9): regret team vs ev team")
    table.add_column("scenario")
    table.add_column("claim", wrap=True)
    for rule in rules:
        table.add_column(rule, justify="left")
    for c in summary["claims"]:
        table.add_row(c["scenario"], c["claim"], *(c["outcomes"].get(r, "-") for r in rules))
    return table


def print_summary(summary: dict[str, Any], out: Path, console: Console) -> None:
    """Print the tables of ``table.md``, the claims with their outcome, and the warnings.

    A claim's outcome is ``holds``, ``reversed`` or ``not significant at n = N``
    (:func:`regret_search_env.experiments.claims.outcome`); tables and claims over fewer than
    :data:`regret_search_env.experiments.claims.MIN_CLAIM_SEEDS` seeds are flagged.
    """
    from regret_search_env.experiments.bench import TABLE_COLUMNS, small_seeds_note
    from regret_search_env.experiments.claims import MIN_CLAIM_SEEDS

    for scenario in dict.fromkeys(r["scenario"] for r in summary["rows"]):
        rows = [r for r in summary["rows"] if r["scenario"] == scenario]
        n = rows[0]["n_seeds"]
        table = FitTable(
            f"{scenario} ({n} paired seeds, mean [95% CI])",
            caption=small_seeds_note(n) if n < MIN_CLAIM_SEEDS else None,
            transposed_label="metric",
        )
        table.add_column("team")
        for _, heading in TABLE_COLUMNS:
            table.add_column(heading)
        for r in rows:
            cells = []
            for metric, _ in TABLE_COLUMNS:
                s = r["metrics"][metric]
                cells.append(fmt_interval(s["mean"], *s["ci95"]))
            table.add_row(r["team"], *cells)
        console.print(table)
    if summary["claims"]:
        table = FitTable("Claims of the paper (docs/model.md section 9): regret team vs ev team")
        table.add_column("scenario")
        table.add_column("claim", wrap=True)
        table.add_column("outcome", justify="left")
        table.add_column("paired difference [95% CI]", wrap=True)
        for c in summary["claims"]:
            result = c.get("outcome", "holds" if c["holds"] else "not shown")
            table.add_row(
                c["scenario"], c["claim"], result + ("*" if c.get("warning") else ""), c["detail"]
            )
        console.print(table)
        for warning in summary.get("warnings", []):
            console.print(f"* warning: {warning}")
    for scenario, trend in summary.get("fatigue", {}).items():
        console.print(fatigue_table(scenario, trend))
    console.print(f"results in {out}/ (runs.jsonl, summary.json, table.md, *.png)")


def fatigue_table(scenario: str, trend: dict[str, Any]) -> FitTable:
    """Early against late quarter of the episodes with a tiring human (experiments.fatigue)."""
    table = FitTable(
        f"{scenario}: a tiring human, first vs last quarter of each episode "
        "(mean [95% CI] over seeds)",
        transposed_label="team, quarter",
    )
    table.add_column("measure")
    columns = []
    for team, t in trend["teams"].items():
        for when in ("early", "late"):
            columns.append((f"{team} {when}", t[when]))
    for when in ("early", "late"):
        columns.append((f"regret - ev {when}", trend["regret_minus_ev"][when]))
    for heading, _ in columns:
        table.add_column(heading)
    labels = {
        "fatigue": "fatigue f",
        "request_share": "share asking the human",
        "line": "line length",
        "averse_share": "regret model asks, EV not",
        "seeking_share": "EV asks, regret model not",
    }
    for measure, label in labels.items():
        cells = []
        for _, values in columns:
            stat = values.get(measure) if values else None
            cells.append(
                "-"
                if stat is None
                else f"{stat['mean']:.3f} [{stat['ci95'][0]:.3f}, {stat['ci95'][1]:.3f}]"
            )
        table.add_row(label, *cells)
    return table
