"""Named parameter sets of the regret model (SPEC section 4).

``calibrated`` (the default)
    **Derived by search, not measured: this is not the paper's subject 12**, whose
    parameters the paper does not publish. ``regret-search calibrate`` (the script
    :mod:`baselines.calibrate`, kept in the repository) searched a Latin hypercube of 48
    parameter sets plus 16 local refinements inside the ranges the literature reports
    (``alpha1`` in [0.2, 2], ``alpha2`` in [0.5, 3], ``alpha3`` in [0.01, 1], Prelec's
    ``w`` with ``beta1`` in [0.5, 1.5] and an inverse-S ``beta2`` in [0.35, 0.95]), scoring
    each by its smallest claim margin (the t statistic of the paired regret-minus-ev
    difference) over the claims of SPEC section 9 on 8 paired seeds of both paper
    scenarios, and verified the winner on 30 fresh seeds (8 to 37): every claim holds, the
    smallest margin is t = 13.9 ("somewhat fewer objects found" when the human is
    expensive). The full output (parameters, every margin, the seeds, the command, the
    runners-up) is ``calibration.json`` beside this file; a test keeps the two identical.
    Its weight is inverse-S (small probabilities over-weighted), its Q convex for gains.
``yg``
    A subject measured by the same lab and published in its later public code:
    ``Q(D) = 8.541e-9 D + 1.305 sinh(2.388 D)`` and
    ``w(p) = 0.0575 + 0.8853 exp(-3.26 (-ln p) ** 5.215)``. Its weight is S-shaped
    (``beta2 > 1``) and saturates at ``gamma0`` below ``p ~ 0.3``.
"""

from __future__ import annotations

#: Preset name -> keyword arguments of :class:`~regret_search_env.decision.RegretModel`.
PRESETS: dict[str, dict[str, float]] = {
    "calibrated": {
        "alpha1": 1.2008,
        "alpha2": 2.6847,
        "alpha3": 0.5569,
        "beta1": 0.5808,
        "beta2": 0.3968,
        "gamma0": 0.0,
        "gamma1": 1.0,
    },
    "yg": {
        "alpha1": 1.305,
        "alpha2": 2.388,
        "alpha3": 8.541e-9,
        "beta1": 3.26,
        "beta2": 5.215,
        "gamma0": 0.0575,
        "gamma1": 0.8853,
    },
}

#: The preset a regret team uses when none is named.
DEFAULT_PRESET = "calibrated"
