"""A batched simulator: ``B`` independent episodes in one state, stepped by compiled code.

:class:`VectorSearch` holds the episodes (:class:`~regret_search_env.vector.state.BatchState`,
the core's state with a leading episode axis) and steps them with the compiled twin of the
core's step (:mod:`regret_search_env.vector.kernels`); every episode is bit-identical to the
PettingZoo environment on the same seed. :func:`compiled_support` says whether a
configuration runs compiled; the others run on the ``"reference"`` engine (one environment
per episode) behind the same interface. :class:`RobotVectorEnv` presents every robot of the
batch as one sub-environment of a Gymnasium ``VectorEnv`` (what CleanRL-style loops step);
:class:`regret_search_env.training.slots.RobotSlots` does the same for Stable-Baselines3.
"""

from regret_search_env.vector.engine import ENGINES, MAX_ROBOTS, VectorSearch, compiled_support
from regret_search_env.vector.gym import RobotVectorEnv
from regret_search_env.vector.state import BatchState, EpisodeView

__all__ = [
    "ENGINES",
    "MAX_ROBOTS",
    "BatchState",
    "EpisodeView",
    "RobotVectorEnv",
    "VectorSearch",
    "compiled_support",
]
