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
    Search regret parameters under the literature's ranges (how the shipped ``calibrated``
    preset was derived); writes ``./calibration.json`` (``--out``), for ``--regret-profile``.
``train``
    Train one policy shared by all robots: PPO or DQN with Stable-Baselines3 and SuperSuit,
    or PPO with RLlib (``--backend rllib``, locally or on a Ray cluster).
``convert-policy``
    Convert a raw SB3 model / RLlib checkpoint you trust into the safe policy format.
``elicit``
    Measure a person: a resumable questionnaire of sure-versus-risky choices, fitted into a
    regret profile (``--out PROFILE.json``).
``perf station`` / ``perf env`` / ``perf planner`` / ``perf scaling``
    Benchmarks that print figures: the station's orderings; the environment's speed; the
    DP kernel against its numpy reference; step time against robots and region size.

Every option's help gives its default and range. Tables fit the terminal's width
(:mod:`baselines.tables`); commands that print tables take ``--json``. A user's error ends
in one line ``regret-search: error: ...`` with exit status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from rich.console import Console

from baselines.tables import FitTable, fmt_interval, make_console

REPRODUCE_SCENARIOS = ("high_accuracy_low_cost", "low_accuracy_high_cost", "path_planning")


def _csv(value: str) -> tuple[str, ...]:
    return tuple(v.strip() for v in value.split(",") if v.strip())


def int_at_least(low: int, high: int | None = None) -> Callable[[str], int]:
    """An argparse ``type=`` for an integer in ``[low, high]`` (``high=None``: no bound).

    A bad value fails in argparse, which names the flag: ``argument --seed: -1 is out of
    range: expected an integer >= 0``.
    """
    allowed = f"an integer >= {low}" if high is None else f"an integer in [{low}, {high}]"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {allowed}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"{value} is out of range: expected {allowed}")
        return value

    parse.__name__ = f"int_at_least_{low}"
    parse.__doc__ = f"Parse {allowed} from a flag's text (an argparse ``type=``)."
    return parse


#: ``type=`` of seeds and other counts from 0.
non_negative_int = int_at_least(0)
#: ``type=`` of counts from 1 (seeds to run, worker processes, ...).
positive_int = int_at_least(1)


class _HelpFormatter(argparse.HelpFormatter):
    """Appends ``(default: X)`` to every option's help that has a default worth showing."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        default = action.default
        if (
            "%(default)" not in text
            and "default:" not in text
            and action.option_strings
            and not any(default is v for v in (None, False, argparse.SUPPRESS))
        ):
            text += " (default: %(default)s)"
        return text


class _Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line, like every other CLI error."""

    def error(self, message: str) -> NoReturn:
        """Print ``regret-search: error: MESSAGE`` (with where to find help) and exit 2."""
        self.exit(2, f"regret-search: error: {message} (see {self.prog} --help)\n")


def _names(values: Sequence[str]) -> str:
    return ", ".join(values)


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser of ``regret-search``.

    Every option says what it is, its default and its range (a test walks them all).
    Integer options parse with :func:`int_at_least`, so ``--seed -1`` fails in one line
    that names the flag.
    """
    from regret_search_env.agents.teams import team_names
    from regret_search_env.decision import DEFAULT_PRESET, PRESETS
    from regret_search_env.env.config import SCENARIOS
    from regret_search_env.station import METHODS

    scenarios = _names(SCENARIOS)
    teams = _names(team_names())
    orderings = _names(METHODS)
    presets = f"{_names(PRESETS)} (default: {DEFAULT_PRESET})"
    fmt = {"formatter_class": _HelpFormatter}
    parser = _Parser(
        prog="regret-search",
        description="Human-multi-robot search with a regret model of human emotion.",
        epilog="regret-search COMMAND --help lists a command's options, each with its default "
        "and range. Tables take the terminal's width (COLUMNS; 80 when not a terminal).",
        **fmt,
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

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

    bench = sub.add_parser("bench", help="compare teams over paired worlds (resumable)", **fmt)
    bench.add_argument(
        "--scenario",
        type=_csv,
        default="high_accuracy_low_cost",
        metavar="S[,S...]",
        help=f"comma-separated scenarios: {scenarios}",
    )
    bench.add_argument(
        "--teams", type=_csv, default="regret,ev", metavar="T[,T...]", help=f"teams: {teams}"
    )
    bench.add_argument(
        "--seeds", type=positive_int, default=30, help="paired seeds 0..N-1, an integer >= 1"
    )
    bench.add_argument(
        "--jobs",
        type=positive_int,
        default=None,
        help="worker processes, an integer >= 1 (default: the CPU cores)",
    )
    bench.add_argument(
        "--backend", choices=["process", "ray"], default="process", help="where episodes run"
    )
    bench.add_argument(
        "--ray-address", default=None, help="ray backend: an existing cluster (default: local)"
    )
    bench.add_argument("--ordering", default="paper", help=f"the station's ordering: {orderings}")
    bench.add_argument(
        "--regret-preset", default=None, metavar="PRESET", help=f"regret parameters: {presets}"
    )
    bench.add_argument(
        "--regret-profile",
        type=Path,
        default=None,
        metavar="PROFILE.json",
        help="a measured person's regret model (regret-search elicit) or the output of "
        "regret-search calibrate, instead of a preset (default: none)",
    )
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
    rep.add_argument(
        "--seeds", type=positive_int, default=30, help="paired seeds 0..N-1, an integer >= 1"
    )
    rep.add_argument(
        "--out", type=Path, default=Path("results/reproduce"), help="directory of the results"
    )
    rep.add_argument(
        "--jobs",
        type=positive_int,
        default=None,
        help="worker processes, an integer >= 1 (default: the CPU cores)",
    )
    rep.add_argument(
        "--regret-preset", default=None, metavar="PRESET", help=f"regret parameters: {presets}"
    )
    rep.add_argument(
        "--json", action="store_true", help="print the summary as one JSON object, no tables"
    )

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

    tr = sub.add_parser("train", help="train one policy shared by all robots (SB3 or RLlib)", **fmt)
    tr.add_argument(
        "--backend", choices=["sb3", "rllib"], default="sb3", help="the training library"
    )
    tr.add_argument(
        "--algo", choices=["ppo", "dqn"], default="ppo", help="the algorithm (dqn: sb3 only)"
    )
    tr.add_argument("--scenario", default="high_accuracy_low_cost", help=f"one of {scenarios}")
    tr.add_argument(
        "--station", choices=["regret", "ev"], default="regret", help="the station's model"
    )
    tr.add_argument(
        "--timesteps",
        type=positive_int,
        default=500_000,
        help="robot-steps of training, an integer >= 1",
    )
    tr.add_argument(
        "--seed", type=non_negative_int, default=0, help="seed of training, an integer >= 0"
    )
    tr.add_argument("--out", type=Path, required=True, help="directory for the policy (required)")
    tr.add_argument("--overwrite", action="store_true", help="replace a policy already in --out")
    tr.add_argument(
        "--reward",
        choices=["team", "own"],
        default="team",
        help="each robot's reward: the team's or its own",
    )
    tr.add_argument("--ordering", default="paper", help=f"the station's ordering: {orderings}")
    tr.add_argument(
        "--regret-preset", default=None, metavar="PRESET", help=f"regret parameters: {presets}"
    )
    tr.add_argument(
        "--n-envs", type=positive_int, default=8, help="sb3: env copies, an integer >= 1"
    )
    tr.add_argument(
        "--num-cpus",
        type=non_negative_int,
        default=0,
        help="sb3: processes stepping them, an integer >= 0 (0: in this process)",
    )
    tr.add_argument(
        "--checkpoint-freq",
        type=non_negative_int,
        default=100_000,
        help="sb3: robot-steps between checkpoints, an integer >= 0 (0: none)",
    )
    tr.add_argument(
        "--tensorboard",
        type=Path,
        default=None,
        metavar="DIR",
        help="sb3: write TensorBoard logs to DIR (default: none)",
    )
    tr.add_argument("--no-progress", action="store_true", help="sb3: no progress bar")
    tr.add_argument(
        "--ray-address",
        default=None,
        help="rllib: an existing Ray cluster (default: a local one)",
    )
    tr.add_argument(
        "--num-env-runners",
        type=non_negative_int,
        default=0,
        help="rllib: sampling workers, an integer >= 0 (0: the driver samples)",
    )
    tr.add_argument(
        "--checkpoint-every",
        type=non_negative_int,
        default=10,
        help="rllib: iterations between checkpoints, an integer >= 0 (0: none)",
    )

    conv = sub.add_parser(
        "convert-policy", help="a raw SB3/RLlib policy into the safe format", **fmt
    )
    conv.add_argument("src", type=Path, metavar="SRC", help="the raw policy's directory")
    conv.add_argument(
        "--out", type=Path, required=True, metavar="DST", help="directory of the safe policy"
    )
    conv.add_argument(
        "--trust-policy-file",
        action="store_true",
        help="load a raw SB3 model.zip / RLlib checkpoint: EXECUTES CODE FROM THE FILE",
    )
    conv.add_argument("--overwrite", action="store_true", help="replace a policy in DST")

    eli = sub.add_parser("elicit", help="measure a person's regret model (a questionnaire)", **fmt)
    eli.add_argument(
        "--out",
        type=Path,
        required=True,
        metavar="PROFILE.json",
        help="the profile to write (required); answers are kept in PROFILE.json.partial "
        "until then, and the same command resumes",
    )
    eli.add_argument(
        "--weight",
        choices=["affine", "prelec"],
        default="affine",
        help="form of the fitted probability weight",
    )
    eli.add_argument(
        "--steps",
        type=int_at_least(1, 30),
        default=4,
        help="bisection questions per block, an integer in [1, 30]",
    )
    eli.add_argument(
        "--intervals",
        choices=["profile", "bootstrap", "parametric"],
        default="profile",
        help="how the fit's intervals are computed",
    )
    eli.add_argument(
        "--n-boot",
        type=int_at_least(2),
        default=40,
        help="bootstrap replicates (bootstrap intervals only), an integer >= 2",
    )
    eli.add_argument(
        "--seed", type=non_negative_int, default=0, help="seed of the fit, an integer >= 0"
    )
    eli.add_argument(
        "--restart", action="store_true", help="discard saved answers and a profile, start anew"
    )

    perf = sub.add_parser("perf", help="performance benchmarks that print figures", **fmt)
    perf_sub = perf.add_subparsers(dest="target", required=True, metavar="TARGET")
    targets = (
        ("station", "speed and optimality of the line orderings", "short timings"),
        ("env", "robot-steps per second against the API floor", "short episodes"),
        ("planner", "DP kernel against the numpy reference", "short runs"),
        ("scaling", "step time against robots and region size", "small configurations"),
    )
    for name, about, quick in targets:
        target = perf_sub.add_parser(name, help=about, description=about, **fmt)
        target.add_argument("--json", action="store_true", help="print one JSON object, no table")
        target.add_argument("--quick", action="store_true", help=f"{quick} (for tests)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``regret-search`` with ``argv`` (default: the process arguments)."""
    args = build_parser().parse_args(argv)
    # the terminal's width (COLUMNS, else 80 when not a tty); with --json, tables and
    # progress go to stderr and stdout holds the one JSON object
    console = make_console(stderr=getattr(args, "json", False))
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
    if args.command == "convert-policy":
        return cmd_convert_policy(args, console)
    if args.command == "elicit":
        from baselines import elicit

        return elicit.main(args)
    # perf targets: each module measures (``measure(quick=)``) and prints (``report``).
    import importlib

    perf = importlib.import_module(f"baselines.perf_{args.target}")
    results = perf.measure(quick=args.quick)
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        perf.report(results, console)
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
        from baselines.plots import record_gif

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


def cmd_convert_policy(args: argparse.Namespace, console: Console) -> int:
    """``regret-search convert-policy``: a raw SB3 model / RLlib checkpoint to the safe format."""
    from regret_search_env._validation import fail
    from regret_search_env.agents.learned import export_policy

    if not args.trust_policy_file:
        raise fail(
            "--trust-policy-file",
            False,
            "given: converting reads SRC with its library, which executes code from the file",
        )
    out = export_policy(args.src, args.out, trusted=True, overwrite=args.overwrite)
    console.print(f"converted: {out} (use --team learned:{out})", markup=False, highlight=False)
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
        trust_policy_files=args.trust_policy_file,
    )
    summary = run_bench(
        spec,
        args.out,
        jobs=args.jobs,
        backend=args.backend,
        ray_address=args.ray_address,
        console=console,
    )
    if args.json:
        print(json.dumps({**summary, "out": str(args.out)}, indent=2))
    else:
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
    claims = summary["claims"]
    held = sum(c["holds"] for c in claims)
    reversed_ = sum(c.get("outcome") == "reversed" for c in claims)
    unshown = len(claims) - held - reversed_
    seconds = time.perf_counter() - start
    if args.json:
        extra = {"out": str(args.out), "claims_held": held, "seconds": seconds}
        print(json.dumps({**summary, **extra}, indent=2))
        return 0
    print_summary(summary, args.out, console)
    console.print(
        f"{held} of {len(claims)} claims hold"
        + (f", {reversed_} reversed" if reversed_ else "")
        + (f", {unshown} not significant" if unshown else "")
        + f"; finished in {seconds:.1f} s"
    )
    return 0


def cmd_calibrate(args: argparse.Namespace, console: Console) -> int:
    """``regret-search calibrate``: search the regret parameters (see baselines.calibrate).

    The result goes to ``--out`` (``./calibration.json`` by default), never into the
    installed package: the shipped ``calibrated`` preset stays what it is. The path is
    checked before the (long) search starts.
    """
    from baselines import calibrate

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


def print_summary(summary: dict[str, Any], out: Path, console: Console) -> None:
    """Print the tables of ``table.md``, the claims with their outcome, and the warnings.

    A claim's outcome is ``holds``, ``reversed`` or ``not significant at n = N``
    (:func:`baselines.claims.outcome`); tables and claims over fewer than
    :data:`baselines.claims.MIN_CLAIM_SEEDS` seeds are flagged.
    """
    from baselines.bench import TABLE_COLUMNS, small_seeds_note
    from baselines.claims import MIN_CLAIM_SEEDS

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
        table = FitTable("Claims of the paper (SPEC section 9): regret team vs ev team")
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
    """Early against late quarter of the episodes with a tiring human (baselines.fatigue)."""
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
