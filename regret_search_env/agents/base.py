"""The one interface every agent implements, analytic or learned.

An :class:`Agent` controls the whole team: ``act`` maps the observations of every live robot
(a dict keyed by agent name, as ``ParallelEnv.reset``/``step`` return them) to their actions.
Agents act from observations alone; whatever else they need (costs, the schedule, the number
of robots) they take from the environment's public configuration when they are built with
``for_env``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import NDArray


class Agent(ABC):
    """A policy for all robots of a team."""

    #: Short name used in tables (the team name).
    name: str = "agent"

    @abstractmethod
    def act(self, observations: dict[str, NDArray[np.float32]]) -> dict[str, int]:
        """Return an action (0 = accept own detection, 1 = ask the human) per agent."""

    def reset(self, seed: int | None = None) -> None:  # noqa: B027 - optional hook
        """Forget any episode state (and reseed, for stochastic agents)."""
