"""``regret-search elicit``: measure a person's regret model with a questionnaire."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from regret_search_env.cli.args import HelpLists, int_at_least, non_negative_int


def add_parser(sub: Any, lists: HelpLists) -> None:
    """Add ``elicit`` to the sub-commands ``sub``."""
    fmt = lists.fmt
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


def cmd_elicit(args: argparse.Namespace, console: Any = None) -> int:
    """``regret-search elicit``: run the questionnaire (it talks to the terminal itself).

    Its own errors end like every CLI error, one line and exit status 2; an ``--out`` that
    cannot be written (under a file, in an unwritable place) is named.
    """
    from regret_search_env._validation import fail
    from regret_search_env.elicitation.session import run_session

    try:
        return run_session(
            args.out,
            weight=args.weight,
            steps=args.steps,
            interval=args.intervals,
            n_boot=args.n_boot,
            restart=args.restart,
            seed=args.seed,
        )
    except ValueError as exc:
        print(f"regret-search: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # --out under a file, in an unwritable place, ...
        allowed = f"a writable file path ({exc.strerror or exc})"
        print(f"regret-search: error: {fail('--out', str(args.out), allowed)}", file=sys.stderr)
        return 2
