"""The ``regret-search`` command line.

Sub-commands (``regret-search COMMAND --help`` for each):

``run``
    One episode of one team; its metrics as a table (``--render ansi``, ``--record F.gif``).
``bench``
    Many teams over many paired worlds, resumable, with summary, tables, claims and plots.
``reproduce``
    The paper's comparison: both paper scenarios and ``path_planning``, regret against
    expected value, with every claim of SPEC section 9 checked. The README's main job.
``calibrate``
    Derive the ``calibrated`` regret preset by a search under the literature's ranges.
``train``
    Train one policy shared by all robots: PPO or DQN with Stable-Baselines3 and SuperSuit,
    or PPO with RLlib (``--backend rllib``, locally or on a Ray cluster).
``elicit``
    Measure a person: a resumable questionnaire of sure-versus-risky choices, fitted into a
    regret profile (``--out PROFILE.json``).
``perf station`` / ``perf env`` / ``perf planner`` / ``perf scaling``
    Benchmarks that print figures: the station's orderings; the environment's speed; the
    DP kernel against its numpy reference; step time against robots and region size.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

REPRODUCE_SCENARIOS = ("high_accuracy_low_cost", "low_accuracy_high_cost", "path_planning")


def _csv(value: str) -> tuple[str, ...]:
    return tuple(v.strip() for v in value.split(",") if v.strip())


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser of ``regret-search``."""
    parser = argparse.ArgumentParser(
        prog="regret-search",
        description="Human-multi-robot search with a regret model of human emotion.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="one episode, its metrics as a table")
    run.add_argument("--scenario", default="high_accuracy_low_cost")
    run.add_argument(
        "--team", default="regret", help="regret, ev, always, never, random, ppo, learned:PATH"
    )
    run.add_argument("--seed", type=int, default=0)
    run.add_argument("--ordering", default="paper")
    run.add_argument("--regret-preset", default=None)
    run.add_argument(
        "--regret-profile",
        type=Path,
        default=None,
        metavar="PROFILE.json",
        help="a measured person's regret model (regret-search elicit)",
    )
    run.add_argument("--render", choices=["ansi"], default=None, help="print the text view")
    run.add_argument("--record", type=Path, default=None, metavar="FILE.gif")

    bench = sub.add_parser("bench", help="compare teams over paired worlds (resumable)")
    bench.add_argument(
        "--scenario", type=_csv, default=("high_accuracy_low_cost",), help="S[,S...]"
    )
    bench.add_argument("--teams", type=_csv, default=("regret", "ev"), help="T[,T...]")
    bench.add_argument("--seeds", type=int, default=30)
    bench.add_argument("--jobs", type=int, default=None, help="worker processes (default: cores)")
    bench.add_argument("--backend", choices=["process", "ray"], default="process")
    bench.add_argument("--ray-address", default=None)
    bench.add_argument("--ordering", default="paper")
    bench.add_argument("--regret-preset", default=None)
    bench.add_argument(
        "--regret-profile",
        type=Path,
        default=None,
        metavar="PROFILE.json",
        help="a measured person's regret model (regret-search elicit)",
    )
    bench.add_argument("--out", type=Path, required=True)

    rep = sub.add_parser("reproduce", help="the paper's comparison, tables, claims and plots")
    rep.add_argument("--seeds", type=int, default=30)
    rep.add_argument("--out", type=Path, default=Path("results/reproduce"))
    rep.add_argument("--jobs", type=int, default=None)
    rep.add_argument("--regret-preset", default=None)

    cal = sub.add_parser("calibrate", help="derive the calibrated regret preset (SPEC 4)")
    cal.add_argument("--candidates", type=int, default=48)
    cal.add_argument("--refine", type=int, default=16)
    cal.add_argument("--search-seeds", type=int, default=8)
    cal.add_argument("--verify-seeds", type=int, default=30)
    cal.add_argument("--seed", type=int, default=0)
    cal.add_argument("--jobs", type=int, default=None)
    cal.add_argument("--out", type=Path, default=None, help="default: beside the preset")

    tr = sub.add_parser("train", help="train one policy shared by all robots (SB3 or RLlib)")
    tr.add_argument("--backend", choices=["sb3", "rllib"], default="sb3")
    tr.add_argument("--algo", choices=["ppo", "dqn"], default="ppo", help="dqn: sb3 only")
    tr.add_argument("--scenario", default="high_accuracy_low_cost")
    tr.add_argument("--station", choices=["regret", "ev"], default="regret")
    tr.add_argument("--timesteps", type=int, default=500_000, help="robot-steps")
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("--out", type=Path, required=True, help="directory for the model")
    tr.add_argument("--reward", choices=["team", "own"], default="team")
    tr.add_argument("--ordering", default="paper")
    tr.add_argument("--regret-preset", default=None)
    tr.add_argument("--n-envs", type=int, default=8, help="sb3: env copies")
    tr.add_argument("--num-cpus", type=int, default=0, help="sb3: processes stepping them")
    tr.add_argument("--checkpoint-freq", type=int, default=100_000, help="sb3: robot-steps")
    tr.add_argument("--tensorboard", type=Path, default=None, metavar="DIR", help="sb3 logs")
    tr.add_argument("--no-progress", action="store_true", help="sb3: no progress bar")
    tr.add_argument("--ray-address", default=None, help="rllib: an existing Ray cluster")
    tr.add_argument("--num-env-runners", type=int, default=0, help="rllib: sampling workers")
    tr.add_argument("--checkpoint-every", type=int, default=10, help="rllib: iterations")

    eli = sub.add_parser("elicit", help="measure a person's regret model (a questionnaire)")
    eli.add_argument("--out", type=Path, required=True, metavar="PROFILE.json")
    eli.add_argument("--weight", choices=["affine", "prelec"], default="affine")
    eli.add_argument("--steps", type=int, default=4, help="bisection questions per block")
    eli.add_argument(
        "--intervals", choices=["profile", "bootstrap", "parametric"], default="profile"
    )
    eli.add_argument("--n-boot", type=int, default=40, help="bootstrap replicates")
    eli.add_argument("--seed", type=int, default=0, help="seed of the fit")
    eli.add_argument("--restart", action="store_true", help="discard saved answers, start anew")

    perf = sub.add_parser("perf", help="performance benchmarks that print figures")
    perf_sub = perf.add_subparsers(dest="target", required=True)
    station = perf_sub.add_parser("station", help="speed and optimality of the line orderings")
    station.add_argument("--json", action="store_true", help="print one JSON object")
    station.add_argument("--quick", action="store_true", help="short timings (for tests)")
    env = perf_sub.add_parser("env", help="robot-steps per second against the API floor")
    env.add_argument("--json", action="store_true", help="print one JSON object")
    env.add_argument("--quick", action="store_true", help="short episodes (for tests)")
    planner = perf_sub.add_parser("planner", help="DP kernel against the numpy reference")
    planner.add_argument("--json", action="store_true", help="print one JSON object")
    planner.add_argument("--quick", action="store_true", help="short runs (for tests)")
    scaling = perf_sub.add_parser("scaling", help="step time against robots and region size")
    scaling.add_argument("--json", action="store_true", help="print one JSON object")
    scaling.add_argument("--quick", action="store_true", help="small configurations (for tests)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``regret-search`` with ``argv`` (default: the process arguments)."""
    args = build_parser().parse_args(argv)
    console = Console(width=150)
    if args.command == "run":
        return cmd_run(args, console)
    if args.command == "bench":
        return cmd_bench(args, console)
    if args.command == "reproduce":
        return cmd_reproduce(args, console)
    if args.command == "calibrate":
        return cmd_calibrate(args, console)
    if args.command == "train":
        if args.backend == "rllib":
            from baselines.train_rllib import cli_main
        else:
            from baselines.train import cli_main
        return cli_main(args, console)
    if args.command == "elicit":
        from baselines import elicit

        return elicit.main(args)
    # perf targets: each module measures (``measure(quick=)``) and prints (``report``).
    import importlib
    import json

    perf = importlib.import_module(f"baselines.perf_{args.target}")
    results = perf.measure(quick=args.quick)
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        perf.report(results)
    return 0


def cmd_run(args: argparse.Namespace, console: Console) -> int:
    """``regret-search run``: one episode."""
    from regret_search_env.agents import make_team

    regret_model = _profile_model(args)
    if args.record is not None:  # a bad path fails now, not after the episode
        from baselines.plots import check_writable_file

        check_writable_file(args.record, "--record")
    env, agent = make_team(
        args.team,
        args.scenario,
        ordering=args.ordering,
        regret_preset=args.regret_preset,
        regret_model=regret_model,
        seed=args.seed,
        render_mode=args.render,
    )
    observations, _ = env.reset(seed=args.seed)
    agent.reset(args.seed)
    while env.agents:
        observations, *_ = env.step(agent.act(observations))
        if args.render == "ansi":
            console.print(env.render(), markup=False, highlight=False)
    metrics = env.metrics()
    table = Table(title=f"{args.scenario}, team {args.team}, seed {args.seed}")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for name, value in metrics.items():
        table.add_row(name, f"{value:,.2f}")
    console.print(table)
    if args.record is not None:
        from baselines.plots import record_gif

        path = record_gif(
            args.scenario,
            args.team,
            args.seed,
            args.record,
            ordering=args.ordering,
            regret_preset=args.regret_preset,
            regret_model=regret_model,
            console=console,
        )
        console.print(f"animation written to {path}")
    return 0


def train_command_line(args: argparse.Namespace, always: tuple[str, ...]) -> str:
    """The ``regret-search train`` command of ``args``: the ``always`` options, non-defaults.

    Recorded in a trained policy's metadata so that it can be reproduced.
    """
    import shlex

    defaults = vars(build_parser().parse_args(["train", "--out", str(args.out)]))
    parts = ["regret-search", "train"]
    for key, value in vars(args).items():
        if key in always or (key != "out" and value != defaults.get(key)):
            flag = "--" + key.replace("_", "-")
            parts += [flag] if value is True else [flag, str(value)]
    return shlex.join([*parts, "--out", str(args.out)])


def _profile_model(args: argparse.Namespace) -> Any:
    """The regret model of ``--regret-profile``, if given (refused with ``--regret-preset``)."""
    if getattr(args, "regret_profile", None) is None:
        return None
    from regret_search_env._validation import fail
    from regret_search_env.decision import RegretModel

    if args.regret_preset is not None:
        raise fail(
            "--regret-profile", str(args.regret_profile), "not together with --regret-preset"
        )
    return RegretModel.from_profile(args.regret_profile)


def cmd_bench(args: argparse.Namespace, console: Console) -> int:
    """``regret-search bench``."""
    from baselines.bench import BenchSpec, run_bench

    model = _profile_model(args)
    spec = BenchSpec(
        scenarios=args.scenario,
        teams=args.teams,
        n_seeds=args.seeds,
        ordering=args.ordering,
        regret_preset=args.regret_preset,
        regret_params=None if model is None else model.params(),
    )
    summary = run_bench(
        spec,
        args.out,
        jobs=args.jobs,
        backend=args.backend,
        ray_address=args.ray_address,
        console=console,
    )
    print_summary(summary, args.out, console)
    return 0


def cmd_reproduce(args: argparse.Namespace, console: Console) -> int:
    """``regret-search reproduce``: the paper's comparison with every claim checked."""
    from baselines.bench import BenchSpec, run_bench

    start = time.perf_counter()
    spec = BenchSpec(
        scenarios=REPRODUCE_SCENARIOS,
        teams=("regret", "ev"),
        n_seeds=args.seeds,
        regret_preset=args.regret_preset,
    )
    summary = run_bench(spec, args.out, jobs=args.jobs, console=console)
    print_summary(summary, args.out, console)
    held = sum(c["holds"] for c in summary["claims"])
    console.print(
        f"{held} of {len(summary['claims'])} claims hold; "
        f"finished in {time.perf_counter() - start:.1f} s"
    )
    return 0


def cmd_calibrate(args: argparse.Namespace, console: Console) -> int:
    """``regret-search calibrate``: search the regret parameters (see baselines.calibrate)."""
    from baselines import calibrate

    result = calibrate.calibrate(
        candidates=args.candidates,
        refine=args.refine,
        search_seeds=args.search_seeds,
        verify_seeds=args.verify_seeds,
        seed=args.seed,
        jobs=args.jobs,
        out=args.out or calibrate.RESULT_PATH,
        console=console,
    )
    table = Table(title="Calibrated regret parameters")
    table.add_column("parameter")
    table.add_column("value", justify="right")
    for k, v in result["params"].items():
        table.add_row(k, f"{v:g}")
    console.print(table)
    table = Table(title="Claim margins (t statistic of the paired difference, > 0 holds)")
    for col in ("claim", "search", "verification"):
        table.add_column(col, justify="right")
    for k, v in result["verification"]["margins"].items():
        table.add_row(k, f"{result['search']['margins'][k]:.2f}", f"{v:.2f}")
    console.print(table)
    return 0


def print_summary(summary: dict[str, Any], out: Path, console: Console) -> None:
    """Print the tables of ``table.md`` and the claims."""
    from baselines.bench import TABLE_COLUMNS

    for scenario in dict.fromkeys(r["scenario"] for r in summary["rows"]):
        rows = [r for r in summary["rows"] if r["scenario"] == scenario]
        table = Table(title=f"{scenario} ({rows[0]['n_seeds']} paired seeds, mean [95% CI])")
        table.add_column("team")
        for _, heading in TABLE_COLUMNS:
            table.add_column(heading, justify="right")
        for r in rows:
            cells = []
            for metric, _ in TABLE_COLUMNS:
                s = r["metrics"][metric]
                cells.append(f"{s['mean']:.2f} [{s['ci95'][0]:.2f}, {s['ci95'][1]:.2f}]")
            table.add_row(r["team"], *cells)
        console.print(table)
    if summary["claims"]:
        table = Table(title="Claims of the paper (SPEC section 9): regret team vs ev team")
        for col in ("scenario", "claim", "holds", "paired difference [95% CI]"):
            table.add_column(col)
        for c in summary["claims"]:
            table.add_row(c["scenario"], c["claim"], "yes" if c["holds"] else "NO", c["detail"])
        console.print(table)
    for scenario, trend in summary.get("fatigue", {}).items():
        console.print(fatigue_table(scenario, trend))
    console.print(f"results in {out}/ (runs.jsonl, summary.json, table.md, *.png)")


def fatigue_table(scenario: str, trend: dict[str, Any]) -> Table:
    """Early against late quarter of the episodes with a tiring human (baselines.fatigue)."""
    table = Table(
        title=f"{scenario}: a tiring human, first vs last quarter of each episode "
        "(mean [95% CI] over seeds)"
    )
    table.add_column("measure")
    columns = []
    for team, t in trend["teams"].items():
        for when in ("early", "late"):
            columns.append((f"{team} {when}", t[when]))
    for when in ("early", "late"):
        columns.append((f"regret - ev {when}", trend["regret_minus_ev"][when]))
    for heading, _ in columns:
        table.add_column(heading, justify="right")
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


def cli_entry(argv: Sequence[str] | None = None) -> int:
    """The ``regret-search`` console script: :func:`main`, with bad input reported plainly.

    A ``ValueError`` (every invalid argument raises one naming the field, the value and the
    allowed range) is printed as ``regret-search: error: ...`` with exit status 2, like
    argparse's own usage errors, instead of a traceback. ``REGRET_SEARCH_TRACEBACK=1``
    shows the traceback. :func:`main` itself lets the exception through, for callers.
    """
    try:
        return main(argv)
    except ValueError as err:
        if os.environ.get("REGRET_SEARCH_TRACEBACK"):
            raise
        print(f"regret-search: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(cli_entry())
