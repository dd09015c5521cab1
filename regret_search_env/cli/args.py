"""What every sub-command's parser shares: integer and list types, the help format, errors.

A bad value fails in argparse, which names the flag, in one line ending with where to find
help (:class:`Parser`); every option's help gets its default appended (:class:`HelpFormatter`).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn


def csv_list(value: str) -> tuple[str, ...]:
    """An argparse ``type=`` for ``A,B,C``: the non-empty, stripped items."""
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


class HelpFormatter(argparse.HelpFormatter):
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


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line, like every other CLI error."""

    def error(self, message: str) -> NoReturn:
        """Print ``regret-search: error: MESSAGE`` (with where to find help) and exit 2."""
        self.exit(2, f"regret-search: error: {message} (see {self.prog} --help)\n")


def names(values: Sequence[str]) -> str:
    """``"a, b, c"``: allowed values as a help text lists them."""
    return ", ".join(values)


@dataclass(frozen=True)
class HelpLists:
    """The allowed values that help texts list, gathered once for every sub-command.

    Attributes:
        scenarios: The scenario names.
        teams: The team names.
        orderings: The station's orderings.
        presets: The regret presets, with the default named.
        fmt: Keyword arguments of every ``add_parser`` (the help formatter).
    """

    scenarios: str
    teams: str
    orderings: str
    presets: str
    fmt: dict[str, Any] = field(default_factory=lambda: {"formatter_class": HelpFormatter})

    @classmethod
    def of_library(cls) -> HelpLists:
        """The lists of the installed library (its scenarios, teams, orderings, presets)."""
        from regret_search_env.agents.teams import team_names
        from regret_search_env.decision import DEFAULT_PRESET, PRESETS
        from regret_search_env.env.config import SCENARIOS
        from regret_search_env.station import METHODS

        return cls(
            scenarios=names(SCENARIOS),
            teams=names(team_names()),
            orderings=names(METHODS),
            presets=f"{names(PRESETS)} (default: {DEFAULT_PRESET})",
        )


def add_decision_options(
    parser: argparse.ArgumentParser, lists: HelpLists, *, profile: bool = True
) -> None:
    """Add ``--ordering``, ``--regret-preset`` and (``profile``) ``--regret-profile``.

    The options that say how the station orders and how the regret model decides, shared by
    ``run``, ``bench`` and ``train`` so that they read and behave the same everywhere.
    """
    parser.add_argument(
        "--ordering", default="paper", help=f"the station's ordering: {lists.orderings}"
    )
    parser.add_argument(
        "--regret-preset",
        default=None,
        metavar="PRESET",
        help=f"regret parameters: {lists.presets}",
    )
    if profile:
        parser.add_argument(
            "--regret-profile",
            type=Path,
            default=None,
            metavar="PROFILE.json",
            help="a measured person's regret model (regret-search elicit) or the output of "
            "regret-search calibrate, instead of a preset (default: none)",
        )


def profile_model(args: argparse.Namespace) -> Any:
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


def add_first_seed(parser: argparse.ArgumentParser) -> None:
    """``--first-seed``: where the paired seeds start (evaluation seeds only)."""
    from regret_search_env.experiments.seeds import EVALUATION_SEEDS

    parser.add_argument(
        "--first-seed",
        type=non_negative_int,
        default=EVALUATION_SEEDS.start,
        help=f"the first world seed; every seed must be an evaluation seed, in "
        f"[{EVALUATION_SEEDS.start}, {EVALUATION_SEEDS.stop}) (the seeds below tuned the "
        "calibrated preset; training uses the seeds above)",
    )


def add_seeds(parser: argparse.ArgumentParser) -> None:
    """``--seeds`` (how many paired seeds) and ``--first-seed`` (where they start)."""
    parser.add_argument(
        "--seeds", type=positive_int, default=30, help="how many paired seeds, an integer >= 1"
    )
    add_first_seed(parser)


def add_workers(parser: argparse.ArgumentParser, *, backend: bool = True) -> None:
    """``--jobs``, ``--engine`` and, with ``backend``, ``--backend`` and ``--ray-address``."""
    parser.add_argument(
        "--jobs",
        type=positive_int,
        default=None,
        help="worker processes, an integer >= 1 (default: the CPU cores)",
    )
    parser.add_argument(
        "--engine",
        choices=["vector", "env"],
        default="vector",
        help="what plays the episodes: the batched simulator (vector) or one PettingZoo "
        "environment per episode (env); both give the same results, bit for bit",
    )
    if backend:
        parser.add_argument(
            "--backend", choices=["process", "ray"], default="process", help="where episodes run"
        )
        parser.add_argument(
            "--ray-address", default=None, help="ray backend: an existing cluster (default: local)"
        )
