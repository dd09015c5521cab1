"""The ``regret-search`` command line.

Sub-commands (``regret-search COMMAND --help`` for each):

``perf station``
    Speed and optimality of the station's orderings.
``perf env``
    Robot-steps per second of every scenario and team against the PettingZoo API floor.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser of ``regret-search``."""
    parser = argparse.ArgumentParser(
        prog="regret-search",
        description="Human-multi-robot search with a regret model of human emotion.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    perf = sub.add_parser("perf", help="performance benchmarks that print figures")
    perf_sub = perf.add_subparsers(dest="target", required=True)
    station = perf_sub.add_parser("station", help="speed and optimality of the line orderings")
    station.add_argument("--json", action="store_true", help="print one JSON object")
    station.add_argument("--quick", action="store_true", help="short timings (for tests)")
    env = perf_sub.add_parser("env", help="robot-steps per second against the API floor")
    env.add_argument("--json", action="store_true", help="print one JSON object")
    env.add_argument("--quick", action="store_true", help="short episodes (for tests)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``regret-search`` with ``argv`` (default: the process arguments)."""
    args = build_parser().parse_args(argv)
    if args.command == "perf" and args.target == "station":
        from baselines import perf_station

        perf_station.main(as_json=args.json, quick=args.quick)
    elif args.command == "perf" and args.target == "env":
        from baselines import perf_env

        perf_env.main(as_json=args.json, quick=args.quick)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
