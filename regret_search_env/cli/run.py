"""``regret-search run``: one episode of one team, its metrics as a table."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from rich.console import Console

from regret_search_env.cli.args import HelpLists, non_negative_int, profile_model
from regret_search_env.tables import FitTable


def add_parser(sub: Any, lists: HelpLists) -> None:
    """Add ``run`` to the sub-commands ``sub``."""
    scenarios = lists.scenarios
    teams = lists.teams
    orderings = lists.orderings
    presets = lists.presets
    fmt = lists.fmt
    run = sub.add_parser("run", help="one episode, its metrics as a table", **fmt)
    run.add_argument("--scenario", default="high_accuracy_low_cost", help=f"one of {scenarios}")
    run.add_argument("--team", default="regret", help=f"who decides: {teams}")
    run.add_argument(
        "--seed", type=non_negative_int, default=0, help="seed of the world, an integer >= 0"
    )
    run.add_argument("--ordering", default="paper", help=f"the station's ordering: {orderings}")
    run.add_argument(
        "--regret-preset", default=None, metavar="PRESET", help=f"regret parameters: {presets}"
    )
    run.add_argument(
        "--regret-profile",
        type=Path,
        default=None,
        metavar="PROFILE.json",
        help="a measured person's regret model (regret-search elicit) or the output of "
        "regret-search calibrate, instead of a preset (default: none)",
    )
    run.add_argument(
        "--render", choices=["ansi"], default=None, help="print the text view of every step"
    )
    run.add_argument(
        "--record",
        type=Path,
        default=None,
        metavar="FILE.gif",
        help="also write an animation of the episode (default: none)",
    )
    run.add_argument(
        "--json", action="store_true", help="print the metrics as one JSON object, no table"
    )
    run.add_argument(
        "--trust-policy-file",
        action="store_true",
        help="load a raw SB3 model.zip / RLlib checkpoint: EXECUTES CODE FROM THE FILE",
    )


def cmd_run(args: argparse.Namespace, console: Console) -> int:
    """``regret-search run``: one episode."""
    from regret_search_env.agents import make_team

    regret_model = profile_model(args)
    if args.record is not None:  # a bad path fails now, not after the episode
        from regret_search_env.figures.common import check_writable_file

        check_writable_file(args.record, "--record")
    env, agent = make_team(
        args.team,
        args.scenario,
        ordering=args.ordering,
        regret_preset=args.regret_preset,
        regret_model=regret_model,
        seed=args.seed,
        render_mode=args.render,
        trusted=args.trust_policy_file,
    )
    observations, _ = env.reset(seed=args.seed)
    agent.reset(args.seed)
    while env.agents:
        observations, *_ = env.step(agent.act(observations))
        if args.render == "ansi":
            console.print(env.render(), markup=False, highlight=False)
    metrics = env.metrics()
    if args.json:
        record = {"scenario": args.scenario, "team": args.team, "seed": args.seed}
        print(json.dumps({**record, "metrics": metrics}, indent=2))
    else:
        table = FitTable(f"{args.scenario}, team {args.team}, seed {args.seed}")
        table.add_column("metric")
        table.add_column("value")
        for name, value in metrics.items():
            table.add_row(name, f"{value:,.2f}")
        console.print(table)
    if args.record is not None:
        from regret_search_env.figures.gif import record_gif

        path = record_gif(
            args.scenario,
            args.team,
            args.seed,
            args.record,
            ordering=args.ordering,
            regret_preset=args.regret_preset,
            regret_model=regret_model,
            trusted=args.trust_policy_file,
            console=console,
        )
        console.print(f"animation written to {path}")
    return 0
