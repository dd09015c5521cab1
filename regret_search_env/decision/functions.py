"""The two functions of extended regret theory: the regret function Q and the weight w.

Both are pure, vectorised numpy functions (docs/model.md section 4). They validate their parameters
and never emit a numpy warning or return NaN for finite input:

* ``regret_q`` saturates cleanly: the argument of ``sinh`` is clipped at
  ``±SINH_ARGUMENT_CAP`` and the difference ``D`` at ``±D_CAP``, so for very large
  ``alpha2 * D`` the value stops growing instead of overflowing. With every ``alpha`` at
  most ``ALPHA_MAX`` the result stays far below the float64 limit even when summed over
  thousands of robots (the station's objective ``G``).
* ``probability_weight`` handles ``p`` in ``{0, 1}`` by the definition ``w(0) = 0``,
  ``w(1) = 1`` and lets ``(-ln p) ** beta2`` overflow to ``inf`` silently, where
  ``exp(-inf) = 0`` is the exact limit.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from regret_search_env._validation import check_probabilities, check_real, fail

#: Largest magnitude of the argument of ``sinh`` in :func:`regret_q` (sinh(200) ~ 3.6e86).
SINH_ARGUMENT_CAP = 200.0
#: Largest magnitude of the normalised cost difference ``D`` used by :func:`regret_q`.
D_CAP = 1e150
#: Upper bound accepted for ``alpha1``, ``alpha2`` and ``alpha3``.
ALPHA_MAX = 1e100


def check_q_parameters(alpha1: float, alpha2: float, alpha3: float) -> tuple[float, float, float]:
    """Validate the parameters of Q: each must be a finite real in ``(0, ALPHA_MAX]``."""
    return (
        check_real("alpha1", alpha1, low=0.0, low_open=True, high=ALPHA_MAX),
        check_real("alpha2", alpha2, low=0.0, low_open=True, high=ALPHA_MAX),
        check_real("alpha3", alpha3, low=0.0, low_open=True, high=ALPHA_MAX),
    )


def check_w_parameters(
    beta1: float, beta2: float, gamma0: float, gamma1: float
) -> tuple[float, float, float, float]:
    """Validate the parameters of w.

    ``beta1, beta2 > 0``, ``gamma0 >= 0``, ``gamma1 > 0`` and ``gamma0 + gamma1 <= 1`` (so that
    ``w`` stays in ``[0, 1]`` and is increasing).
    """
    b1 = check_real("beta1", beta1, low=0.0, low_open=True)
    b2 = check_real("beta2", beta2, low=0.0, low_open=True)
    g0 = check_real("gamma0", gamma0, low=0.0, high=1.0)
    g1 = check_real("gamma1", gamma1, low=0.0, low_open=True, high=1.0)
    if g0 + g1 > 1.0 + 1e-12:
        raise fail("gamma0 + gamma1", g0 + g1, "at most 1 (so that w(p) <= 1)")
    return b1, b2, g0, g1


def regret_q(d: ArrayLike, alpha1: float, alpha2: float, alpha3: float) -> NDArray[np.float64]:
    """Regret function ``Q(D) = alpha1 sinh(alpha2 D) + alpha3 D`` (docs/model.md section 4).

    ``D`` is a normalised cost difference (the outcome of the chosen option minus that of the
    forgone one, divided by ``c_range``). Q is odd and strictly increasing, convex for gains
    and concave for losses, which is what makes large regrets weigh more than proportionally.

    Args:
        d: Normalised cost differences, any shape. Must not contain NaN.
        alpha1: Weight of the sinh term, in ``(0, ALPHA_MAX]``.
        alpha2: Curvature of the sinh term, in ``(0, ALPHA_MAX]``.
        alpha3: Weight of the linear term, in ``(0, ALPHA_MAX]``.

    Returns:
        ``Q(D)`` as float64 with the shape of ``d``; saturated for very large ``|alpha2 D|``.
    """
    a1, a2, a3 = check_q_parameters(alpha1, alpha2, alpha3)
    x = np.asarray(d, dtype=np.float64)
    if np.isnan(x).any():
        raise fail("d", x, "real numbers (no NaN)")
    return regret_q_unchecked(x, a1, a2, a3)


def regret_q_unchecked(
    x: NDArray[np.float64], a1: float, a2: float, a3: float
) -> NDArray[np.float64]:
    """Unchecked :func:`regret_q` for the hot paths (parameters already validated)."""
    x = np.maximum(np.minimum(x, D_CAP), -D_CAP)  # np.clip's wrapper costs more
    arg = np.maximum(np.minimum(a2 * x, SINH_ARGUMENT_CAP), -SINH_ARGUMENT_CAP)
    return a1 * np.sinh(arg) + a3 * x


def probability_weight(
    p: ArrayLike, beta1: float, beta2: float, gamma0: float = 0.0, gamma1: float = 1.0
) -> NDArray[np.float64]:
    """Probability weighting ``w(p) = gamma0 + gamma1 exp(-beta1 (-ln p) ** beta2)``.

    Defined for ``0 < p < 1`` with ``w(0) = 0`` and ``w(1) = 1`` (docs/model.md section 4). With
    ``gamma0 = 0, gamma1 = 1`` it is Prelec's weight (the paper's form); the affine form fits
    measured subjects. ``beta2 < 1`` gives the inverse-S shape reported in the literature
    (small probabilities over-weighted), ``beta2 > 1`` an S shape.

    Args:
        p: Probabilities in ``[0, 1]``, any shape.
        beta1: Elevation, ``> 0``.
        beta2: Curvature, ``> 0``.
        gamma0: Affine offset, ``>= 0``.
        gamma1: Affine scale, ``> 0``, with ``gamma0 + gamma1 <= 1``.

    Returns:
        ``w(p)`` as float64 in ``[0, 1]`` with the shape of ``p``; non-decreasing in ``p``.
    """
    b1, b2, g0, g1 = check_w_parameters(beta1, beta2, gamma0, gamma1)
    return probability_weight_unchecked(check_probabilities("p", p), b1, b2, g0, g1)


def probability_weight_unchecked(
    p: NDArray[np.float64], b1: float, b2: float, g0: float, g1: float
) -> NDArray[np.float64]:
    """Unchecked :func:`probability_weight` (``p`` already in ``[0, 1]``)."""
    interior = (p > 0.0) & (p < 1.0)
    safe = np.where(interior, p, 0.5)
    with np.errstate(over="ignore"):
        inner = b1 * (-np.log(safe)) ** b2  # may overflow to inf: exp(-inf) = 0 is exact
    w = g0 + g1 * np.exp(-inner)
    return np.where(interior, w, np.where(p >= 1.0, 1.0, 0.0))
