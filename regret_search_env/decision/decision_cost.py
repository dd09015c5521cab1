"""Expected value with a wrong-detection cost of its own, for deciding only.

:class:`~regret_search_env.decision.models.ExpectedValueModel` decides with the cost the
environment charges, ``e_v(n) = c_H(n) - (1 - p) c_w``. A decision maker who weighs a wrong
detection more or less than it is charged is still risk-neutral, only with another cost:
:class:`DecisionCostEVModel` decides with ``e(n) = c_H(n) - (1 - p) c_w'`` for its own
``c_w' < 0``, whatever ``c_w`` the caller passes, while the environment goes on charging its
own ``c_w``. Sweeping ``c_w'`` traces the expected-value team's trade-off between the
human's workload and the objects found (the ``front`` study, docs/model.md section 4):
a regret team that lies beyond that curve does more than ask more or less often.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from regret_search_env._validation import check_real
from regret_search_env.decision.models import ExpectedValueModel

__all__ = ["DecisionCostEVModel"]


@dataclass(frozen=True)
class DecisionCostEVModel(ExpectedValueModel):
    """Expected value with its own wrong-detection cost: ``e(n) = c_H(n) - (1 - p) c_w'``.

    Still in the separable form of expected value (``w = p``, ``qx = c_H``, ``qy = c_w'``),
    so the station's compiled paths evaluate it; only the second term is the model's own
    cost instead of the ``c_w`` it is given. With ``c_w'`` equal to the environment's
    ``c_w`` it decides exactly like :class:`ExpectedValueModel`.

    Args:
        c_w: The wrong-detection cost it decides with, a finite number ``< 0``.

    Raises:
        ValueError: Naming ``c_w``, for a cost that is not finite and negative.
    """

    c_w: float = -30.0

    name: ClassVar[str] = "ev_cw"

    def __post_init__(self) -> None:
        object.__setattr__(self, "c_w", check_real("c_w", self.c_w, high=0.0, high_open=True))

    def terms_unchecked(
        self, c_h: NDArray[np.float64], c_w: NDArray[np.float64], c_range: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``qx = c_H`` and ``qy = c_w'`` (the model's own cost, in the shape of ``c_w``)."""
        return c_h, np.full(np.shape(c_w), self.c_w, dtype=np.float64)
