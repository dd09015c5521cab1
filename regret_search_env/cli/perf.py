"""``regret-search perf TARGET``: benchmarks that print figures (:mod:`regret_search_env.perf`)."""

from __future__ import annotations

import argparse
import importlib
import json
from typing import Any

from rich.console import Console

from regret_search_env.cli.args import HelpLists


def add_parser(sub: Any, lists: HelpLists) -> None:
    """Add ``perf`` and its targets to the sub-commands ``sub``."""
    fmt = lists.fmt
    perf = sub.add_parser("perf", help="performance benchmarks that print figures", **fmt)
    perf_sub = perf.add_subparsers(dest="target", required=True, metavar="TARGET")
    targets = (
        ("station", "speed and optimality of the line orderings", "short timings"),
        ("env", "robot-steps per second against the API floor", "short episodes"),
        ("planner", "DP kernel against the numpy reference", "short runs"),
        ("scaling", "step time against robots and region size", "small configurations"),
        ("vector", "the batched simulator against the environment", "small batches"),
    )
    for name, about, quick in targets:
        target = perf_sub.add_parser(name, help=about, description=about, **fmt)
        target.add_argument("--json", action="store_true", help="print one JSON object, no table")
        target.add_argument("--quick", action="store_true", help=f"{quick} (for tests)")


def cmd_perf(args: argparse.Namespace, console: Console) -> int:
    """``regret-search perf TARGET``: the target measures (``measure(quick=)``), then prints."""
    perf = importlib.import_module(f"regret_search_env.perf.{args.target}")
    results = perf.measure(quick=args.quick)
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        perf.report(results, console)
    return 0
