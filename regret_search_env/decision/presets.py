"""Named parameter sets of the regret model (docs/model.md section 4).

``calibrated`` (the default)
    **Derived by search, not measured: this is not the paper's subject 12**, whose
    parameters the paper does not publish. ``regret-search calibrate``
    (:mod:`regret_search_env.experiments.calibrate`) searched a Latin hypercube of 48
    parameter sets plus 16 local refinements inside the ranges the literature reports
    (``alpha1`` in [0.2, 2], ``alpha2`` in [0.5, 3], ``alpha3`` in [0.01, 1], Prelec's
    ``w`` with ``beta1`` in [0.5, 1.5] and an inverse-S ``beta2`` in [0.35, 0.95]), scoring
    each by its smallest claim margin (the t statistic of the paired regret-minus-ev
    difference) over the claims of docs/model.md section 9 on 8 paired seeds of both paper
    scenarios, and verified the winner on 30 fresh seeds (8 to 37): every claim holds, the
    smallest margin is t = 13.9 ("somewhat fewer objects found" when the human is
    expensive). The full output (parameters, every margin, the seeds, the command, the
    runners-up) is ``calibration.json`` beside this file (package data), and the preset's
    parameters are read from it: the shipped preset and its record are one thing. Running
    ``regret-search calibrate`` again writes its own file elsewhere (``--out``) and never
    changes this one; use such a result with ``--regret-profile FILE``.
    Its weight is inverse-S (small probabilities over-weighted), its Q convex for gains.
``yg``
    A subject measured by the same lab and published in its later public code:
    ``Q(D) = 8.541e-9 D + 1.305 sinh(2.388 D)`` and
    ``w(p) = 0.0575 + 0.8853 exp(-3.26 (-ln p) ** 5.215)``. Its weight is S-shaped
    (``beta2 > 1``) and saturates at ``gamma0`` below ``p ~ 0.3``.
"""

from __future__ import annotations

import json
from importlib import resources

#: The parameters of a regret model, in the order of its constructor.
_PARAMS = ("alpha1", "alpha2", "alpha3", "beta1", "beta2", "gamma0", "gamma1")


def shipped_calibration() -> dict[str, object]:
    """The committed output of ``regret-search calibrate``, ``calibration.json`` (package data).

    Raises:
        ValueError: If the file lacks the parameters of a regret model (a broken install).
    """
    text = resources.files(__package__).joinpath("calibration.json").read_text()
    data = json.loads(text)
    params = data.get("params") if isinstance(data, dict) else None
    if not isinstance(params, dict) or set(params) != set(_PARAMS):
        raise ValueError(
            f"calibration.json params = {params!r} is out of range: expected the keys {_PARAMS}"
        )
    return data


_CALIBRATED: dict[str, float] = shipped_calibration()["params"]  # type: ignore[assignment]

#: Preset name -> keyword arguments of :class:`~regret_search_env.decision.RegretModel`.
PRESETS: dict[str, dict[str, float]] = {
    "calibrated": {k: float(_CALIBRATED[k]) for k in _PARAMS},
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
