"""The one interface every agent implements, analytic or learned.

An :class:`Agent` controls the whole team: ``act`` maps the observations of every live robot
(a dict keyed by agent name, as ``ParallelEnv.reset``/``step`` return them) to their actions.
Agents act from observations alone; whatever else they need (costs, the schedule, the number
of robots) they take from the environment's public configuration when they are built with
``for_env``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray


def stack_observations(observations: Mapping[str, Any], names: list[str]) -> NDArray[np.float32]:
    """The ``(n, D)`` observation vectors of ``names``, in either observation mode.

    An env built with ``observation_mode="dict"`` gives ``{"observation": vector,
    "action_mask": mask}`` per robot; agents act on the vector (the mask is the ``pending``
    entry of the vector already), so both modes give the same actions.
    """
    rows = [observations[a] for a in names]
    return np.stack([o["observation"] if isinstance(o, Mapping) else o for o in rows])


class Agent(ABC):
    """A policy for all robots of a team."""

    #: Short name used in tables (the team name).
    name: str = "agent"

    @abstractmethod
    def act(self, observations: dict[str, NDArray[np.float32]]) -> dict[str, int]:
        """Return an action (0 = accept own detection, 1 = ask the human) per agent."""

    def reset(self, seed: int | None = None) -> None:  # noqa: B027 - optional hook
        """Forget any episode state (and reseed, for stochastic agents)."""
