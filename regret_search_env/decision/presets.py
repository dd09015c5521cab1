"""Named parameter sets of the regret model (SPEC section 4).

``yg``
    A subject measured by the same lab and published in its later public code:
    ``Q(D) = 8.541e-9 D + 1.305 sinh(2.388 D)`` and
    ``w(p) = 0.0575 + 0.8853 exp(-3.26 (-ln p) ** 5.215)``.
"""

from __future__ import annotations

#: Preset name -> keyword arguments of :class:`~regret_search_env.decision.RegretModel`.
PRESETS: dict[str, dict[str, float]] = {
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
DEFAULT_PRESET = "yg"
