"""The likelihood of a decision model's choices: the data and objective of a fit.

:func:`check_data` validates the data of :func:`~regret_search_env.decision.fit.fit`;
:class:`FitProblem` holds it, precomputed, and evaluates the log-likelihood of the
logistic choice rule ``P(H) = 1 / (1 + exp(-e / tau))`` and its analytic gradient on the
optimiser's scale-free coordinates, within :data:`BOUNDS`, and draws the restarts. The
coordinates are described in :mod:`regret_search_env.decision.fit`, which holds the
optimiser, the intervals and the result.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import expit, log_expit

from regret_search_env._validation import check_probabilities, fail
from regret_search_env.decision.functions import D_CAP, SINH_ARGUMENT_CAP

__all__ = ["BOUNDS", "MODELS", "WEIGHTS", "FitProblem", "check_data"]

#: Models :func:`~regret_search_env.decision.fit.fit` knows.
MODELS = ("regret", "ev")
#: Forms of the probability weight: Prelec (``gamma0 = 0, gamma1 = 1``) or affine.
WEIGHTS = ("affine", "prelec")

#: Search bounds of the fitted coordinates (see the module docstring). ``sinh_share`` is
#: ``lambda = Q(1)``'s share from the sinh term, ``gamma1_share`` is ``gamma1 / (1 - gamma0)``,
#: ``sensitivity`` is ``kappa = Q(1) / tau`` (regret) and ``tau`` (expected value) is in units
#: of the median ``c_range``.
BOUNDS: dict[str, tuple[float, float]] = {
    "alpha2": (1e-3, 10.0),
    "sinh_share": (1e-6, 1.0 - 1e-10),
    "beta1": (1e-2, 20.0),
    "beta2": (5e-2, 10.0),
    "gamma0": (0.0, 0.95),
    "gamma1_share": (0.05, 1.0),
    "sensitivity": (1e-3, 1e4),
    "tau": (1e-6, 1e3),
}
#: Where random restarts are drawn (a plausible sub-box of :data:`BOUNDS`).
_START_BOX: dict[str, tuple[float, float]] = {
    "alpha2": (0.05, 5.0),
    "sinh_share": (0.05, 0.999),
    "beta1": (0.2, 5.0),
    "beta2": (0.2, 6.0),
    "gamma0": (0.0, 0.2),
    "gamma1_share": (0.7, 1.0),
}
_LOG_COORDS = ("alpha2", "beta1", "beta2", "sensitivity", "tau")


class FitProblem:
    """The data of one fit, precomputed, with its log-likelihood and gradient.

    The optimiser minimises :meth:`value_and_grad`.

    Regret coordinates ``x``: ``log alpha2``, ``sinh_share``, ``log beta1``, ``log beta2``,
    [``gamma0``, ``gamma1_share``], ``log sensitivity``; the normalised net advantage is
    ``e~ = w Q~(D_right) + (1 - w) Q~(D_wrong)`` with ``Q~(D) = lambda sinh(alpha2 D) /
    sinh(alpha2) + (1 - lambda) D`` (so ``Q~(1) = 1``) and ``e / tau = kappa e~``.
    Expected value: ``x = [log tau]`` and ``z = e_v / tau``.
    """

    def __init__(
        self,
        kind: str,
        weight: str,
        p: NDArray[np.float64],
        c_h: NDArray[np.float64],
        c_w: NDArray[np.float64],
        c_range: NDArray[np.float64],
        y: NDArray[np.bool_],
    ) -> None:
        self.kind, self.weight = kind, weight
        self.p, self.c_h, self.c_w, self.c_range, self.y = p, c_h, c_w, c_range, y
        self.n = int(y.size)
        self.sign = np.where(y, 1.0, -1.0)
        self.tau_scale = float(np.median(c_range))
        if kind == "ev":
            self.free: tuple[str, ...] = ("tau",)
            self.e_v = c_h - (1.0 - p) * c_w
            return
        coords = ["alpha2", "sinh_share", "beta1", "beta2"]
        if weight == "affine":
            coords += ["gamma0", "gamma1_share"]
        self.free = (*coords, "sensitivity")
        self.interior = (p > 0.0) & (p < 1.0)
        self.w_fixed = np.where(p >= 1.0, 1.0, 0.0)  # w(1) = 1, w(0) = 0
        big = np.where(self.interior, -np.log(np.where(self.interior, p, 0.5)), 1.0)
        self.minus_log_p = big
        self.log_minus_log_p = np.log(big)
        self.interior_f = self.interior.astype(np.float64)
        with np.errstate(over="ignore", invalid="ignore"):
            self.d_right = np.clip(c_h / c_range, -D_CAP, D_CAP)
            self.d_wrong = np.clip((c_h - c_w) / c_range, -D_CAP, D_CAP)
        self.d_both = np.concatenate([self.d_right, self.d_wrong])
        self.d_max = float(np.abs(self.d_both).max())

    def subset(self, idx: NDArray[np.int64], y: NDArray[np.bool_] | None = None) -> FitProblem:
        """The same problem on rows ``idx`` (a bootstrap sample), or with new choices."""
        return FitProblem(
            self.kind,
            self.weight,
            self.p[idx],
            self.c_h[idx],
            self.c_w[idx],
            self.c_range[idx],
            self.y[idx] if y is None else y,
        )

    def box(self) -> list[tuple[float, float]]:
        """Bounds of the internal coordinates."""
        out: list[tuple[float, float]] = []
        for name in self.free:
            lo, hi = BOUNDS[name]
            if name == "tau":
                lo, hi = lo * self.tau_scale, hi * self.tau_scale
            out.append((math.log(lo), math.log(hi)) if name in _LOG_COORDS else (lo, hi))
        return out

    def coords(self, x: NDArray[np.float64]) -> dict[str, float]:
        """Internal vector -> named coordinates in natural units (snapped onto the box)."""
        out = {}
        for name, v, (lo, hi) in zip(self.free, x, self.box(), strict=True):
            tol = 1e-12 * (hi - lo)
            out[name] = lo if v <= lo + tol else hi if v >= hi - tol else float(v)
        for name in _LOG_COORDS:
            if name in out:
                out[name] = math.exp(out[name])
        return out

    def vector(self, coords: Mapping[str, float]) -> NDArray[np.float64]:
        """Named coordinates -> internal vector, clipped into the box."""
        x = [math.log(coords[k]) if k in _LOG_COORDS else coords[k] for k in self.free]
        lo, hi = np.array(self.box()).T
        return np.asarray(np.clip(np.array(x, dtype=np.float64), lo, hi))

    def normalised_advantage(self, c: Mapping[str, float]) -> NDArray[np.float64]:
        """``e~ = e / Q(1)`` (regret) or ``e_v`` (expected value) at coordinates ``c``."""
        if self.kind == "ev":
            return self.e_v
        a2, lam = c["alpha2"], c["sinh_share"]
        arg = np.clip(a2 * self.d_both, -SINH_ARGUMENT_CAP, SINH_ARGUMENT_CAP)
        q = lam * np.sinh(arg) / math.sinh(a2) + (1.0 - lam) * self.d_both
        g0 = c.get("gamma0", 0.0)
        g1 = c.get("gamma1_share", 1.0) * (1.0 - g0)
        big_e = np.exp(-c["beta1"] * self.minus_log_p ** c["beta2"])
        w = self.w_fixed + self.interior_f * (g0 + g1 * big_e)
        q_r, q_w = q[: self.n], q[self.n :]
        return np.asarray(q_w + w * (q_r - q_w))

    def z(self, c: Mapping[str, float]) -> NDArray[np.float64]:
        """The logit ``e / tau`` of choosing H."""
        if self.kind == "ev":
            return self.e_v / c["tau"]
        return c["sensitivity"] * self.normalised_advantage(c)

    def value_and_grad(self, x: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        """``-ll / n`` and its gradient in the internal coordinates (the optimiser's hot path)."""
        n, sign = self.n, self.sign
        if self.kind == "ev":
            z = self.e_v / math.exp(x[0])
            sz = sign * z
            gz = sign * expit(-sz)
            return -float(log_expit(sz).sum()) / n, np.array([(gz * z).sum() / n])
        a2, lam, b1, b2 = math.exp(x[0]), float(x[1]), math.exp(x[2]), math.exp(x[3])
        g0, share = (float(x[4]), float(x[5])) if self.weight == "affine" else (0.0, 1.0)
        g1, kappa = share * (1.0 - g0), math.exp(x[-1])
        # Q~ and dQ~/d alpha2 on [D_right, D_wrong] stacked (the sinh argument capped)
        d = self.d_both
        raw = a2 * d
        sh = math.sinh(a2)
        if self.d_max * a2 < SINH_ARGUMENT_CAP:
            s = np.sinh(raw) / sh
            ds = d * np.cosh(raw) / sh - s / math.tanh(a2)
        else:
            arg = np.clip(raw, -SINH_ARGUMENT_CAP, SINH_ARGUMENT_CAP)
            s = np.sinh(arg) / sh
            free = np.abs(raw) < SINH_ARGUMENT_CAP
            ds = np.where(free, d * np.cosh(arg) / sh, 0.0) - s / math.tanh(a2)
        q = lam * s + (1.0 - lam) * d
        q_r, q_w = q[:n], q[n:]
        s_lin = s - d  # d Q~ / d lambda
        # w and its pieces
        t = b1 * self.minus_log_p**b2
        big_e = np.exp(-t)
        w = self.w_fixed + self.interior_f * (g0 + g1 * big_e)
        diff = q_r - q_w
        z = kappa * (q_w + w * diff)
        sz = sign * z
        ll = float(log_expit(sz).sum())
        gz = sign * expit(-sz)  # d ll / d z
        ge = gz * kappa  # d ll / d e~
        gw = ge * diff * self.interior_f  # d ll / d w
        te = gw * t * big_e
        grad = [
            a2 * lam * (ge * (w * ds[:n] + (1.0 - w) * ds[n:])).sum(),
            (ge * (w * s_lin[:n] + (1.0 - w) * s_lin[n:])).sum(),
            -g1 * te.sum(),
            -g1 * b2 * (te * self.log_minus_log_p).sum(),
        ]
        if self.weight == "affine":
            grad += [(gw * (1.0 - share * big_e)).sum(), (1.0 - g0) * (gw * big_e).sum()]
        grad.append((gz * z).sum())
        return -ll / n, -np.array(grad, dtype=np.float64) / n

    def log_likelihood(self, c: Mapping[str, float]) -> float:
        """The log-likelihood at coordinates ``c``."""
        with np.errstate(all="ignore"):
            return float(np.sum(log_expit(self.sign * self.z(c))))

    def natural(self, c: Mapping[str, float]) -> dict[str, float]:
        """Coordinates -> the reported parameters (``alpha1 = 1``) and ``tau``."""
        if self.kind == "ev":
            return {"tau": c["tau"]}
        a2, lam = c["alpha2"], c["sinh_share"]
        sh = math.sinh(a2)
        out = {
            "alpha2": a2,
            "alpha3": sh * (1.0 - lam) / lam,
            "beta1": c["beta1"],
            "beta2": c["beta2"],
        }
        if self.weight == "affine":
            out["gamma0"] = c["gamma0"]
            out["gamma1"] = c["gamma1_share"] * (1.0 - c["gamma0"])
        out["tau"] = sh / (lam * c["sensitivity"])
        out["sinh_share"] = lam
        out["sensitivity"] = c["sensitivity"]
        return out

    def starts(self, n_starts: int, rng: np.random.Generator) -> list[NDArray[np.float64]]:
        """A central starting point, then ``n_starts - 1`` random ones from the start box."""
        if self.kind == "ev":
            spread = np.abs(self.e_v)
            typical = float(np.median(spread)) if spread.size else self.tau_scale
            taus = [max(typical, 1e-9)] + [
                max(typical, 1e-9) * 10.0 ** rng.uniform(-2.0, 1.0) for _ in range(n_starts - 1)
            ]
            return [self.vector({"tau": t}) for t in taus]
        points: list[dict[str, float]] = [
            {
                "alpha2": 1.0,
                "sinh_share": 0.5,
                "beta1": 1.0,
                "beta2": 1.0,
                "gamma0": 0.02,
                "gamma1_share": 0.95,
            }
        ]
        for _ in range(n_starts - 1):
            draw = {}
            for name, (lo, hi) in _START_BOX.items():
                if name in _LOG_COORDS:
                    draw[name] = math.exp(rng.uniform(math.log(lo), math.log(hi)))
                else:
                    draw[name] = float(rng.uniform(lo, hi))
            points.append(draw)
        out = []
        for point in points:
            with np.errstate(all="ignore"):
                spread = np.abs(self.normalised_advantage(point))
            typical = float(np.median(spread)) if spread.size else 1.0
            jitter = 1.0 if len(out) == 0 else 10.0 ** rng.uniform(-1.0, 1.0)
            point["sensitivity"] = jitter / max(typical, 1e-4)
            out.append(self.vector(point))
        return out


def check_data(
    p: ArrayLike,
    c_h: ArrayLike,
    c_w: ArrayLike,
    chose_human: ArrayLike,
    c_range: ArrayLike | None,
) -> tuple[NDArray[np.float64], ...]:
    """Validate the data of :func:`~regret_search_env.decision.fit.fit`.

    Returns float64 columns ``p, c_h, c_w, c_range`` and the boolean choices.
    """
    y_raw = np.asarray(chose_human)
    if y_raw.ndim != 1 or y_raw.size == 0:
        raise fail("chose_human", chose_human, "a non-empty 1-D array of choices")
    n = y_raw.size
    if y_raw.dtype == np.bool_ or (y_raw.dtype.kind in "iuf" and np.isin(y_raw, (0, 1)).all()):
        y = y_raw.astype(bool)
    else:
        raise fail("chose_human", y_raw, "booleans or 0/1 (1 = the human option was chosen)")

    def column(name: str, value: ArrayLike) -> NDArray[np.float64]:
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise fail(name, value, f"real numbers: a scalar or {n} of them") from None
        if arr.ndim == 0:
            arr = np.full(n, float(arr))
        if arr.shape != (n,):
            raise fail(
                f"{name} (shape)",
                arr.shape,
                f"a scalar or a 1-D array as long as chose_human ({n},)",
            )
        return arr

    p_arr = check_probabilities("p", column("p", p))
    ch = column("c_h", c_h)
    if not np.isfinite(ch).all() or ch.max() > 0.0:
        raise fail("c_h", ch, "finite costs <= 0")
    cw = column("c_w", c_w)
    if not np.isfinite(cw).all() or cw.max() >= 0.0:
        raise fail("c_w", cw, "finite costs < 0")
    if c_range is None:
        cr = np.abs(cw)
    else:
        cr = column("c_range", c_range)
        if not np.isfinite(cr).all() or cr.min() <= 0.0:
            raise fail("c_range", cr, "finite reals > 0")
    return p_arr, ch, cw, cr, y
