"""The ``regret-search`` command line.

Sub-commands (``regret-search COMMAND --help`` for each):

``run``
    One episode of one team; its metrics as a table (``--render ansi``, ``--record F.gif``).
``bench``
    Many teams over many paired worlds, resumable, with summary, tables, claims and plots.
``reproduce``
    The paper's comparison: both paper scenarios and ``path_planning``, regret and expected
    value beside the never/always/random teams on the evaluation seeds, every claim of
    docs/model.md section 9 checked under both stop rules. The README's main job.
``study choices``
    Every modelling choice switched to its alternative, with its paired effect on the
    headline figures of each team (resumable; ``--jobs``, ``--backend ray``).
``calibrate``
    Search regret parameters under the literature's ranges (how the shipped ``calibrated``
    preset was derived); writes ``./calibration.json`` (``--out``), for ``--regret-profile``.
``train``
    Train one policy shared by all robots: PPO or DQN with Stable-Baselines3 and SuperSuit,
    or PPO with RLlib (``--backend rllib``, locally or on a Ray cluster).
``convert-policy``
    Convert a raw SB3 model / RLlib checkpoint you trust into the safe policy format.
``fold-weight``
    The policy of one workload weight from a policy trained with ``--workload-weight-range``.
``elicit``
    Measure a person: a resumable questionnaire of sure-versus-risky choices, fitted into a
    regret profile (``--out PROFILE.json``).
``perf station`` / ``perf env`` / ``perf planner`` / ``perf scaling``
    Benchmarks that print figures: the station's orderings; the environment's speed; the
    DP kernel against its numpy reference; step time against robots and region size.

Each sub-command's options and code are one module of this package (``run``, ``bench`` with
``reproduce``, ``study``, ``calibrate``, ``train`` with ``convert-policy`` and
``fold-weight``, ``elicit``, ``perf``); this one assembles them (:func:`build_parser`,
:data:`COMMANDS`). What they share is in :mod:`regret_search_env.cli.args`. Every option's
help gives its default and range. Tables fit the terminal's width
(:mod:`regret_search_env.tables`); commands that print tables take ``--json``. A user's
error ends in one line ``regret-search: error: ...`` with exit status 2.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence

from rich.console import Console

from regret_search_env.cli import bench, calibrate, elicit, perf, run, study, train
from regret_search_env.cli.args import HelpLists, Parser
from regret_search_env.tables import make_console

#: The function behind each sub-command.
COMMANDS: dict[str, Callable[[argparse.Namespace, Console], int]] = {
    "run": run.cmd_run,
    "bench": bench.cmd_bench,
    "reproduce": bench.cmd_reproduce,
    "study": study.cmd_study,
    "calibrate": calibrate.cmd_calibrate,
    "train": train.cmd_train,
    "convert-policy": train.cmd_convert_policy,
    "fold-weight": train.cmd_fold_weight,
    "elicit": elicit.cmd_elicit,
    "perf": perf.cmd_perf,
}


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser of ``regret-search``: each sub-command's module adds its own.

    Every option says what it is, its default and its range (a test walks them all).
    Integer options parse with :func:`regret_search_env.cli.args.int_at_least`, so
    ``--seed -1`` fails in one line that names the flag.
    """
    lists = HelpLists.of_library()
    parser = Parser(
        prog="regret-search",
        description="Human-multi-robot search with a regret model of human emotion.",
        epilog="regret-search COMMAND --help lists a command's options, each with its default "
        "and range. Tables take the terminal's width (COLUMNS; 80 when not a terminal).",
        **lists.fmt,
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    run.add_parser(sub, lists)
    bench.add_parsers(sub, lists)
    study.add_parser(sub, lists)
    calibrate.add_parser(sub, lists)
    train.add_parsers(sub, lists)
    elicit.add_parser(sub, lists)
    perf.add_parser(sub, lists)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``regret-search`` with ``argv`` (default: the process arguments)."""
    args = build_parser().parse_args(argv)
    # the terminal's width (COLUMNS, else 80 when not a tty); with --json, tables and
    # progress go to stderr and stdout holds the one JSON object
    console = make_console(stderr=getattr(args, "json", False))
    return COMMANDS[args.command](args, console)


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
