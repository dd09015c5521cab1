"""Fitting a decision model to observed choices by maximum likelihood.

Data: for each choice ``i``, the probability ``p_i`` that the robot's detection is right,
the sure cost ``c_H,i <= 0`` of the human option, the cost ``c_w,i < 0`` of a wrong
detection (optionally a normaliser ``c_range,i``) and whether the human option was chosen.
The choice rule is logistic in the model's net advantage ``e`` (docs/model.md section 4)::

    P(H) = 1 / (1 + exp(-e / tau))

with the temperature ``tau > 0`` fitted together with the model's parameters.

Normalisation (what choices can reveal)
    A choice depends on ``e`` only through ``e / tau``. Multiplying ``alpha1`` and
    ``alpha3`` by the same factor multiplies ``e_r`` by it, which ``tau`` absorbs: the
    regret model's scale is not identified. :func:`fit` therefore fixes ``alpha1 = 1``
    and fits ``alpha2``, ``alpha3`` (which is then the ratio ``alpha3 / alpha1`` of the
    measured person), the weight's ``beta1, beta2`` (and ``gamma0, gamma1`` in the affine
    form) and ``tau`` (in units of ``alpha1``). A model with parameters
    ``(a1, a2, a3, b1, b2, g0, g1)`` and temperature ``t`` makes exactly the same choices,
    deterministic or logistic, as ``(1, a2, a3 / a1, b1, b2, g0, g1)`` with ``t / a1``; and
    because every ordering of the station is invariant to a positive scale of ``e``, the
    fitted model behaves in the environment exactly like the person's. Compare fits through
    these identified quantities (and through predicted choices), never through ``alpha1``.

    Shape parameters can still be weakly identified by a given design: when ``alpha3 / alpha1``
    is tiny the linear term is invisible (its interval then reaches the lower bound), and
    when all stakes share one ratio ``c_w / c_range`` only the person's indifference curve is
    seen, so Q and w trade off. Ask about several stakes (as ``regret-search elicit`` does)
    to separate them.

The expected-value model (``model="ev"``) has ``tau`` as its only parameter, in the cost
units of ``e_v = c_H - (1 - p) c_w``. Expected value is nested in the regret model (a linear
Q and ``w(p) = p``), so a likelihood-ratio, AIC or BIC comparison of the two fits is
meaningful.

Estimation. The optimiser works on scale-free coordinates: ``Q~(D) = Q(D) / Q(1) =
lambda sinh(alpha2 D) / sinh(alpha2) + (1 - lambda) D`` with the *sinh share*
``lambda = sinh(alpha2) / (sinh(alpha2) + alpha3)`` in ``(0, 1)``, and the *sensitivity*
``kappa = Q(1) / tau``, so that ``e / tau = kappa e~``. These separate the shape of Q from
the noise level (``alpha3`` and ``tau`` themselves move together along a ridge); the
reported ``alpha3 = sinh(alpha2) (1 - lambda) / lambda`` and ``tau = sinh(alpha2) / (lambda
kappa)`` follow. Positive coordinates are optimised on a log scale, the affine weight as
``gamma0`` and the share ``gamma1 / (1 - gamma0)``, all within :data:`BOUNDS`, with an
analytic gradient, from several deterministic restarts (a central point and draws from a
seeded generator). The log-likelihood uses :func:`scipy.special.log_expit`, exact for any
``e / tau``.

The bounded quasi-Newton method is SLSQP by default; ``method="L-BFGS-B"`` (or ``"TNC"``)
gives the same optima here, but scipy's L-BFGS-B calls into a multi-threaded OpenBLAS at
every iteration, which on small machines costs milliseconds per step (ten times slower on
two cores unless ``OPENBLAS_NUM_THREADS=1``).

Intervals (every reported parameter, ``tau``, ``sinh_share`` and ``sensitivity``), widened
if needed to contain the estimate:

* ``"bootstrap"`` (default) and ``"parametric"``: percentile intervals of a seeded bootstrap,
  choices resampled with replacement or redrawn from the fitted model at the same
  questions, each replicate refitted from the estimate and one random start;
* ``"profile"``: profile-likelihood intervals, ``{g : 2 (ll_max - max_{g(x) = g} ll) <=
  chi2_1(level)}``, for parameters and derived quantities alike. They need no resampling,
  so they stay valid for adaptively chosen questions, and for perfectly separable choices
  (a respondent who never contradicts themself, ``sensitivity`` on its upper bound and
  listed in ``FitResult.at_bound``) they span the parameters consistent with every answer,
  where a bootstrap only shows the spread of its refits.

In simulations (400 random questions, four true models, 10 data sets each) the 95%
intervals covered the true identified parameters 88% (bootstrap) and 91% (profile) of the
time; on the 72 adaptive answers of ``regret-search elicit`` (yg and calibrated presets, 8
respondents each) 88% and 93%. They are honest about weak identification (they are wide
there), less so about small-sample bias.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import expit, ndtri

from regret_search_env._validation import (
    check_choice,
    check_int,
    check_real,
)
from regret_search_env.decision.likelihood import BOUNDS, MODELS, WEIGHTS, FitProblem, check_data
from regret_search_env.decision.models import DecisionModel, ExpectedValueModel, RegretModel

#: Interval methods: nonparametric bootstrap, parametric bootstrap, profile likelihood, none.
INTERVALS = ("bootstrap", "parametric", "profile", "none")

#: Optimisers :func:`fit` accepts, with their options.
METHODS: dict[str, dict[str, Any]] = {
    "SLSQP": {"maxiter": 500},
    "L-BFGS-B": {"maxiter": 500},
    "TNC": {"maxfun": 500},
}


@dataclass(frozen=True)
class FitResult:
    """The result of :func:`fit`.

    Attributes:
        model: The fitted model, usable everywhere a model is (a :class:`RegretModel` with
            ``alpha1 = 1``, or an :class:`ExpectedValueModel`).
        params: The model's parameters (for the regret model all seven, ``alpha1 = 1``
            fixed; empty for expected value). ``RegretModel(**params)`` rebuilds the model.
        intervals: ``name -> (low, high)`` for every fitted parameter and ``tau``, and for
            the regret model's ``sinh_share`` and ``sensitivity`` (empty when
            ``interval="none"``).
        tau: The fitted temperature of the logistic choice rule.
        log_likelihood: The maximised log-likelihood.
        aic: ``2 k - 2 log_likelihood``.
        bic: ``k ln n - 2 log_likelihood``.
        n: Number of choices.
        converged: Whether the best optimisation run reported success.
        k: Number of fitted parameters (``tau`` included).
        kind: ``"regret"`` or ``"ev"``.
        weight: ``"affine"`` or ``"prelec"`` (``None`` for expected value).
        free: Names of the fitted coordinates, in optimisation order (see :data:`BOUNDS`).
        identified: The regret fit's identified scale-free coordinates: ``sinh_share``
            (``lambda``, the share of ``Q(1)`` due to the sinh term) and ``sensitivity``
            (``kappa = Q(1) / tau``); empty for expected value.
        interval_method: ``"bootstrap"``, ``"parametric"``, ``"profile"`` or ``"none"``.
        level: Coverage of the intervals.
        n_boot: Bootstrap replicates used (0 for profile intervals and without intervals).
        at_bound: Coordinates that ended on a search bound of :data:`BOUNDS`: a weakly
            identified one (``sinh_share`` at its top: no visible linear term) or, for
            ``sensitivity``/``tau``, choices that the model separates perfectly.
    """

    model: DecisionModel
    params: dict[str, float]
    intervals: dict[str, tuple[float, float]]
    tau: float
    log_likelihood: float
    aic: float
    bic: float
    n: int
    converged: bool
    k: int = 0
    kind: str = "regret"
    weight: str | None = None
    free: tuple[str, ...] = ()
    identified: dict[str, float] = field(default_factory=dict)
    interval_method: str = "none"
    level: float = 0.95
    n_boot: int = 0
    at_bound: tuple[str, ...] = ()

    def choice_probability(
        self,
        p: ArrayLike,
        c_h: ArrayLike,
        c_w: ArrayLike,
        c_range: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """Fitted probability of choosing the human option, ``expit(e / tau)``."""
        return np.asarray(expit(self.model.net_advantage(p, c_h, c_w, c_range) / self.tau))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable summary (``params`` readable by ``RegretModel.from_json``)."""
        return {
            "model": self.kind,
            "weight": self.weight,
            "normalisation": (
                "alpha1 = 1; alpha3 is alpha3/alpha1 and tau is tau/alpha1 of the person"
                if self.kind == "regret"
                else "e_v in cost units"
            ),
            "params": dict(self.params),
            "intervals": {k: [float(lo), float(hi)] for k, (lo, hi) in self.intervals.items()},
            "tau": self.tau,
            "log_likelihood": self.log_likelihood,
            "aic": self.aic,
            "bic": self.bic,
            "n": self.n,
            "k": self.k,
            "converged": self.converged,
            "free": list(self.free),
            "identified": dict(self.identified),
            "at_bound": list(self.at_bound),
            "interval_method": self.interval_method,
            "level": self.level,
            "n_boot": self.n_boot,
        }


# -- the likelihood ----------------------------------------------------------------------


def _optimise(
    problem: FitProblem, starts: list[NDArray[np.float64]], method: str
) -> tuple[NDArray[np.float64], float, bool]:
    """Run the bounded optimiser from every start; return the best point, ``-ll / n``, success."""
    from scipy.optimize import minimize  # here: scipy.optimize takes ~0.25 s to import

    box = problem.box()
    best: tuple[NDArray[np.float64], float, bool] | None = None

    def fun(x: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        with np.errstate(all="ignore"):
            value, grad = problem.value_and_grad(x)
        if not (math.isfinite(value) and np.isfinite(grad).all()):
            return 1e300, np.zeros_like(x)
        return value, grad

    for x0 in starts:
        res = minimize(fun, x0, jac=True, method=method, bounds=box, options=METHODS[method])
        if best is None or res.fun < best[1]:
            best = (np.asarray(res.x, dtype=np.float64), float(res.fun), bool(res.success))
    assert best is not None
    return best


# -- the public function -----------------------------------------------------------------
def fit(
    p: ArrayLike,
    c_h: ArrayLike,
    c_w: ArrayLike,
    chose_human: ArrayLike,
    model: str = "regret",
    *,
    c_range: ArrayLike | None = None,
    weight: str = "affine",
    n_restarts: int = 6,
    interval: str = "bootstrap",
    n_boot: int = 40,
    level: float = 0.95,
    seed: int = 0,
    method: str = "SLSQP",
) -> FitResult:
    """Fit a decision model to binary choices by maximum likelihood (logistic choice rule).

    ``P(H) = 1 / (1 + exp(-e / tau))`` with ``e`` the model's net advantage; ``tau`` is
    fitted too. For the regret model ``alpha1`` is fixed to 1 (the scale of ``e`` is not
    identified by choices, see the module docstring): the fitted ``alpha3`` is the ratio
    ``alpha3 / alpha1`` and ``tau`` is in units of ``alpha1``.

    Args:
        p: Probability that the robot's detection is right, per choice, in ``[0, 1]``.
        c_h: Sure cost of the human option per choice (or a scalar), ``<= 0``.
        c_w: Cost of a wrong detection per choice (or a scalar), ``< 0``.
        chose_human: Whether the human option was chosen (booleans or 0/1), 1-D.
        model: ``"regret"`` or ``"ev"``.
        c_range: Normaliser of the regret model per choice (or a scalar), ``> 0``;
            default ``|c_w|``.
        weight: Form of the regret model's weight: ``"affine"`` (fits ``gamma0`` and
            ``gamma1``) or ``"prelec"`` (``gamma0 = 0``, ``gamma1 = 1``).
        n_restarts: Optimisation runs from deterministic starting points (``>= 1``).
        interval: ``"bootstrap"`` (resampled choices), ``"parametric"`` (choices redrawn
            from the fitted model), ``"profile"`` (profile likelihood) or ``"none"``.
        n_boot: Bootstrap replicates (``>= 2`` for the bootstrap intervals).
        level: Coverage of the intervals, in ``(0, 1)``.
        seed: Seed of the restarts and of the bootstrap (``>= 0``).
        method: The bounded optimiser of :func:`scipy.optimize.minimize`: ``"SLSQP"``,
            ``"L-BFGS-B"`` or ``"TNC"``.

    Returns:
        A :class:`FitResult`. ``aic = 2 k - 2 ll`` and ``bic = k ln n - 2 ll`` with ``k``
        the number of fitted parameters, ``tau`` included.

    Raises:
        ValueError: Naming the argument, for data of unequal lengths, ``p`` outside
            ``[0, 1]``, ``c_h > 0``, ``c_w >= 0``, choices that are not booleans or 0/1, an
            unknown ``model``, ``weight`` or ``interval``, or bad counts.
    """
    p_arr, ch, cw, cr, y = check_data(p, c_h, c_w, chose_human, c_range)
    check_choice("model", model, MODELS)
    check_choice("weight", weight, WEIGHTS)
    check_choice("interval", interval, INTERVALS)
    check_int("n_restarts", n_restarts, low=1)
    check_int("n_boot", n_boot, low=2 if interval in ("bootstrap", "parametric") else 0)
    check_real("level", level, low=0.0, high=1.0, low_open=True, high_open=True)
    check_int("seed", seed, low=0)
    check_choice("method", method, tuple(METHODS))
    problem = FitProblem(model, weight, p_arr, ch, cw, cr, y)
    rng = np.random.default_rng(seed)

    x_best, fun, success = _optimise(problem, problem.starts(n_restarts, rng), method)
    estimate = problem.natural(problem.coords(x_best))
    ll = -fun * problem.n
    k = len(problem.free)

    intervals: dict[str, tuple[float, float]] = {}
    n_done = 0
    if interval == "profile":
        profiled = _profile(problem, x_best, fun, level)
        intervals = {
            name: (min(lo, estimate[name]), max(hi, estimate[name]))
            for name, (lo, hi) in profiled.items()
        }
    elif interval != "none":
        draws = _bootstrap(problem, x_best, interval, n_boot, rng, method)
        n_done = len(draws)
        tail = (1.0 - level) / 2.0
        for name, value in estimate.items():
            lo, hi = np.quantile(np.array([d[name] for d in draws]), [tail, 1.0 - tail])
            intervals[name] = (min(float(lo), value), max(float(hi), value))

    at_bound = tuple(
        name
        for name, x, (lo, hi) in zip(problem.free, x_best, problem.box(), strict=True)
        if min(x - lo, hi - x) <= 1e-6 * max(1.0, hi - lo)
    )
    if model == "ev":
        fitted: DecisionModel = ExpectedValueModel()
        params: dict[str, float] = {}
    else:
        params = {
            "alpha1": 1.0,
            "alpha2": estimate["alpha2"],
            "alpha3": estimate["alpha3"],
            "beta1": estimate["beta1"],
            "beta2": estimate["beta2"],
            "gamma0": estimate.get("gamma0", 0.0),
            "gamma1": estimate.get("gamma1", 1.0),
        }
        fitted = RegretModel(**params)
    return FitResult(
        model=fitted,
        params=params,
        intervals=intervals,
        tau=estimate["tau"],
        log_likelihood=ll,
        aic=2.0 * k - 2.0 * ll,
        bic=k * math.log(problem.n) - 2.0 * ll,
        n=problem.n,
        converged=success,
        k=k,
        kind=model,
        weight=weight if model == "regret" else None,
        free=problem.free,
        identified={
            name: value for name, value in estimate.items() if name in ("sinh_share", "sensitivity")
        },
        interval_method=interval,
        level=float(level),
        n_boot=n_done,
        at_bound=at_bound,
    )


def _quantities(problem: FitProblem) -> dict[str, tuple[Callable[..., Any], bool]]:
    """Reported quantity -> (``g(x)`` with its gradient, on a log scale?) for the profiles."""
    free = problem.free
    col = {name: j for j, name in enumerate(free)}
    k = len(free)

    def coordinate(j: int) -> Callable[..., Any]:
        def g(x: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
            grad = np.zeros(k)
            grad[j] = 1.0
            return float(x[j]), grad

        return g

    out: dict[str, tuple[Callable[..., Any], bool]] = {}
    if problem.kind == "ev":
        return {"tau": (coordinate(0), True)}
    j2, jl, jk = col["alpha2"], col["sinh_share"], col["sensitivity"]

    def log_sinh_over_share(x: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        a2, lam = math.exp(x[j2]), float(x[jl])
        grad = np.zeros(k)
        grad[j2] = a2 / math.tanh(a2)
        grad[jl] = -1.0 / lam
        return math.log(math.sinh(a2)) - math.log(lam), grad

    def log_alpha3(x: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        value, grad = log_sinh_over_share(x)
        lam = float(x[jl])
        grad[jl] -= 1.0 / (1.0 - lam)
        return value + math.log(1.0 - lam), grad

    def log_tau(x: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        value, grad = log_sinh_over_share(x)
        grad[jk] -= 1.0
        return value - float(x[jk]), grad

    out["alpha2"] = (coordinate(j2), True)
    out["alpha3"] = (log_alpha3, True)
    out["beta1"] = (coordinate(col["beta1"]), True)
    out["beta2"] = (coordinate(col["beta2"]), True)
    if problem.weight == "affine":
        j0, js = col["gamma0"], col["gamma1_share"]

        def gamma1(x: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
            grad = np.zeros(k)
            grad[j0], grad[js] = -x[js], 1.0 - x[j0]
            return float(x[js] * (1.0 - x[j0])), grad

        out["gamma0"] = (coordinate(j0), False)
        out["gamma1"] = (gamma1, False)
    out["tau"] = (log_tau, True)
    out["sinh_share"] = (coordinate(jl), False)
    out["sensitivity"] = (coordinate(jk), True)
    return out


def _profile(
    problem: FitProblem,
    x_best: NDArray[np.float64],
    fun_best: float,
    level: float,
) -> dict[str, tuple[float, float]]:
    """Profile-likelihood intervals: where ``2 (ll_max - ll_profile) <= chi2_1(level)``.

    Each reported quantity ``g`` is moved away from its estimate in doubling steps, the
    log-likelihood maximised under the constraint ``g(x) = c`` (SLSQP, the one optimiser
    here with equality constraints, warm-started from the previous point) until the drop
    exceeds the threshold or the box ends; the crossing is then bisected. A constraint
    that cannot be met inside :data:`BOUNDS` counts as outside.
    """
    from scipy.optimize import minimize  # here: scipy.optimize takes ~0.25 s to import

    n = problem.n
    drop = 0.5 * float(ndtri(0.5 + 0.5 * level)) ** 2  # chi2_1(level) / 2
    box = problem.box()
    lo_box, hi_box = np.array(box).T

    def objective(x: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        with np.errstate(all="ignore"):
            value, grad = problem.value_and_grad(x)
        if not (math.isfinite(value) and np.isfinite(grad).all()):
            return 1e300, np.zeros_like(x)
        return value, grad

    def constrained(
        g: Callable[..., Any], c: float, x0: NDArray[np.float64]
    ) -> tuple[float, NDArray[np.float64]]:
        if problem.kind == "ev":  # one coordinate: the constraint fixes it
            x = np.array([c])
            return objective(x)[0], x
        cons = {
            "type": "eq",
            "fun": lambda x: g(x)[0] - c,
            "jac": lambda x: g(x)[1],
        }
        res = minimize(
            objective,
            x0,
            jac=True,
            method="SLSQP",
            bounds=box,
            constraints=[cons],
            options={"maxiter": 200},
        )
        x = np.clip(np.asarray(res.x, dtype=np.float64), lo_box, hi_box)
        if abs(g(x)[0] - c) > 1e-6 * max(1.0, abs(c)):
            return math.inf, x  # the constraint cannot be met inside the box
        return objective(x)[0], x

    def outside(value: float) -> bool:
        return (value - fun_best) * n > drop

    intervals: dict[str, tuple[float, float]] = {}
    for name, (g, logscale) in _quantities(problem).items():
        centre = g(x_best)[0]
        if name in problem.free:
            g_lo, g_hi = box[problem.free.index(name)]
        else:  # a derived quantity: an infeasible constraint counts as outside
            g_lo, g_hi = (centre - 30.0, centre + 30.0) if logscale else (0.0, 1.0)
        ends = []
        for direction, limit in ((-1.0, g_lo), (1.0, g_hi)):
            c_in, x_in = centre, x_best
            step = 0.1 if logscale else 0.02
            end = limit
            for _ in range(40):
                c = centre + direction * step
                if (c - limit) * direction >= 0.0:
                    c = limit
                value, x = constrained(g, c, x_in)
                if outside(value):
                    lo_c, hi_c = c_in, c  # bisect between inside and outside
                    for _ in range(5):
                        mid = 0.5 * (lo_c + hi_c)
                        v_mid, x_mid = constrained(g, mid, x_in)
                        if outside(v_mid):
                            hi_c = mid
                        else:
                            lo_c, x_in = mid, x_mid
                    end = 0.5 * (lo_c + hi_c)
                    break
                c_in, x_in = c, x
                if c == limit:
                    break
                step *= 2.0
            ends.append(end)
        lo, hi = (math.exp(v) if logscale else v for v in ends)
        intervals[name] = (lo, hi)
    return intervals


def _bootstrap(
    problem: FitProblem,
    x_best: NDArray[np.float64],
    kind: str,
    n_boot: int,
    rng: np.random.Generator,
    method: str,
) -> list[dict[str, float]]:
    """Refit ``n_boot`` resampled data sets, each from the estimate and one random start."""
    n = problem.n
    prob_h = expit(problem.z(problem.coords(x_best))) if kind == "parametric" else None
    draws = []
    for _ in range(n_boot):
        if prob_h is None:
            sample = problem.subset(rng.integers(0, n, size=n))
        else:
            sample = problem.subset(np.arange(n), y=rng.random(n) < prob_h)
        x, _, _ = _optimise(sample, [x_best, *sample.starts(2, rng)[1:]], method)
        draws.append(sample.natural(sample.coords(x)))
    return draws


__all__ = ["BOUNDS", "INTERVALS", "METHODS", "MODELS", "WEIGHTS", "FitResult", "fit"]
