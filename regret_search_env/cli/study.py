"""``regret-search study NAME``: the studies of :mod:`regret_search_env.experiments.studies`."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from rich.console import Console

from regret_search_env.cli.args import (
    HelpLists,
    add_first_seed,
    add_workers,
    csv_list,
    positive_int,
)
from regret_search_env.experiments.options import RunOptions
from regret_search_env.tables import FitTable


def add_parser(sub: Any, lists: HelpLists) -> None:
    """Add ``study`` and its studies to the sub-commands ``sub``."""
    from regret_search_env.experiments.studies.choices import (
        CHOICES,
        CHOICES_SCENARIOS,
        CHOICES_TEAMS,
    )

    fmt = lists.fmt
    study = sub.add_parser("study", help="studies a reviewer asks for (resumable)", **fmt)
    studies = study.add_subparsers(dest="study", required=True, metavar="STUDY")
    about = "every modelling choice switched to its alternative: its paired effects"
    choices = studies.add_parser("choices", help=about, description=about, **fmt)
    add_scenarios(choices, lists, CHOICES_SCENARIOS)
    choices.add_argument(
        "--teams",
        type=csv_list,
        default=",".join(CHOICES_TEAMS),
        metavar="T[,T...]",
        help=f"teams: {lists.teams}",
    )
    choices.add_argument(
        "--choices",
        type=csv_list,
        default=",".join(c.field for c in CHOICES),
        metavar="F[,F...]",
        help="the choices to switch, by field: " + ", ".join(c.field for c in CHOICES),
    )
    add_common(choices, lists, seeds=30, quick=3)
    add_factorial(studies, lists)
    add_planners(studies, lists)
    add_robustness(studies, lists)
    add_front(studies, lists)
    add_sensitivity(studies, lists)
    add_learned_front(studies, lists)


def add_factorial(studies: Any, lists: HelpLists) -> None:
    """``study factorial``: robots {regret, ev} x station {regret, ev}."""
    from regret_search_env.experiments.studies.factorial import FACTORIAL_SCENARIOS

    about = "robots {regret, ev} x station {regret, ev}: which factor produces each claim"
    parser = studies.add_parser("factorial", help=about, description=about, **lists.fmt)
    add_scenarios(parser, lists, FACTORIAL_SCENARIOS, what="scenarios with a station")
    add_common(parser, lists, seeds=100, quick=3)


def add_planners(studies: Any, lists: HelpLists) -> None:
    """``study planners``: the DP path planner against its alternatives."""
    from regret_search_env.experiments.studies.planners import (
        PLANNER_QUICK_SCENARIOS,
        PLANNER_SCENARIOS,
        PLANNER_TEAMS,
        PLANNER_VARIANTS,
    )

    about = "the DP path planner, without revisits, greedy and lawnmower: paired effects"
    parser = studies.add_parser("planners", help=about, description=about, **lists.fmt)
    add_scenarios(parser, lists, PLANNER_SCENARIOS, quick=PLANNER_QUICK_SCENARIOS)
    parser.add_argument(
        "--teams",
        type=csv_list,
        default=None,
        metavar="T[,T...]",
        help=f"teams (the path claims need regret; default: {','.join(PLANNER_TEAMS)}; "
        f"--quick: regret): {lists.teams}",
    )
    parser.add_argument(
        "--planners",
        type=csv_list,
        default=",".join(PLANNER_VARIANTS),
        metavar="P[,P...]",
        help="the planners compared with dp: " + ", ".join(PLANNER_VARIANTS),
    )
    add_common(parser, lists, seeds=20, quick=2)


def add_robustness(studies: Any, lists: HelpLists) -> None:
    """``study robustness``: the claims over a Latin hypercube of regret parameters."""
    from regret_search_env.experiments.studies.robustness import ROBUSTNESS_SCENARIOS

    about = "each paper claim over a Latin hypercube of regret parameter sets: outcome shares"
    parser = studies.add_parser("robustness", help=about, description=about, **lists.fmt)
    add_scenarios(parser, lists, ROBUSTNESS_SCENARIOS)
    parser.add_argument(
        "--sets",
        type=positive_int,
        default=None,
        help="parameter sets of the Latin hypercube, an integer >= 1 (default: 64; --quick: 4)",
    )
    add_common(parser, lists, seeds=30, quick=3, preset=False)


def add_front(studies: Any, lists: HelpLists) -> None:
    """``study front``: the expected-value curve as its decision c_w varies, and the points."""
    from regret_search_env.decision import PRESETS
    from regret_search_env.experiments.studies.front import FRONT_PRESETS, FRONT_SCENARIOS

    about = "EV with its decision c_w swept (a curve) against the regret presets and baselines"
    parser = studies.add_parser("front", help=about, description=about, **lists.fmt)
    add_scenarios(parser, lists, FRONT_SCENARIOS)
    parser.add_argument(
        "--presets",
        type=csv_list,
        default=",".join(FRONT_PRESETS),
        metavar="P[,P...]",
        help="the regret presets drawn as points, comma-separated: "
        + ", ".join(PRESETS)
        + " (default: %(default)s)",
    )
    parser.add_argument(
        "--alpha2",
        type=float_list,
        default=None,
        metavar="X[,X...]",
        help="the calibrated preset's alpha2 (risk attitude) swept as a second curve, numbers "
        "in (0, 1e100] (default: 0.5,1,1.5,2,2.5,3; --quick: 1,3)",
    )
    add_common(parser, lists, seeds=100, quick=3, preset=False)


def float_list(value: str) -> tuple[float, ...]:
    """An argparse ``type=`` for ``X,Y,Z``: the numbers (a bad one fails naming the flag)."""
    try:
        return tuple(float(v) for v in csv_list(value))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{value!r} is not a comma-separated list of numbers"
        ) from None


def add_learned_front(studies: Any, lists: HelpLists) -> None:
    """``study learned-front``: PPO policies trained per workload weight, as a front."""
    from regret_search_env.experiments.studies.learned_front import (
        LEARNED_FRONT_CONDITIONED_TIMESTEPS,
        LEARNED_FRONT_POINTS,
        LEARNED_FRONT_RANGES,
        LEARNED_FRONT_SCENARIOS,
        LEARNED_FRONT_TIMESTEPS,
        LEARNED_FRONT_WEIGHTS,
        QUICK_POINTS,
        QUICK_TIMESTEPS,
        QUICK_WEIGHTS,
        RECIPES,
        SELECTION_MAX_WEIGHTS,
    )

    about = "PPO trained on found - lambda x services, evaluated per lambda: a front (resumable)"
    parser = studies.add_parser("learned-front", help=about, description=about, **lists.fmt)
    add_scenarios(parser, lists, LEARNED_FRONT_SCENARIOS, quick=LEARNED_FRONT_SCENARIOS[:1])
    ranges = "; ".join(f"{s}: {lo:g}-{hi:g}" for s, (lo, hi) in LEARNED_FRONT_RANGES.items())
    parser.add_argument(
        "--recipe",
        choices=RECIPES,
        default=RECIPES[0],
        help="conditioned: one PPO policy per scenario that sees the weight, trained with "
        f"lambda drawn per episode in the scenario's range ({ranges}), evaluated at "
        f"{LEARNED_FRONT_POINTS} weights over it and up to {SELECTION_MAX_WEIGHTS} in all, "
        "added where its workload jumps (--quick: "
        f"{QUICK_POINTS}); per-weight: one policy trained per weight",
    )
    parser.add_argument(
        "--weights",
        type=float_list,
        default=None,
        metavar="L[,L...]",
        help="the workload weights lambda, at least two distinct numbers in [0, 1e6]: those "
        "evaluated (conditioned; inside every scenario's range; default: evenly spaced over "
        "it) or trained (per-weight; default: "
        + ",".join(f"{w:g}" for w in LEARNED_FRONT_WEIGHTS)
        + "; --quick: "
        + ",".join(f"{w:g}" for w in QUICK_WEIGHTS)
        + ")",
    )
    parser.add_argument(
        "--timesteps",
        type=positive_int,
        default=None,
        help="robot-steps of training per policy, an integer >= 1, rounded up to whole PPO "
        f"rollouts (default: {LEARNED_FRONT_CONDITIONED_TIMESTEPS:,} per conditioned policy, "
        f"{LEARNED_FRONT_TIMESTEPS:,} per weight; --quick: {QUICK_TIMESTEPS:,})",
    )
    parser.add_argument(
        "--no-ev-front",
        action="store_true",
        help="leave EV's front (ev deciding with F x c_w) out of the benches",
    )
    add_common(parser, lists, seeds=30, quick=2, preset=False)


def add_sensitivity(studies: Any, lists: HelpLists) -> None:
    """``study sensitivity``: regret - ev over a grid of two configuration fields."""
    from regret_search_env.experiments.studies.sensitivity import GRIDS

    about = "regret - ev over a grid (human-cost slope x sensor accuracy, or c_w x k): heat maps"
    parser = studies.add_parser("sensitivity", help=about, description=about, **lists.fmt)
    parser.add_argument(
        "--grid",
        choices=list(GRIDS),
        default="slope-accuracy",
        help="the two fields: human-cost slope x sensor accuracy a = d, or the wrong-detection "
        "cost c_w x the human's services per step k",
    )

    def sizes(i: int) -> str:
        return "default, per grid: " + "; ".join(
            f"{g}: "
            + ",".join(f"{v:g}" for v in axes[i].values)
            + " (--quick: "
            + ",".join(f"{v:g}" for v in axes[i].quick)
            + ")"
            for g, axes in GRIDS.items()
        )

    parser.add_argument(
        "--rows",
        type=float_list,
        default=None,
        metavar="X[,X...]",
        help=f"the rows' values: slopes in [-100, 0], or c_w in [-1000, -0.01] ({sizes(0)})",
    )
    parser.add_argument(
        "--cols",
        type=float_list,
        default=None,
        metavar="Y[,Y...]",
        help=f"the columns' values: accuracies a = d in [0.5, 1], or k, integers in [1, 10] "
        f"({sizes(1)})",
    )
    add_common(parser, lists, seeds=20, quick=3)


def add_scenarios(
    parser: argparse.ArgumentParser,
    lists: HelpLists,
    default: tuple[str, ...],
    *,
    quick: tuple[str, ...] | None = None,
    what: str = "scenarios",
) -> None:
    """``--scenario S[,S...]``: the scenarios a study runs (:func:`scenarios` reads them).

    Args:
        parser: The study's parser.
        lists: The allowed values help texts list.
        default: The scenarios by default.
        quick: The scenarios of ``--quick``, where they differ from ``default``.
        what: What the help calls the scenarios the study accepts.
    """
    text = f"comma-separated {what}: {lists.scenarios}"
    if quick is not None:
        text += f" (default: {','.join(default)}; --quick: {','.join(quick)})"
    parser.add_argument(
        "--scenario",
        type=csv_list,
        default=None if quick is not None else ",".join(default),
        metavar="S[,S...]",
        help=text,
    )
    parser.set_defaults(default_scenarios=default, quick_scenarios=quick or default)


def scenarios(args: argparse.Namespace) -> Any:
    """The scenarios asked for: ``--scenario``, else the study's ``--quick`` or default ones."""
    if args.scenario:
        return args.scenario
    return args.quick_scenarios if args.quick else args.default_scenarios


def add_common(
    parser: argparse.ArgumentParser,
    lists: HelpLists,
    *,
    seeds: int,
    quick: int,
    preset: bool = True,
) -> None:
    """The options every study takes: size, seeds, jobs, backend, progress, preset, output.

    Args:
        parser: The study's parser.
        lists: The allowed values help texts list.
        seeds: The default number of paired seeds.
        quick: The number of paired seeds of ``--quick``.
        preset: Whether the study takes ``--regret-preset`` (not one whose regret models
            are its subject).
    """
    parser.add_argument(
        "--seeds",
        type=positive_int,
        default=None,
        help=f"how many paired seeds, an integer >= 1 (default: {seeds}; --quick: {quick})",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="the smallest useful size (a smoke test: a minute or less; its seeds and grid)",
    )
    parser.set_defaults(default_seeds=seeds, quick_seeds=quick)
    add_first_seed(parser)
    add_workers(parser)
    parser.add_argument(
        "--no-progress", action="store_true", help="no progress bars (notices still printed)"
    )
    if preset:
        parser.add_argument(
            "--regret-preset",
            default=None,
            metavar="PRESET",
            help=f"regret parameters: {lists.presets}",
        )
    parser.add_argument(
        "--out", type=Path, required=True, help="directory of the results (required; resumed)"
    )
    parser.add_argument(
        "--json", action="store_true", help="print the summary as one JSON object, no tables"
    )


def n_seeds(args: argparse.Namespace) -> int:
    """The seeds asked for: ``--seeds``, else the study's ``--quick`` or default size."""
    if args.seeds is not None:
        return int(args.seeds)
    return int(args.quick_seeds if args.quick else args.default_seeds)


def run_options(args: argparse.Namespace, console: Console) -> RunOptions:
    """How the study's benches run: ``--jobs``, ``--engine``, ``--backend``, ``--no-progress``, ....

    Progress and notices go to ``console`` (stderr with ``--json``).
    """
    return RunOptions(
        jobs=args.jobs,
        backend=args.backend,
        ray_address=args.ray_address,
        console=console,
        progress=not args.no_progress,
        engine=args.engine,
    )


def common_kwargs(args: argparse.Namespace, console: Console) -> dict[str, Any]:
    """The keyword arguments every ``run_<study>`` takes from the common options."""
    out: dict[str, Any] = {
        "n_seeds": n_seeds(args),
        "first_seed": args.first_seed,
        "options": run_options(args, console),
    }
    if hasattr(args, "regret_preset"):
        out["regret_preset"] = args.regret_preset
    return out


def cmd_study(args: argparse.Namespace, console: Console) -> int:
    """``regret-search study NAME``."""
    if args.study == "choices":
        return cmd_choices(args, console)
    run, figure = _STUDIES[args.study]
    summary = run(args, console)
    if args.json:
        print(json.dumps({**summary, "out": str(args.out)}, indent=2))
        return 0
    from rich.markdown import Markdown

    console.print(Markdown((Path(args.out) / "table.md").read_text(encoding="utf-8")))
    console.print(f"results in {args.out}/ (summary.json, table.md, {figure})")
    from regret_search_env.experiments.studies.common import RunStats

    run = summary["run"]
    console.print(RunStats(run["episodes"], run["seconds"]).line())
    return 0


def _factorial(args: argparse.Namespace, console: Console) -> dict[str, Any]:
    from regret_search_env.experiments.studies.factorial import run_factorial

    return run_factorial(args.out, scenarios=scenarios(args), **common_kwargs(args, console))


def _planners(args: argparse.Namespace, console: Console) -> dict[str, Any]:
    from regret_search_env.experiments.studies.planners import PLANNER_TEAMS, run_planners

    return run_planners(
        args.out,
        scenarios=scenarios(args),
        teams=args.teams or (("regret",) if args.quick else PLANNER_TEAMS),
        variants=args.planners,
        **common_kwargs(args, console),
    )


def _robustness(args: argparse.Namespace, console: Console) -> dict[str, Any]:
    from regret_search_env.experiments.studies.robustness import run_robustness

    sets = args.sets if args.sets is not None else (4 if args.quick else 64)
    return run_robustness(
        args.out, n_sets=sets, scenarios=scenarios(args), **common_kwargs(args, console)
    )


def _front(args: argparse.Namespace, console: Console) -> dict[str, Any]:
    from regret_search_env.experiments.studies.front import FRONT_ALPHA2, run_front

    alpha2 = args.alpha2 or ((1.0, 3.0) if args.quick else FRONT_ALPHA2)
    return run_front(
        args.out,
        scenarios=scenarios(args),
        presets=args.presets,
        alpha2=alpha2,
        **common_kwargs(args, console),
    )


def _sensitivity(args: argparse.Namespace, console: Console) -> dict[str, Any]:
    from regret_search_env.experiments.studies.sensitivity import GRIDS, run_sensitivity

    rows, cols = GRIDS[args.grid]
    return run_sensitivity(
        args.out,
        grid=args.grid,
        rows=args.rows or (rows.quick if args.quick else None),
        cols=args.cols or (cols.quick if args.quick else None),
        **common_kwargs(args, console),
    )


def _learned_front(args: argparse.Namespace, console: Console) -> dict[str, Any]:
    from regret_search_env.experiments.studies.learned_front import (
        LEARNED_FRONT_POINTS,
        QUICK_POINTS,
        QUICK_SELECTION_EPISODES,
        QUICK_TIMESTEPS,
        QUICK_WEIGHTS,
        SELECTION_EVAL_EPISODES,
        SELECTION_MAX_WEIGHTS,
        run_learned_front,
    )
    from regret_search_env.training.conditioned import fold_weight
    from regret_search_env.training.sb3 import train

    quick = args.quick
    per_weight = args.recipe == "per-weight"
    return run_learned_front(
        train,
        args.out,
        scenarios=scenarios(args),
        weights=args.weights or (QUICK_WEIGHTS if quick and per_weight else None),
        timesteps=args.timesteps or (QUICK_TIMESTEPS if quick else None),
        n_envs=2 if quick else 4,
        ev_front=not args.no_ev_front,
        recipe=args.recipe,
        fold=fold_weight,
        points=QUICK_POINTS if quick else LEARNED_FRONT_POINTS,
        max_weights=QUICK_POINTS if quick else SELECTION_MAX_WEIGHTS,
        selection_episodes=QUICK_SELECTION_EPISODES if quick else SELECTION_EVAL_EPISODES,
        **common_kwargs(args, console),
    )


#: The studies other than ``choices``: name -> (run from the arguments, the figure's file).
_STUDIES: dict[str, tuple[Any, str]] = {
    "factorial": (_factorial, "factorial.png"),
    "planners": (_planners, "planners.png"),
    "robustness": (_robustness, "robustness.png"),
    "front": (_front, "front.png"),
    "sensitivity": (_sensitivity, "sensitivity.png"),
    "learned-front": (_learned_front, "learned_front.png"),
}


def cmd_choices(args: argparse.Namespace, console: Console) -> int:
    """``regret-search study choices``."""
    from regret_search_env.experiments.studies.choices import run_choices

    summary = run_choices(
        args.out,
        scenarios=scenarios(args),
        teams=args.teams,
        fields=args.choices,
        **common_kwargs(args, console),
    )
    if args.json:
        print(json.dumps({**summary, "out": str(args.out)}, indent=2))
        return 0
    print_choices(summary, console)
    console.print(f"results in {args.out}/ (summary.json, table.md, choices.png)")
    return 0


def print_choices(summary: dict[str, Any], console: Console) -> None:
    """The choices and their effects (alternative - default, paired) as tables."""
    from regret_search_env.experiments.studies.choices import format_effect
    from regret_search_env.experiments.studies.common import STUDY_METRICS

    table = FitTable("Modelling choices (docs/model.md)")
    for heading in ("choice", "the paper", "ours", "alternative"):
        table.add_column(heading, wrap=heading == "the paper")
    for c in summary["choices"]:
        table.add_row(c["field"], c["paper"], str(c["ours"]), str(c["alternative"]))
    console.print(table)
    labels = dict(STUDY_METRICS)
    n = summary["seeds"]["count"]
    for scenario in summary["scenarios"]:
        table = FitTable(
            f"{scenario}: alternative - default, paired over {n} seeds (mean [95% CI])",
            transposed_label="metric",
        )
        table.add_column("alternative, team")
        for m in summary["metrics"]:
            table.add_column(labels[m])
        for c in summary["choices"]:
            for team in summary["teams"]:
                effects = summary["effects"][c["variant"]][scenario][team]
                cells = [format_effect(effects[m]) for m in summary["metrics"]]
                table.add_row(f"{c['variant']}, {team}", *cells)
        console.print(table)
