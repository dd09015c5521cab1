"""``regret-search elicit``: measure a person's regret model with a terminal questionnaire.

Every question is a choice between a sure cost and a risky one, the robot's dilemma of
docs/model.md section 3 put to the person: a robot's detection is right with probability ``p``;
**H** (ask the human) loses ``|c_H|`` points for sure, **R** (trust the robot) loses nothing
if the robot is right and ``|c_w|`` points if it is wrong.

The questionnaire follows the approach of the lab's measurement instrument: *probability
questions* vary ``p`` at a fixed cost pair, which traces the weight ``w``, and *cost
questions* vary the sure cost ``c_H`` at a fixed ``p``, over several stakes ``c_w``, which
traces the regret function ``Q``. Each question block brackets the person's indifference
point by bisection (a choice of H at ``p`` puts the indifference probability above ``p``; a
choice of H at ``|c_H|`` puts the indifference cost above it); the blocks are interleaved
so that no block is asked twice in a row.

Every stake is expressed against one instrument range ``c_range = 100`` points: a
question with ``c_w = -100`` is the environment's situation (``c_range = |c_w|``, a wrong
detection costs one range), the others probe Q below and above it. Environment costs map
to the instrument by ``D = cost / c_range``.

Answers are saved after every question to ``PROFILE.json.partial`` (written through a
fresh temporary file beside it, then renamed: a symlink planted anywhere is never followed);
running the same command again resumes from it. ``Q`` stops with exit status 0 and says how
to resume. At the end the answers are fitted by maximum likelihood
(:func:`regret_search_env.decision.fit`, the regret model and expected value) and the
profile is written to ``PROFILE.json``, readable by
:meth:`regret_search_env.decision.RegretModel.from_profile` (and ``from_json``). A fit that
says little about the person (:func:`degeneracy`: every answer the same, a huge noise
``tau`` or linear term ``alpha3``) is reported
with a warning line and marked ``"degenerate": true`` in the profile, with its reasons.

Layout: :class:`Elicitation` holds the state and the question logic (no terminal needed);
:func:`~regret_search_env.elicitation.session.run_session` is the thin terminal loop
around it; :class:`SimulatedRespondent` answers like a known model, for tests and
demonstrations.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from typing import Any

import numpy as np
from scipy.special import expit

from regret_search_env._validation import check_choice, check_int, check_real, fail
from regret_search_env.decision import DecisionModel
from regret_search_env.decision.fit import FitResult, fit

#: The instrument's range: every question's costs are normalised by it.
INSTRUMENT_RANGE = 100.0
#: Version of the questionnaire and of the files it writes.
INSTRUMENT_VERSION = 1
#: Bisection steps per block by default.
DEFAULT_STEPS = 4

H_ANSWERS = frozenset({"h", "human", "1"})
R_ANSWERS = frozenset({"r", "robot", "2"})
QUIT_ANSWERS = frozenset({"q", "quit", "exit", "stop"})
HELP_ANSWERS = frozenset({"?", "help"})
#: Above these, a fitted regret model is degenerate (see :func:`degeneracy`): ``tau`` and
#: ``alpha3`` in units of ``alpha1 = 1`` (Q(1) is about 1 to 10 for a plausible person).
DEGENERATE_TAU = 1e3
DEGENERATE_ALPHA3 = 1e3
HINT = (
    "Please type H (or 1) to ask the human, R (or 2) to trust the robot, "
    "or Q to stop and resume later."
)


@dataclass(frozen=True)
class Block:
    """A sequence of questions bracketing one indifference point.

    ``kind="probability"``: ``p`` varies in ``(0, 1)`` at the fixed ``c_h`` and ``c_w``.
    ``kind="cost"``: ``|c_H|`` varies in ``(0, |c_w|)`` at the fixed ``p`` and ``c_w``.
    """

    kind: str
    c_w: float
    p: float | None = None
    c_h: float | None = None

    def __post_init__(self) -> None:
        check_choice("block kind", self.kind, ("probability", "cost"))
        check_real("block c_w", self.c_w, high=0.0, high_open=True)
        if self.kind == "probability":
            if self.c_h is None or self.p is not None:
                raise fail("block", self, "a probability block with c_h set and p unset")
            check_real("block c_h", self.c_h, low=self.c_w, high=0.0, low_open=True, high_open=True)
        else:
            if self.p is None or self.c_h is not None:
                raise fail("block", self, "a cost block with p set and c_h unset")
            check_real("block p", self.p, low=0.0, high=1.0, low_open=True, high_open=True)

    @property
    def span(self) -> tuple[float, float]:
        """Initial bracket of the varied quantity: ``p`` or ``|c_H|``."""
        return (0.0, 1.0) if self.kind == "probability" else (0.0, -self.c_w)


#: The default questionnaire, 18 blocks: 6 probability blocks (the weight: five sure costs at
#: the environment's stake ``c_w = -100`` and one at twice it) and 12 cost blocks (Q: robot
#: accuracies 20%, 50%, 80% and 95%, each at the stakes 200, 100 and 30 points).
DEFAULT_BLOCKS: tuple[Block, ...] = (
    *(Block("probability", -100.0, c_h=c) for c in (-10.0, -30.0, -50.0, -70.0, -90.0)),
    Block("probability", -200.0, c_h=-60.0),
    *(Block("cost", c_w, p=p) for p in (0.2, 0.5, 0.8, 0.95) for c_w in (-200.0, -100.0, -30.0)),
)


@dataclass(frozen=True)
class Question:
    """One question: choose H (a sure ``c_h``) or R (0 with probability ``p``, else ``c_w``)."""

    index: int
    block: int
    step: int
    kind: str
    p: float
    c_h: float
    c_w: float
    c_range: float = INSTRUMENT_RANGE

    def text(self) -> str:
        """The question as shown to the person."""
        right, wrong = _percent(self.p), _percent(1.0 - self.p)
        return (
            f"A robot's detection is correct with probability {right}.\n"
            f"  H  ask the human to check it: you lose {_points(self.c_h)} for sure\n"
            f"  R  trust the robot: you lose nothing if it is right ({right}),\n"
            f"     {_points(self.c_w)} if it is wrong ({wrong})"
        )


def _percent(p: float) -> str:
    return f"{100.0 * p:.1f}%"


def _points(cost: float) -> str:
    return f"{abs(cost):.1f} points"


class Elicitation:
    """State and question logic of the questionnaire (no terminal involved).

    Blocks are interleaved round-robin; each asks ``steps`` bisection questions. Use
    :meth:`next_question` and :meth:`answer`; :meth:`state` and :meth:`from_state` save and
    restore a session (answers are replayed and checked against the questions they answer).
    """

    def __init__(
        self,
        blocks: Sequence[Block] = DEFAULT_BLOCKS,
        steps: int = DEFAULT_STEPS,
        c_range: float = INSTRUMENT_RANGE,
    ) -> None:
        """Start an empty session with ``blocks`` (at least one) of ``steps`` questions each."""
        self.blocks = tuple(blocks)
        if not self.blocks or not all(isinstance(b, Block) for b in self.blocks):
            raise fail("blocks", blocks, "a non-empty sequence of Block")
        self.steps = check_int("steps", steps, low=1, high=30)
        self.c_range = check_real("c_range", c_range, low=0.0, low_open=True)
        self.brackets = [list(b.span) for b in self.blocks]
        self.answers: list[dict[str, Any]] = []

    # -- progress --------------------------------------------------------------------
    @property
    def total(self) -> int:
        """Number of questions of the whole session."""
        return len(self.blocks) * self.steps

    @property
    def done(self) -> int:
        """Questions answered so far."""
        return len(self.answers)

    @property
    def finished(self) -> bool:
        """Whether every question has been answered."""
        return self.done >= self.total

    # -- the questions ---------------------------------------------------------------
    def next_question(self) -> Question | None:
        """The next question to ask (``None`` when the session is complete)."""
        if self.finished:
            return None
        i = self.done
        b = i % len(self.blocks)
        block = self.blocks[b]
        lo, hi = self.brackets[b]
        mid = 0.5 * (lo + hi)
        # asked exactly as shown: p to 0.1%, costs to 0.1 point, never at the range's ends
        if block.c_h is not None:  # a probability block
            p, c_h = min(max(round(mid, 3), 0.001), 0.999), float(block.c_h)
        else:
            assert block.p is not None
            p, c_h = float(block.p), -min(max(round(mid, 1), 0.1), -block.c_w - 0.1)
        return Question(
            i, b, i // len(self.blocks), block.kind, p, c_h + 0.0, block.c_w, self.c_range
        )

    def answer(self, chose_human: bool) -> Question:
        """Record the answer to :meth:`next_question` and narrow its block's bracket."""
        q = self.next_question()
        if q is None:
            raise fail("answer", chose_human, "no answer: the session is complete")
        if not isinstance(chose_human, (bool, np.bool_)):
            raise fail("chose_human", chose_human, "True (H) or False (R)")
        value = q.p if q.kind == "probability" else -q.c_h
        # H at p: indifference probability above p; H at |c_H|: indifference cost above it
        self.brackets[q.block][0 if chose_human else 1] = value
        self.answers.append({**asdict(q), "choice": "H" if chose_human else "R"})
        return q

    # -- data and results ------------------------------------------------------------
    def data(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The answers as arrays ``(p, c_h, c_w, chose_human)``."""
        p = np.array([a["p"] for a in self.answers], dtype=np.float64)
        c_h = np.array([a["c_h"] for a in self.answers], dtype=np.float64)
        c_w = np.array([a["c_w"] for a in self.answers], dtype=np.float64)
        y = np.array([a["choice"] == "H" for a in self.answers], dtype=bool)
        return p, c_h, c_w, y

    def indifference(self) -> list[dict[str, Any]]:
        """Each block with the bracket ``[low, high]`` of its indifference point so far."""
        return [
            {
                **asdict(b),
                "varied": "p" if b.kind == "probability" else "|c_h|",
                "bracket": list(br),
            }
            for b, br in zip(self.blocks, self.brackets, strict=True)
        ]

    def fit(
        self,
        weight: str = "affine",
        interval: str = "profile",
        n_boot: int = 40,
        seed: int = 0,
    ) -> tuple[FitResult, FitResult]:
        """Fit the regret model and expected value to the answers.

        Profile-likelihood intervals by default: they stay valid for the adaptive
        questions (the likelihood does not depend on how the questions were chosen) and,
        for a respondent who never contradicts themself, span the parameters consistent
        with every answer.
        """
        if not self.answers:
            raise fail("answers", 0, "at least one answer before fitting")
        p, c_h, c_w, y = self.data()
        kw: dict[str, Any] = {
            "c_range": self.c_range,
            "interval": interval,
            "n_boot": n_boot,
            "seed": seed,
        }
        regret = fit(p, c_h, c_w, y, model="regret", weight=weight, **kw)
        ev = fit(p, c_h, c_w, y, model="ev", **kw)
        return regret, ev

    def profile(self, regret: FitResult, ev: FitResult) -> dict[str, Any]:
        """The profile written to ``PROFILE.json``: the regret fit, the ev fit, the answers.

        ``degenerate`` and ``degenerate_reasons`` say whether the regret fit describes the
        person at all (see :func:`degeneracy`).
        """
        reasons = degeneracy(regret, self.answers)
        return {
            **regret.to_dict(),
            "degenerate": bool(reasons),
            "degenerate_reasons": reasons,
            "ev_fit": ev.to_dict(),
            "preferred_by_aic": "regret" if regret.aic < ev.aic else "ev",
            "instrument": self.design(),
            "indifference": self.indifference(),
            "answers": list(self.answers),
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        }

    # -- saving and resuming ---------------------------------------------------------
    def design(self) -> dict[str, Any]:
        """The questionnaire's design (what a saved session must match to resume)."""
        return {
            "name": "regret-search elicit",
            "version": INSTRUMENT_VERSION,
            "c_range": self.c_range,
            "steps": self.steps,
            "blocks": [asdict(b) for b in self.blocks],
        }

    def state(self) -> dict[str, Any]:
        """A JSON-serialisable snapshot: the design and the answers so far."""
        return {"instrument": self.design(), "answers": list(self.answers)}

    @classmethod
    def from_state(cls, state: dict[str, Any], source: str = "state") -> Elicitation:
        """Rebuild a session from :meth:`state`, replaying and checking every answer."""
        try:
            design = state["instrument"]
            if design.get("version") != INSTRUMENT_VERSION:
                raise ValueError(f"questionnaire version {design.get('version')!r}")
            blocks = [Block(**b) for b in design["blocks"]]
            session = cls(blocks, steps=design["steps"], c_range=design["c_range"])
            answers = list(state["answers"])
        except (AttributeError, KeyError, TypeError, ValueError) as exc:
            raise fail(source, str(exc), "a saved elicitation session") from None
        for i, a in enumerate(answers):
            q = session.next_question()
            if q is None or not _answers(a, q):
                raise fail(f"{source} answer {i}", a, f"the answer to question {q}")
            session.answer(a["choice"] == "H")
        return session


def degeneracy(regret: FitResult, answers: Sequence[dict[str, Any]]) -> list[str]:
    """Why a regret fit says little about the person (empty: nothing found).

    A fit is degenerate when the answers do not pin the model down, so that its parameters
    are whatever the optimiser stopped at: every answer the same option (nothing was traded
    off), a noise ``tau`` above :data:`DEGENERATE_TAU` (the choices look random to the
    model), a linear term ``alpha3`` above :data:`DEGENERATE_ALPHA3` (Q is a straight line
    scaled out of any plausible range). These are checks of the result, not a test of
    significance; respondents simulated from the presets pass them
    (``tests/test_elicit.py``). Wide intervals alone are not flagged: a consistent person
    often leaves ``alpha3`` or ``tau`` unbounded on one side (``FitResult.at_bound``).
    """
    reasons = []
    choices = {a.get("choice") for a in answers}
    if len(answers) > 1 and len(choices) == 1:
        reasons.append(f"all {len(answers)} answers were {choices.pop()}")
    if regret.tau > DEGENERATE_TAU:
        reasons.append(
            f"tau = {regret.tau:.3g} > {DEGENERATE_TAU:g}: the choices barely follow the "
            "stakes, or the scale of Q is not identified"
        )
    alpha3 = regret.params.get("alpha3", 0.0)
    if alpha3 > DEGENERATE_ALPHA3:
        reasons.append(
            f"alpha3 = {alpha3:.3g} > {DEGENERATE_ALPHA3:g}: the sinh term of Q is lost "
            "against the linear one (a search bound)"
        )
    return reasons


def _answers(record: Any, q: Question) -> bool:
    """Whether a saved answer ``record`` answers question ``q``."""
    if not isinstance(record, dict) or record.get("choice") not in ("H", "R"):
        return False
    try:
        return all(
            math.isclose(float(record[k]), getattr(q, k), abs_tol=1e-9) for k in ("p", "c_h", "c_w")
        )
    except (KeyError, TypeError, ValueError):
        return False


# -- a simulated respondent --------------------------------------------------------------
class SimulatedRespondent:
    """Answers questions like a known decision model.

    Deterministic (``tau=None``: H iff ``e > 0``) or logistic (H with probability
    ``expit(e / tau)``, seeded).
    """

    def __init__(self, model: DecisionModel, tau: float | None = None, seed: int = 0) -> None:
        """Answer with ``model``; ``tau`` in the units of its net advantage."""
        if not isinstance(model, DecisionModel):
            raise fail("model", model, "a DecisionModel")
        self.model = model
        self.tau = None if tau is None else check_real("tau", tau, low=0.0, low_open=True)
        self.rng = np.random.default_rng(seed)

    def chooses_human(self, q: Question) -> bool:
        """The respondent's choice for question ``q``."""
        e = float(self.model.net_advantage(q.p, q.c_h, q.c_w, q.c_range))
        if self.tau is None:
            return e > 0.0
        return bool(self.rng.random() < expit(e / self.tau))

    def script(self, session: Elicitation | None = None) -> list[str]:
        """The lines (``"h"``/``"r"``) this respondent types through a whole session.

        The questionnaire is deterministic given the answers, so the script can be
        computed in advance and piped into ``regret-search elicit``. ``session`` (default
        a fresh default questionnaire) is advanced to its end.
        """
        session = session or Elicitation()
        lines = []
        while (q := session.next_question()) is not None:
            h = self.chooses_human(q)
            session.answer(h)
            lines.append("h" if h else "r")
        return lines
