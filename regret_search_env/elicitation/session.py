"""The terminal loop of ``regret-search elicit`` around an :class:`Elicitation`.

:func:`run_session` asks the questions of an
:class:`~regret_search_env.elicitation.questionnaire.Elicitation` on a terminal (or any pair
of text streams), saves the answers after every question to ``PROFILE.json.partial``
(:func:`partial_path`; written through a fresh temporary file beside it, then renamed, mode
0600) and resumes from it, then fits the answers and writes the profile.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from regret_search_env._validation import check_choice, check_int
from regret_search_env.decision.fit import WEIGHTS, FitResult
from regret_search_env.elicitation.questionnaire import (
    DEFAULT_BLOCKS,
    DEFAULT_STEPS,
    H_ANSWERS,
    HELP_ANSWERS,
    HINT,
    QUIT_ANSWERS,
    R_ANSWERS,
    Block,
    Elicitation,
    degeneracy,
)
from regret_search_env.files import write_atomic


def partial_path(out: str | Path) -> Path:
    """Where a session's answers are kept until the profile is written."""
    out = Path(out)
    return out.with_name(out.name + ".partial")


def _write_json(path: Path, data: dict[str, Any]) -> None:
    """Write JSON atomically (a cut session never leaves a half-written file).

    :func:`~regret_search_env.files.write_atomic` never opens a planted file or symlink;
    the answers are personal data, so the file is private to the user (mode 0600).
    """
    write_atomic(path, json.dumps(data, indent=2), mode=0o600)


def _progress_line(done: int, total: int, width: int = 30) -> str:
    filled = round(width * done / total) if total else width
    return f"[{'#' * filled}{'-' * (width - filled)}] {done}/{total}"


def _isatty(stream: Any) -> bool:
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty and isatty())
    except ValueError:  # a closed stream
        return False


class _Terminal:
    """Prompts, progress and line input on a pair of text streams."""

    def __init__(self, stdin: TextIO, stdout: TextIO) -> None:
        self.stdin, self.stdout = stdin, stdout
        self.tty = _isatty(stdout)
        self.console = None
        if self.tty:
            from rich.console import Console

            self.console = Console(file=stdout, highlight=False)

    def say(self, text: str = "") -> None:
        self.stdout.write(text + "\n")
        self.stdout.flush()

    def progress(self, done: int, total: int) -> None:
        if self.console is not None:
            from rich.progress_bar import ProgressBar
            from rich.table import Table

            row = Table.grid(padding=(0, 1))
            row.add_row(ProgressBar(total=total, completed=done, width=40), f"{done}/{total}")
            self.console.print(row)
        else:
            self.say(_progress_line(done, total))

    def ask(self, prompt: str) -> str | None:
        """One line of input without its newline; ``None`` at end of input."""
        if self.tty and self.stdin is sys.stdin and self.stdout is sys.stdout:
            try:
                return input(prompt)
            except EOFError:
                return None
        self.stdout.write(prompt)
        self.stdout.flush()
        line = self.stdin.readline()
        if line == "":
            return None
        line = line.rstrip("\r\n")
        if not _isatty(self.stdin):  # echo piped answers, so the transcript reads as typed
            self.stdout.write(line + "\n")
            self.stdout.flush()
        return line


INTRO = """\
Measuring how you trade a sure cost against a risk.

A robot searching for objects is not sure of its detections. For each question, choose:
  H  ask the human (a sure cost: the human's time), or
  R  trust the robot (no cost if it is right, a larger loss if it is wrong).
There are no right answers: choose what you would prefer. Type H or R and press Enter
(Q stops; your answers are kept and the same command resumes)."""


def run_session(
    out: str | Path,
    stdin: TextIO | None = None,
    stdout: TextIO | None = None,
    *,
    weight: str = "affine",
    steps: int = DEFAULT_STEPS,
    blocks: Sequence[Block] = DEFAULT_BLOCKS,
    interval: str = "profile",
    n_boot: int = 40,
    restart: bool = False,
    seed: int = 0,
) -> int:
    """Run (or resume) the questionnaire, then fit and write the profile ``out``.

    Args:
        out: The profile to write (JSON). Answers are kept in ``out + ".partial"`` after
            every question; an existing partial file is resumed.
        stdin: Where answers are read (default ``sys.stdin``).
        stdout: Where questions are written (default ``sys.stdout``).
        weight: Form of the fitted weight, ``"affine"`` or ``"prelec"``.
        steps: Bisection questions per block (a new session only).
        blocks: The questionnaire's blocks (a new session only).
        interval: The fit's intervals: ``"profile"``, ``"bootstrap"`` or ``"parametric"``.
        n_boot: Bootstrap replicates (the bootstrap intervals only).
        restart: Discard a partial session and an existing profile, and start anew.
        seed: Seed of the fit.

    Returns:
        The exit status: 0 when the profile was written or the person stopped with Q
        (answers kept; the same command resumes), 1 when the session was cut (end of input
        or Ctrl-C; answers kept), 2 when there was nothing to do (a profile already
        exists) or the saved session could not be read.
    """
    check_choice("weight", weight, WEIGHTS)
    check_choice("interval", interval, ("profile", "bootstrap", "parametric"))
    check_int("steps", steps, low=1, high=30)
    check_int("n_boot", n_boot, low=2)
    check_int("seed", seed, low=0)
    out = Path(out)
    term = _Terminal(stdin or sys.stdin, stdout or sys.stdout)
    partial = partial_path(out)
    if restart:
        partial.unlink(missing_ok=True)
    if partial.exists():
        try:
            session = Elicitation.from_state(json.loads(partial.read_text()), str(partial))
        except (ValueError, OSError) as exc:
            term.say(f"cannot resume from {partial}: {exc}")
            term.say("(move it away, or pass --restart to discard it)")
            return 2
        term.say(f"Resuming the session in {partial}: {session.done} of {session.total} answered.")
    elif out.exists() and not restart:
        term.say(f"{out} exists already; pass --restart to measure again and overwrite it.")
        return 2
    else:
        session = Elicitation(blocks, steps=steps)
        out.parent.mkdir(parents=True, exist_ok=True)
        _write_json(partial, session.state())
    term.say(INTRO)
    try:
        while (q := session.next_question()) is not None:
            term.say()
            term.progress(session.done, session.total)
            term.say(f"Question {q.index + 1} of {session.total}")
            term.say(q.text())
            choice = _read_choice(term)
            if choice is None or choice == "quit":
                status = 0 if choice == "quit" else 1
                return _stopped(term, session, partial, status)
            session.answer(choice)
            _write_json(partial, session.state())
    except KeyboardInterrupt:
        return _stopped(term, session, partial)
    term.progress(session.done, session.total)
    term.say("All questions answered. Fitting your profile...")
    try:
        regret, ev = session.fit(weight=weight, interval=interval, n_boot=n_boot, seed=seed)
    except KeyboardInterrupt:
        return _stopped(term, session, partial)
    _write_json(out, session.profile(regret, ev))
    partial.unlink(missing_ok=True)
    _report(term, regret, ev, out, session.answers)
    return 0


def _read_choice(term: _Terminal) -> bool | str | None:
    """Read until a valid answer: True (H), False (R), ``"quit"`` (Q), None (end of input)."""
    while True:
        line = term.ask("Your choice [H/R, Q to stop]: ")
        if line is None:
            return None
        word = line.strip().lower()
        if word in H_ANSWERS:
            return True
        if word in R_ANSWERS:
            return False
        if word in QUIT_ANSWERS:
            return "quit"
        term.say(HINT if word not in HELP_ANSWERS else INTRO)


def _stopped(term: _Terminal, session: Elicitation, partial: Path, status: int = 1) -> int:
    _write_json(partial, session.state())
    term.say()
    term.say(
        f"Stopped after {session.done} of {session.total} questions; your answers are kept "
        f"in {partial}. Run the same command again to resume "
        f"(regret-search elicit --out {partial.with_name(partial.name[: -len('.partial')])})."
    )
    return status


def _report(
    term: _Terminal,
    regret: FitResult,
    ev: FitResult,
    out: Path,
    answers: Sequence[dict[str, Any]] = (),
) -> None:
    lines = [f"Profile written to {out} ({regret.n} answers; alpha1 = 1 by normalisation)."]
    for key in ("alpha2", "alpha3", "beta1", "beta2", "gamma0", "gamma1", "tau"):
        if key in regret.intervals:
            value = regret.tau if key == "tau" else regret.params[key]
            lo, hi = regret.intervals[key]
            lines.append(f"  {key:7s} {value:10.4g}   [{lo:.4g}, {hi:.4g}]")
    lines.append(
        f"  regret fit: log-likelihood {regret.log_likelihood:.2f}, AIC {regret.aic:.1f}, "
        f"BIC {regret.bic:.1f}"
    )
    lines.append(
        f"  expected value: log-likelihood {ev.log_likelihood:.2f}, AIC {ev.aic:.1f}, "
        f"BIC {ev.bic:.1f}"
    )
    better = "the regret model" if regret.aic < ev.aic else "expected value"
    lines.append(f"  by AIC your choices are better described by {better}.")
    reasons = degeneracy(regret, answers)
    if reasons:
        advice = (
            "expected value describes these choices better (use an ev team)"
            if ev.aic < regret.aic
            else "answer again with --restart, choosing as you would in each case"
        )
        lines.append(
            "WARNING: degenerate fit, its regret parameters do not describe this person: "
            + "; ".join(reasons)
            + f'. The profile is marked "degenerate"; {advice}.'
        )
    term.say("\n".join(lines))
