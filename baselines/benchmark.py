"""The analytic teams (and, if given, a trained policy) on paired seeds, with paired 95% intervals.

Run from the repository root (the package installed, or ``PYTHONPATH=.``)::

    python baselines/benchmark.py                       # regret, ev, always, never, random
    python baselines/benchmark.py --policy runs/ppo     # ... and a policy you trained
    python baselines/benchmark.py --scenario low_accuracy_high_cost --seeds 10

It prints, per scenario, one row per team: the mean of each headline metric over the
seeds with its 95% Student-t interval, and the *paired* difference of the mission cost to
the reference team (``--reference``, default ``ev``) with its 95% interval. The mission cost
charges ``c_w`` for every object left unfound when the episode ends, so a team that stops
early is not rewarded for it (docs/model.md section 3). Paired means per seed: every team
plays the very same worlds (the evaluation seeds ``10,000 .. 10,000 + N - 1``, which no
calibration or training saw), so the difference of two teams is taken seed by seed, which
removes the variance the worlds share. A difference whose interval excludes 0 is marked
``*``.

Everything goes through the package's public API: :class:`BenchSpec` and
:func:`run_bench` of :mod:`regret_search_env.experiments.bench` play the episodes (in
worker processes, resumable: ``--out`` keeps ``runs.jsonl``; run again to add seeds) and
:mod:`regret_search_env.experiments.claims` computes the intervals. ``regret-search bench``
is the same benchmark with its figures and the paper's claims.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from regret_search_env.experiments.bench import BenchSpec, load_runs, run_bench
from regret_search_env.experiments.claims import Interval, metric_range, paired_difference

#: The metrics of the table: (key in an episode's metrics, heading).
METRICS = (
    ("objects_found_pct", "objects found (%)"),
    ("human_services", "human services"),
    ("mission_cost", "mission cost"),
)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The script's options (small values make a quick run: ``--seeds 2 --max-steps 12``)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--scenario", default="high_accuracy_low_cost", help="scenario name(s), comma-separated"
    )
    parser.add_argument(
        "--teams", default="regret,ev,always,never,random", help="analytic teams, comma-separated"
    )
    parser.add_argument(
        "--policy",
        type=Path,
        default=None,
        help="a trained policy's directory (plays as learned:PATH)",
    )
    parser.add_argument(
        "--reference", default="ev", help="the team every other team is paired against"
    )
    parser.add_argument("--seeds", type=int, default=30, help="how many paired seeds")
    parser.add_argument(
        "--max-steps", type=int, default=None, help="cut every episode after this many steps"
    )
    parser.add_argument(
        "--jobs", type=int, default=None, help="worker processes (default: the CPUs)"
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="results directory (default: a temporary one)"
    )
    return parser.parse_args(argv)


def fmt(interval: Interval) -> str:
    """``mean [lo, hi]`` of an interval."""
    return f"{interval.mean:9.2f} [{interval.lo:9.2f}, {interval.hi:9.2f}]"


def main(argv: list[str] | None = None) -> int:
    """Play the teams on paired seeds and print the table."""
    args = parse_args(argv)
    teams = [t.strip() for t in args.teams.split(",") if t.strip()]
    if args.policy is not None:
        teams.append(f"learned:{args.policy}")
    if args.reference not in teams:
        teams.insert(0, args.reference)
    scenarios = tuple(s.strip() for s in args.scenario.split(",") if s.strip())

    # 1. Every team plays the same evaluation seeds of every scenario (the same worlds).
    overrides = {} if args.max_steps is None else {"max_steps": args.max_steps}
    spec = BenchSpec(
        scenarios=scenarios, teams=tuple(teams), n_seeds=args.seeds, overrides=overrides
    )
    with tempfile.TemporaryDirectory() as scratch:
        out = args.out or Path(scratch) / "bench"
        run_bench(spec, out, jobs=args.jobs, progress=False)
        runs = load_runs(out / "runs.jsonl")

    # 2. Per team: the mean of each metric with its 95% interval, and the paired difference.
    for scenario in scenarios:
        print(f"\n{scenario}: {args.seeds} paired seeds, mean [95% interval]")
        header = "".join(f"{h:>33}" for _, h in METRICS)
        print(f"{'team':<28}{header}   mission cost - {args.reference} (paired)")
        for team in teams:
            mine = [r for r in runs if r["scenario"] == scenario and r["team"] == team]
            cells = "".join(
                f"{fmt(Interval.of([r['metrics'][m] for r in mine], metric_range(m))):>33}"
                for m, _ in METRICS
            )
            diff = paired_difference(runs, scenario, "mission_cost", a=team, b=args.reference)
            if team == args.reference or diff is None:
                paired = "-"
            else:
                shown = diff.n >= 2 and (diff.lo > 0 or diff.hi < 0)
                paired = fmt(diff) + (" *" if shown else "")
            print(f"{team:<28}{cells}   {paired}")
    print(f"\n* the paired 95% interval excludes 0 (over {args.seeds} seeds)")
    return 0


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except ValueError as err:  # a bad option: one line naming it, no traceback
        raise SystemExit(f"{Path(__file__).name}: error: {err}") from None
