"""Decision models: when should a robot ask the human instead of trusting itself?

A robot whose detection is correct with probability ``p`` chooses between option R (accept
its own detection: cost 0 if right, ``c_w < 0`` if wrong) and option ``H_n`` (the human's
service at line position ``n``: a sure cost ``c_H(n)``). A model turns that choice into a
*net advantage* ``e(n)`` of H over R; the robot asks for the human iff ``e(n) > 0`` (a tie
means indifference and is treated as R). docs/model.md section 4.

Both models are vectorised: every argument broadcasts, so one call evaluates a whole
``robots x positions`` matrix for the station.

**The separable form.** Both models say their net advantage once, as a
:class:`SeparableModel`: a per-robot *weight* ``w(p)`` (:meth:`~SeparableModel.weight_unchecked`),
two per-position *terms* ``qx(c_H), qy(c_H)`` (:meth:`~SeparableModel.terms_unchecked`) and a
*combination rule* (:attr:`~SeparableModel.combine_rule`) that :func:`combine_terms` applies:

* :data:`COMBINE_WEIGHTED` (regret): ``e = w qx + (1 - w) qy``, with ``w = w(p)``,
  ``qx = Q(c_H / c_range)`` and ``qy = Q((c_H - c_w) / c_range)``;
* :data:`COMBINE_SHIFTED` (expected value): ``e = qx - (1 - w) qy``, with ``w = p``,
  ``qx = c_H`` and ``qy = c_w``.

Every path evaluates the same expression on the same floats: the model's own
:meth:`~DecisionModel.net_advantage`, the station's matrix, the environment's step (which
evaluates the weight once per cell and the terms once per line position) and the compiled
line kernel, which is handed the weights, the terms and the rule (the kernel compiles
:func:`combine_terms` itself). Hence the two rules: ``p qx + (1 - p) (qx - c_w)`` equals the
expected value in real arithmetic but not in floating point, and the environment's results
are pinned to the floats of ``c_H - (1 - p) c_w``. A model written as a :class:`SeparableModel`
takes the compiled paths; one that only defines ``_net_advantage`` (or overrides it in a
subclass of a separable model) is evaluated by its own method on the numpy paths
(:meth:`DecisionModel.separable_rule` says which, docs/model.md section 4).
"""

from __future__ import annotations

import json
from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from regret_search_env._validation import check_probabilities, check_real, fail
from regret_search_env.decision.functions import (
    check_q_parameters,
    check_w_parameters,
    probability_weight_unchecked,
    regret_q_unchecked,
)

#: Combination rule ``e = w qx + (1 - w) qy`` of the separable form (the regret model).
COMBINE_WEIGHTED = 0
#: Combination rule ``e = qx - (1 - w) qy`` of the separable form (expected value).
COMBINE_SHIFTED = 1
#: The combination rules a :class:`SeparableModel` may declare (the compiled kernel knows each).
COMBINE_RULES: tuple[int, ...] = (COMBINE_WEIGHTED, COMBINE_SHIFTED)


def combine_terms(rule: int, w: Any, qx: Any, qy: Any) -> Any:
    """The net advantage from the separable form: ``rule`` applied to ``w``, ``qx``, ``qy``.

    Written once for every path: numpy evaluates it on broadcast arrays (the models, the
    environment's matrix), and the station's compiled kernel compiles this very function
    for scalars, so all paths compute the same float64 expression.

    Args:
        rule: :data:`COMBINE_WEIGHTED` or :data:`COMBINE_SHIFTED` (not checked: a hot path;
            :class:`SeparableModel` checks the rule a class declares).
        w: The robots' weights (see :meth:`SeparableModel.weight_unchecked`).
        qx: The first term of each position.
        qy: The second term of each position.
    """
    if rule == COMBINE_WEIGHTED:
        return w * qx + (1.0 - w) * qy
    return qx - (1.0 - w) * qy


class DecisionModel(ABC):
    """Interface shared by every decision model (regret, expected value, fitted ones)."""

    #: Short name used in tables and file names.
    name: ClassVar[str] = "model"

    def net_advantage(
        self,
        p: ArrayLike,
        c_h: ArrayLike,
        c_w: ArrayLike,
        c_range: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """Net advantage ``e`` of the human's service over the robot's own detection.

        Args:
            p: Probability that the robot's detection is correct, in ``[0, 1]``.
            c_h: Sure cost of the human option ``c_H(n)``, finite and ``<= 0``.
            c_w: Cost of a wrong detection, finite and ``< 0``.
            c_range: Normaliser ``> 0``; defaults to ``|c_w|``.

        Returns:
            ``e`` broadcast over the arguments (float64); ``e > 0`` means "ask the human".
        """
        p_arr, ch, cw, cr = check_costs(p, c_h, c_w, c_range)
        return self._net_advantage(p_arr, ch, cw, cr)

    def prefers_human(
        self,
        p: ArrayLike,
        c_h: ArrayLike,
        c_w: ArrayLike,
        c_range: ArrayLike | None = None,
    ) -> NDArray[np.bool_]:
        """Boolean choice: True where the model asks for the human (``e > 0``; ties are R)."""
        return self.net_advantage(p, c_h, c_w, c_range) > 0.0

    def net_advantage_unchecked(
        self,
        p: NDArray[np.float64],
        c_h: NDArray[np.float64],
        c_w: NDArray[np.float64],
        c_range: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """:meth:`DecisionModel.net_advantage` unchecked, for the hot paths (station, agents).

        The arguments must be what :func:`check_costs` returns (float64 arrays, valid
        costs); a subclass defines the model by overriding ``_net_advantage``, which this
        calls.
        """
        return self._net_advantage(p, c_h, c_w, c_range)

    @abstractmethod
    def _net_advantage(
        self,
        p: NDArray[np.float64],
        c_h: NDArray[np.float64],
        c_w: NDArray[np.float64],
        c_range: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Unchecked net advantage, arguments already validated (used in hot paths)."""

    def separable_rule(self) -> int | None:
        """The combination rule under which the fast paths may evaluate this model, or None.

        ``None`` (the default, and the documented fallback): the station and the
        environment evaluate the model by :meth:`net_advantage_unchecked` on a numpy matrix,
        whatever the model computes. :class:`SeparableModel` returns its declared rule, so
        the environment hands its weights and terms to the compiled line kernel.
        """
        return None


class SeparableModel(DecisionModel):
    """A model whose net advantage is ``combine_terms(rule, w(p), qx(c_H), qy(c_H))``.

    A new model of this form is one class: declare :attr:`combine_rule` and define
    :meth:`weight_unchecked` and :meth:`terms_unchecked`; ``_net_advantage`` (and so
    :meth:`~DecisionModel.net_advantage`) follows, and the station's compiled paths take it.
    A subclass that overrides ``_net_advantage`` (or :meth:`combine`) does not say its
    net advantage in this form: :meth:`separable_rule` then returns ``None`` and it is
    evaluated by its own method, never silently by the parent's terms. (To keep a model off
    the compiled paths, write it as a plain :class:`DecisionModel`.)

    Raises:
        TypeError: When a class declares a ``combine_rule`` that is not one of
            :data:`COMBINE_RULES`; when a model whose rule is none of them (none declared,
            or an instance's own) is evaluated or asked for its rule.
    """

    #: The rule of :func:`combine_terms`: one of :data:`COMBINE_RULES` (``None`` only on
    #: this abstract base).
    combine_rule: ClassVar[int | None] = None

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Refuse a class whose declared rule no kernel knows."""
        super().__init_subclass__(**kwargs)
        rule = cls.__dict__.get("combine_rule", COMBINE_RULES[0])
        if type(rule) is not int or rule not in COMBINE_RULES:
            raise TypeError(
                f"{cls.__name__}.combine_rule = {rule!r}: expected one of "
                f"{', '.join(map(str, COMBINE_RULES))} (COMBINE_WEIGHTED, COMBINE_SHIFTED)"
            )

    @abstractmethod
    def weight_unchecked(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """The weight ``w`` of each probability ``p`` (elementwise, ``p`` already valid).

        Must lie in ``[0, 1]`` for the station's shortcuts (rows that do not increase
        along the line) to hold.
        """

    @abstractmethod
    def terms_unchecked(
        self, c_h: NDArray[np.float64], c_w: NDArray[np.float64], c_range: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The two terms ``qx``, ``qy`` of each cost ``c_h`` (elementwise, costs valid).

        They may broadcast (expected value returns ``c_w`` itself as ``qy``).
        """

    def combine(self, w: Any, qx: Any, qy: Any) -> Any:
        """:func:`combine_terms` with this model's rule."""
        return combine_terms(self.combine_rule, w, qx, qy)

    def _declared_rule(self) -> int:
        """:attr:`combine_rule`, checked (an instance may have set its own)."""
        rule = self.combine_rule
        if type(rule) is not int or rule not in COMBINE_RULES:
            raise TypeError(
                f"{type(self).__name__}.combine_rule = {rule!r}: expected one of "
                f"{', '.join(map(str, COMBINE_RULES))} (COMBINE_WEIGHTED, COMBINE_SHIFTED)"
            )
        return rule

    def _net_advantage(self, p, c_h, c_w, c_range):
        self._declared_rule()
        qx, qy = self.terms_unchecked(c_h, c_w, c_range)
        return self.combine(self.weight_unchecked(p), qx, qy)

    def separable_rule(self) -> int | None:
        """:attr:`combine_rule`, unless a subclass replaced the net advantage (then None)."""
        cls = type(self)
        if (
            cls._net_advantage is not SeparableModel._net_advantage
            or cls.combine is not SeparableModel.combine
            or cls.net_advantage_unchecked is not DecisionModel.net_advantage_unchecked
            or self.combine_rule is None
        ):
            return None
        return self._declared_rule()


@dataclass(frozen=True)
class ExpectedValueModel(SeparableModel):
    """Expected value: ``e_v(n) = c_H(n) - (1 - p) c_w``; choose H iff ``e_v(n) > 0``.

    The risk-neutral baseline of the paper: the human is worth asking whenever the expected
    cost of a wrong detection exceeds the cost of waiting for them.
    """

    name: ClassVar[str] = "ev"
    combine_rule: ClassVar[int | None] = COMBINE_SHIFTED

    def weight_unchecked(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """``w = p`` itself (the same array, not a copy)."""
        return p

    def terms_unchecked(
        self, c_h: NDArray[np.float64], c_w: NDArray[np.float64], c_range: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``qx = c_H`` and ``qy = c_w`` (as given): ``e = c_H - (1 - p) c_w``."""
        return c_h, c_w


@dataclass(frozen=True)
class RegretModel(SeparableModel):
    """Extended regret theory (docs/model.md section 4).

    ``e_r(n) = w(p) Q(c_H(n) / c_range) + (1 - w(p)) Q((c_H(n) - c_w) / c_range)``

    with ``Q(D) = alpha1 sinh(alpha2 D) + alpha3 D`` and
    ``w(p) = gamma0 + gamma1 exp(-beta1 (-ln p) ** beta2)``. In the state where the robot's
    detection is right (weight ``w(p)``) the human's service brings the regret ``Q(c_H)``; in
    the state where it is wrong it brings the rejoicing ``Q(c_H - c_w)``. Because Q is convex
    for gains and concave for losses, large regrets loom larger than expected value says, so
    the same person can be risk-averse when the human is cheap and risk-seeking when they are
    expensive: the paper's central claim.

    Use :meth:`preset` for the published parameter sets. All parameters are validated: the
    alphas in ``(0, 1e100]``, ``beta1, beta2 > 0``, ``gamma0 >= 0``, ``gamma1 > 0``,
    ``gamma0 + gamma1 <= 1``.
    """

    alpha1: float
    alpha2: float
    alpha3: float
    beta1: float
    beta2: float
    gamma0: float = 0.0
    gamma1: float = 1.0

    name: ClassVar[str] = "regret"
    combine_rule: ClassVar[int | None] = COMBINE_WEIGHTED

    def __post_init__(self) -> None:
        a1, a2, a3 = check_q_parameters(self.alpha1, self.alpha2, self.alpha3)
        b1, b2, g0, g1 = check_w_parameters(self.beta1, self.beta2, self.gamma0, self.gamma1)
        for key, value in zip(
            ("alpha1", "alpha2", "alpha3", "beta1", "beta2", "gamma0", "gamma1"),
            (a1, a2, a3, b1, b2, g0, g1),
            strict=True,
        ):
            object.__setattr__(self, key, value)

    # -- the two functions -------------------------------------------------------------
    def Q(self, d: ArrayLike) -> NDArray[np.float64]:
        """The regret function ``Q(D)`` with this model's alphas."""
        x = np.asarray(d, dtype=np.float64)
        if np.isnan(x).any():
            raise fail("d", x, "real numbers (no NaN)")
        return regret_q_unchecked(x, self.alpha1, self.alpha2, self.alpha3)

    def w(self, p: ArrayLike) -> NDArray[np.float64]:
        """The probability weight ``w(p)`` with this model's betas and gammas."""
        return probability_weight_unchecked(
            check_probabilities("p", p), self.beta1, self.beta2, self.gamma0, self.gamma1
        )

    # The separable form (module docstring): e = w q_right + (1 - w) q_wrong. The
    # environment evaluates ``w`` once per cell and the regrets once per line position.
    def weight_unchecked(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """``w(p)`` without validating ``p`` (a hot path's already valid probabilities)."""
        return probability_weight_unchecked(p, self.beta1, self.beta2, self.gamma0, self.gamma1)

    def terms_unchecked(
        self, c_h: NDArray[np.float64], c_w: NDArray[np.float64], c_range: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The two regrets ``Q(c_H / c_range)`` and ``Q((c_H - c_w) / c_range)``."""
        return self.regrets_unchecked(c_h, c_w, c_range)

    def regrets_unchecked(
        self, c_h: NDArray[np.float64], c_w: np.float64, c_range: np.float64
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``Q(c_H / c_range)`` and ``Q((c_H - c_w) / c_range)`` without validation.

        The regret of a service when the robot is right, and the rejoicing when it is
        wrong, elementwise over the costs ``c_h`` (the terms of :meth:`terms_unchecked`).
        """
        with np.errstate(over="ignore"):  # huge costs over a tiny range: clipped in Q
            d_right = c_h / c_range
            d_wrong = (c_h - c_w) / c_range
        q_right = regret_q_unchecked(d_right, self.alpha1, self.alpha2, self.alpha3)
        q_wrong = regret_q_unchecked(d_wrong, self.alpha1, self.alpha2, self.alpha3)
        return q_right, q_wrong

    # -- presets and profiles ----------------------------------------------------------
    @classmethod
    def preset(cls, name: str) -> RegretModel:
        """Return a named parameter set; see :data:`regret_search_env.decision.PRESETS`."""
        from regret_search_env.decision.presets import PRESETS

        if name not in PRESETS:
            raise fail("preset", name, "one of " + ", ".join(repr(k) for k in PRESETS))
        return cls(**PRESETS[name])

    def params(self) -> dict[str, float]:
        """The seven parameters as a plain dict (JSON-serialisable)."""
        return asdict(self)

    def to_json(self, path: str | Path) -> None:
        """Write the parameters to a JSON file readable by :meth:`from_json`."""
        Path(path).write_text(json.dumps({"model": "regret", "params": self.params()}, indent=2))

    @classmethod
    def from_json(cls, path: str | Path) -> RegretModel:
        """Read parameters written by :meth:`to_json` (or any file with a ``params`` dict).

        Raises:
            ValueError: Naming the path, when the file cannot be read, is not JSON (a
                truncated file, say) or holds no object of parameters, or names a key that is
                no parameter; or naming a parameter out of its range.
        """
        where = str(path)
        data = _read_json("path", path, "a JSON file written by RegretModel.to_json")
        params = data.get("params", data) if isinstance(data, dict) else None
        if not isinstance(params, dict):
            raise fail("path", where, "a JSON object with a 'params' object")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(params) - known)
        if unknown:
            raise fail(f"{where!r} params", unknown[0], "one of " + ", ".join(sorted(known)))
        return cls(**params)

    @classmethod
    def from_profile(cls, path: str | Path) -> RegretModel:
        """Read the regret model of a measured person, a profile of ``regret-search elicit``.

        The profile's ``params`` were fitted with ``alpha1 = 1`` (choices only reveal the
        model up to a positive scale, which changes no decision and no ordering of the
        station); ``tau``, the intervals and the answers it also holds are not needed here.
        Any JSON file with ``"model": "regret"`` (or no ``model``) and a ``params`` dict of
        the model's parameters is accepted, so files of :meth:`to_json` are too.

        Raises:
            ValueError: Naming the path, when the file cannot be read, is not JSON, is the
                profile of another model or lacks parameters; or naming a parameter out of
                its range.
        """
        where = str(path)
        data = _read_json("profile", path, "a JSON file written by regret-search elicit")
        if not isinstance(data, dict) or not isinstance(data.get("params"), dict):
            raise fail("profile", where, "a JSON object with a 'params' object")
        if data.get("model", "regret") != "regret":
            raise fail(f"profile {where!r} model", data.get("model"), "'regret'")
        params = data["params"]
        required = ("alpha1", "alpha2", "alpha3", "beta1", "beta2")
        missing = [k for k in required if k not in params]
        if missing:
            raise fail(f"profile {where!r} params", sorted(params), f"all of {required}")
        names = (*required, "gamma0", "gamma1")
        return cls(**{k: params[k] for k in names if k in params})


def check_costs(
    p: ArrayLike, c_h: ArrayLike, c_w: ArrayLike, c_range: ArrayLike | None
) -> tuple[NDArray[np.float64], ...]:
    """Validate the arguments of ``net_advantage`` and return them as float64 arrays.

    Raises the library's ``ValueError`` naming the argument (``p``, ``c_h``, ``c_w``,
    ``c_range``), its value and the allowed range.
    """
    p_arr = check_probabilities("p", p)
    ch = np.asarray(c_h, dtype=np.float64)
    if ch.size and (not np.isfinite(ch).all() or ch.max() > 0.0):
        raise fail("c_h", ch if ch.ndim else float(ch), "finite costs <= 0")
    cw = np.asarray(c_w, dtype=np.float64)
    if cw.size and (not np.isfinite(cw).all() or cw.max() >= 0.0):
        raise fail("c_w", cw if cw.ndim else float(cw), "finite costs < 0")
    if c_range is None:
        cr = np.abs(cw)
    else:
        cr = np.asarray(c_range, dtype=np.float64)
        if cr.size and (not np.isfinite(cr).all() or cr.min() <= 0.0):
            raise fail("c_range", cr if cr.ndim else float(cr), "finite reals > 0")
    return p_arr, ch, cw, cr


def check_cost_scalars(c_w: float, c_range: float | None) -> tuple[float, float]:
    """Validate scalar ``c_w < 0`` and ``c_range > 0`` (default ``|c_w|``)."""
    cw = check_real("c_w", c_w, high=0.0, high_open=True)
    cr = abs(cw) if c_range is None else check_real("c_range", c_range, low=0.0, low_open=True)
    return cw, cr


def _read_json(field: str, path: str | Path, expected: str) -> Any:
    """The JSON value in ``path``; a ``ValueError`` naming ``field`` if it cannot be read."""
    try:
        return json.loads(Path(path).read_text())
    except OSError as exc:
        raise fail(field, str(path), f"a readable file ({exc.strerror})") from None
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise fail(field, str(path), expected) from None
