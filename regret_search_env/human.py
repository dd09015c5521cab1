"""The human operator's fatigue: a cost of service that grows with the work done.

The paper's two scenarios stand for a fresh operator (``c_H(n) = -1.5 n``) and a tired one
(``c_H(n) = -10 n``). :class:`FatigueModel` joins them within one episode: the operator's
fatigue ``f`` in ``[0, 1]`` is an exponentially weighted average of how busy they were,

    ``f_(t+1) = (1 - rate) f_t + rate * busy_t``,  ``busy_t = services_t / k``,

and the slope of the human-cost schedule moves from the fresh value toward the tired one,

    ``c_H(n; f) = (fresh_slope + f (tired_slope - fresh_slope)) n``.

Every schedule along the way is linear with a negative slope, so strictly decreasing, and
Theorem 1 and the station's orderings hold at every step. Fatigue is stored rounded to
``float32``, the precision of the observation, so an agent that reads ``f`` from its
observation computes exactly the costs the environment charges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from regret_search_env._validation import check_real, fail


@dataclass(frozen=True)
class FatigueModel:
    """An operator who tires with work (see the module docstring).

    Attributes:
        fresh_slope: Slope of ``c_H(n)`` when rested (``f = 0``), ``< 0``.
        tired_slope: Slope when exhausted (``f = 1``), ``<= fresh_slope`` (tiring makes
            service costlier, never cheaper).
        rate: Weight of the latest step in the busy average, in ``(0, 1]``; about
            ``1 / rate`` steps of full work tire a fresh operator by ``1 - 1/e``.
        initial: Fatigue at the start of an episode, in ``[0, 1]``.
    """

    fresh_slope: float = -1.5
    tired_slope: float = -10.0
    rate: float = 0.02
    initial: float = 0.0

    def __post_init__(self) -> None:
        fresh = check_real("fatigue.fresh_slope", self.fresh_slope, high=0.0, high_open=True)
        tired = check_real("fatigue.tired_slope", self.tired_slope, high=0.0, high_open=True)
        if tired > fresh:
            raise fail(
                "fatigue.tired_slope", tired, f"a slope <= fresh_slope = {fresh:g} (costlier)"
            )
        object.__setattr__(self, "fresh_slope", fresh)
        object.__setattr__(self, "tired_slope", tired)
        object.__setattr__(
            self, "rate", check_real("fatigue.rate", self.rate, low=0.0, low_open=True, high=1.0)
        )
        object.__setattr__(
            self, "initial", check_real("fatigue.initial", self.initial, low=0.0, high=1.0)
        )

    def slope(self, fatigue: float) -> float:
        """Slope of ``c_H(n)`` at fatigue ``f``."""
        return self.fresh_slope + fatigue * (self.tired_slope - self.fresh_slope)

    def costs(self, fatigue: float, n_positions: int) -> NDArray[np.float64]:
        """``[c_H(1), ..., c_H(n_positions)]`` at fatigue ``f``."""
        return self.slope(fatigue) * np.arange(1, n_positions + 1, dtype=np.float64)

    def update(self, fatigue: float, busy: float) -> float:
        """Fatigue after a step in which the human was busy a fraction ``busy`` of the time."""
        value = (1.0 - self.rate) * fatigue + self.rate * min(max(busy, 0.0), 1.0)
        return float(np.float32(min(max(value, 0.0), 1.0)))

    def start(self) -> float:
        """Fatigue at the start of an episode (rounded like every later value)."""
        return float(np.float32(self.initial))
