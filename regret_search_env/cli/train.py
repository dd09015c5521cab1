"""``regret-search train``, ``convert-policy``, ``fold-weight``: a policy shared by all robots.

The trainers live in :mod:`regret_search_env.training` (which never imports the CLI);
this module maps the flags onto them, checks that no flag of the other backend is given,
and records the command line in the policy's metadata.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from rich.console import Console

from regret_search_env.cli.args import (
    HelpLists,
    add_decision_options,
    non_negative_int,
    positive_int,
)


def add_parsers(sub: Any, lists: HelpLists) -> None:
    """Add ``train``, ``convert-policy`` and ``fold-weight`` to the sub-commands ``sub``."""
    scenarios = lists.scenarios
    fmt = lists.fmt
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
        "--credit",
        choices=["team", "own"],
        default=None,
        help="whose reward each robot learns from: the team's mean or its own (default: team)",
    )
    tr.add_argument(
        "--reward",
        choices=["mission", "tradeoff", "team", "own"],
        default=None,
        help="what each robot learns from: the mission cost, or the trade-off found - LAMBDA * "
        "services (LAMBDA from --workload-weight); team and own are the deprecated old values "
        "of --credit (default: mission, tradeoff when --workload-weight is given)",
    )
    tr.add_argument(
        "--workload-weight",
        type=float,
        default=None,
        metavar="LAMBDA",
        help="the trade-off's LAMBDA (--reward tradeoff): found - LAMBDA * workload (the "
        "human's services), a real number >= 0 (default: none, train on the mission cost)",
    )
    tr.add_argument(
        "--workload-weight-range",
        default=None,
        metavar="LO,HI",
        help="sb3: train one policy conditioned on the trade-off's LAMBDA instead: every "
        "episode draws LAMBDA uniformly in [LO, HI] (0 <= LO < HI) and the observations carry "
        "it; write a policy of one LAMBDA with fold-weight (default: none)",
    )
    add_decision_options(tr, lists, profile=False)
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
        "--hyper",
        type=hyper_item,
        action="append",
        default=None,
        metavar="KEY=VALUE",
        help="sb3: a hyper-parameter of PPO or DQN (VALUE read as JSON, else as text), "
        "repeated for several, e.g. --hyper learning_rate=3e-4 --hyper gamma=0.99 "
        "(default: the library's PPO_DEFAULTS / DQN_DEFAULTS)",
    )
    tr.add_argument(
        "--engine",
        choices=["vector", "supersuit"],
        default="vector",
        help="sb3: what steps the copies: the batched simulator (in this process) or "
        "SuperSuit's copies of the PettingZoo env (in --num-cpus processes); the same "
        "experience either way",
    )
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

    fold = sub.add_parser(
        "fold-weight",
        help="the policy of one workload weight, from a weight-conditioned policy",
        **fmt,
    )
    fold.add_argument(
        "src", type=Path, metavar="SRC", help="a policy trained with --workload-weight-range"
    )
    fold.add_argument(
        "--weight",
        type=float,
        required=True,
        metavar="LAMBDA",
        help="the workload weight, inside the policy's training range (required)",
    )
    fold.add_argument(
        "--out", type=Path, required=True, metavar="DST", help="directory of the folded policy"
    )
    fold.add_argument("--overwrite", action="store_true", help="replace a policy in DST")


#: The ``train`` flags only one backend reads.
BACKEND_FLAGS = {
    "sb3": (
        "n_envs",
        "num_cpus",
        "checkpoint_freq",
        "tensorboard",
        "no_progress",
        "engine",
        "hyper",
        "workload_weight_range",
    ),
    "rllib": ("ray_address", "num_env_runners", "checkpoint_every"),
}
#: Options the recorded command line always writes out, defaults or not, by backend.
COMMAND_OPTIONS = {
    "sb3": ("algo", "scenario", "station", "timesteps", "seed"),
    "rllib": ("backend", "scenario", "station", "timesteps", "seed"),
}


def hyper_item(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` of ``--hyper``: the key and the value read as JSON (else the text)."""
    key, sep, value = text.partition("=")
    if not sep or not key.isidentifier():
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected KEY=VALUE, KEY a hyper-parameter (e.g. learning_rate=3e-4)"
        )
    try:
        return key, json.loads(value)
    except ValueError:
        return key, value


def hyper_dict(items: list[tuple[str, Any]] | None) -> dict[str, Any] | None:
    """The ``--hyper`` items as a dict (``None`` for none); a key given twice is refused."""
    from regret_search_env._validation import fail

    if not items:
        return None
    out: dict[str, Any] = {}
    for key, value in items:
        if key in out:
            raise fail("--hyper", key, "each hyper-parameter once")
        out[key] = value
    return out


def train_defaults(out: Path) -> dict[str, Any]:
    """Every ``train`` option's default (``out`` given, as the parser requires it)."""
    parser = argparse.ArgumentParser(prog="regret-search")
    add_parsers(parser.add_subparsers(dest="command"), HelpLists.of_library())
    return vars(parser.parse_args(["train", "--out", str(out)]))


def check_backend_flags(args: argparse.Namespace, backend: str) -> None:
    """Refuse a flag of the other backend given a value (it would be silently ignored)."""
    from regret_search_env._validation import fail

    defaults = train_defaults(args.out)
    for other, flags in BACKEND_FLAGS.items():
        if other == backend:
            continue
        for name in flags:
            if getattr(args, name) != defaults[name]:
                flag = "--" + name.replace("_", "-")
                raise fail(flag, getattr(args, name), f"not given with --backend {backend}")


def train_command_line(args: argparse.Namespace, always: tuple[str, ...]) -> str:
    """The ``regret-search train`` command of ``args``: the ``always`` options, non-defaults.

    Recorded in a trained policy's metadata so that it can be reproduced.
    """
    import shlex

    defaults = train_defaults(args.out)
    parts = ["regret-search", "train"]
    for key, value in vars(args).items():
        if key in always or (key != "out" and value != defaults.get(key)):
            flag = "--" + key.replace("_", "-")
            if key == "hyper":
                parts += [x for k, v in value for x in (flag, f"{k}={json.dumps(v)}")]
            else:
                parts += [flag] if value is True else [flag, str(value)]
    return shlex.join([*parts, "--out", str(args.out)])


def resolve_credit_flag(args: argparse.Namespace) -> None:
    """``--reward`` (what is learned) against ``--workload-weight``, and ``--credit`` (whose).

    ``--reward tradeoff`` needs ``--workload-weight``, ``--reward mission`` refuses it, and
    a weight alone means the trade-off. ``--reward team|own`` is the deprecated old name of
    ``--credit`` (a warning line on stderr), refused (one error line) against a different
    ``--credit``. Afterwards ``args.credit`` is set (default ``team``) and ``args.reward`` is
    ``None``: the recorded command line says ``--credit`` and ``--workload-weight``.
    """
    import sys

    from regret_search_env._validation import fail

    ranged = getattr(args, "workload_weight_range", None) is not None
    if ranged and args.workload_weight is not None:
        raise fail(
            "--workload-weight-range",
            args.workload_weight_range,
            "not given with --workload-weight (one LAMBDA, or a policy conditioned on a range)",
        )
    if args.reward == "tradeoff" and args.workload_weight is None and not ranged:
        raise fail(
            "--workload-weight", "missing", "a real number >= 0 with --reward tradeoff (LAMBDA)"
        )
    if args.reward == "mission" and (args.workload_weight is not None or ranged):
        flag = "--workload-weight-range" if ranged else "--workload-weight"
        raise fail(
            flag,
            args.workload_weight_range if ranged else args.workload_weight,
            "none with --reward mission (a weight trains on the trade-off: --reward tradeoff)",
        )
    if args.reward in ("team", "own"):
        if args.credit is not None and args.credit != args.reward:
            raise fail(
                "--reward", args.reward, f"the same as --credit {args.credit} (its old name)"
            )
        print(
            "regret-search: warning: --reward team|own is deprecated and removed in the next "
            f"release: use --credit {args.reward} (whose reward each robot learns from)",
            file=sys.stderr,
        )
        args.credit = args.reward
    args.credit, args.reward = args.credit or "team", None


def cmd_train(args: argparse.Namespace, console: Console) -> int:
    """``regret-search train``: check the flags, train, then say where the policy went."""
    from regret_search_env._validation import fail

    def log(line: str) -> None:
        console.print(line, markup=False, highlight=False)

    resolve_credit_flag(args)

    out = Path(args.out)
    if args.backend == "rllib":
        if args.algo != "ppo":
            raise fail("--algo", args.algo, "ppo (the rllib backend trains ppo only)")
        check_backend_flags(args, "rllib")
        from regret_search_env.training.rllib import train_rllib

        train_rllib(
            args.scenario,
            args.station,
            args.timesteps,
            args.seed,
            args.out,
            ray_address=args.ray_address,
            num_env_runners=args.num_env_runners,
            credit=args.credit,
            workload_weight=args.workload_weight,
            ordering=args.ordering,
            regret_preset=args.regret_preset,
            checkpoint_every=args.checkpoint_every,
            log=log,
            command=train_command_line(args, COMMAND_OPTIONS["rllib"]),
            overwrite=args.overwrite,
        )
        what, resume = "rllib ppo", "RLlib's checkpoint/"
    else:
        check_backend_flags(args, "sb3")
        from regret_search_env.training.sb3 import train

        train(
            args.algo,
            args.scenario,
            args.station,
            args.timesteps,
            args.seed,
            args.out,
            n_envs=args.n_envs,
            num_cpus=args.num_cpus,
            credit=args.credit,
            workload_weight=args.workload_weight,
            ordering=args.ordering,
            regret_preset=args.regret_preset,
            checkpoint_freq=args.checkpoint_freq,
            tensorboard=args.tensorboard,
            progress_bar=not args.no_progress,
            command=train_command_line(args, COMMAND_OPTIONS["sb3"]),
            overwrite=args.overwrite,
            log=log,
            engine=args.engine,
            hyper=hyper_dict(args.hyper),
            weight_range=weight_range(args.workload_weight_range),
        )
        what, resume = args.algo, "SB3's model.zip"
    meta = json.loads((out / "metadata.json").read_text())
    use = (
        f"regret-search fold-weight {out} --weight LAMBDA --out DIR, then --team learned:DIR"
        if meta.get("conditioned")
        else f"use --team learned:{out}"
    )
    log(
        f"{what} trained for {meta['timesteps']:,} robot-steps on the "
        f"{meta['training_signal']} (credit {meta['credit']}) in "
        f"{meta['training_seconds']:.0f} s: {out} (policy.npz, metadata.json; "
        f"{resume} to resume from) - {use}"
    )
    return 0


def weight_range(text: str | None) -> tuple[float, float] | None:
    """``--workload-weight-range LO,HI`` as ``(lo, hi)`` (``None``: not given)."""
    from regret_search_env._validation import fail

    if text is None:
        return None
    parts = text.split(",")
    try:
        lo, hi = (float(x) for x in parts)
    except ValueError as err:
        raise fail("--workload-weight-range", text, "LO,HI: two numbers, 0 <= LO < HI") from err
    if not 0.0 <= lo < hi < float("inf"):
        raise fail("--workload-weight-range", text, "LO,HI: two numbers, 0 <= LO < HI")
    return lo, hi


def cmd_fold_weight(args: argparse.Namespace, console: Console) -> int:
    """``regret-search fold-weight``: the policy of one weight from a conditioned policy."""
    from regret_search_env._validation import fail
    from regret_search_env.training.conditioned import fold_weight

    out = Path(args.out)
    if (out / "policy.npz").exists() and not args.overwrite:
        raise fail("--out", str(out), "a directory without a policy (or --overwrite)")
    fold_weight(args.src, args.weight, out)
    console.print(
        f"folded at LAMBDA = {args.weight:g}: {out} (use --team learned:{out})",
        markup=False,
        highlight=False,
    )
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
