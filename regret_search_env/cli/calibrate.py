"""``regret-search calibrate``: search regret parameters under which the paper's claims hold."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from rich.console import Console

from regret_search_env.cli.args import HelpLists, int_at_least, non_negative_int, positive_int
from regret_search_env.tables import FitTable


def add_parser(sub: Any, lists: HelpLists) -> None:
    """Add ``calibrate`` to the sub-commands ``sub``."""
    fmt = lists.fmt
    cal = sub.add_parser(
        "calibrate",
        help="search regret parameters under which the paper's claims hold",
        description="Search the regret parameters (within the literature's ranges) for a set "
        "under which every claim of the paper holds with a clear margin, and write the result "
        "to --out. The shipped 'calibrated' preset is never changed: use the result with "
        "--regret-profile FILE.",
        **fmt,
    )
    cal.add_argument(
        "--candidates",
        type=positive_int,
        default=48,
        help="parameter sets drawn (a Latin hypercube), an integer >= 1",
    )
    cal.add_argument(
        "--refine",
        type=non_negative_int,
        default=16,
        help="local perturbations of the best candidate, an integer >= 0",
    )
    cal.add_argument(
        "--search-seeds",
        type=int_at_least(2),
        default=8,
        help="paired seeds that score each candidate, an integer >= 2 (a margin needs a variance)",
    )
    cal.add_argument(
        "--verify-seeds",
        type=int_at_least(2),
        default=30,
        help="fresh seeds that verify the winner, an integer >= 2",
    )
    cal.add_argument(
        "--seed", type=non_negative_int, default=0, help="seed of the search, an integer >= 0"
    )
    cal.add_argument(
        "--jobs",
        type=positive_int,
        default=None,
        help="worker processes, an integer >= 1 (default: the CPU cores)",
    )
    cal.add_argument(
        "--out",
        type=Path,
        default=Path("calibration.json"),
        help="where the result is written; never inside the installed package",
    )
    cal.add_argument(
        "--json", action="store_true", help="print the result as one JSON object, no tables"
    )


def cmd_calibrate(args: argparse.Namespace, console: Console) -> int:
    """``regret-search calibrate``: search the regret parameters (experiments.calibrate).

    The result goes to ``--out`` (``./calibration.json`` by default), never into the
    installed package: the shipped ``calibrated`` preset stays what it is. The path is
    checked before the (long) search starts.
    """
    from regret_search_env.experiments import calibrate

    out = calibrate.check_out(args.out)
    result = calibrate.calibrate(
        candidates=args.candidates,
        refine=args.refine,
        search_seeds=args.search_seeds,
        verify_seeds=args.verify_seeds,
        seed=args.seed,
        jobs=args.jobs,
        out=out,
        console=console,
    )
    if args.json:
        print(json.dumps({**result, "out": str(out)}, indent=2))
        return 0
    table = FitTable("Calibrated regret parameters")
    table.add_column("parameter")
    table.add_column("value")
    for k, v in result["params"].items():
        table.add_row(k, f"{v:g}")
    console.print(table)
    table = FitTable("Claim margins (t statistic of the paired difference, > 0 holds)")
    for col in ("claim", "search", "verification"):
        table.add_column(col)
    for k, v in result["verification"]["margins"].items():
        table.add_row(k, f"{result['search']['margins'][k]:.2f}", f"{v:.2f}")
    console.print(table)
    console.print(
        f"calibration written to {out}; use it with --regret-profile {out} "
        "(run, bench); the shipped 'calibrated' preset is unchanged",
        markup=False,
        highlight=False,
    )
    return 0
