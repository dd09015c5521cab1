"""The core of the simulation: per-episode state, the step's mechanics, events and metrics.

* :mod:`~regret_search_env.core.state`: :class:`.SearchState`, every fact of an episode once,
  and :class:`.RobotStatus`;
* :mod:`~regret_search_env.core.mechanics`: :class:`.Mechanics`, the one implementation of a
  step (decide, order, serve, tire, move, end);
* :mod:`~regret_search_env.core.events`: :class:`.StepEvents` and the episode's
  :class:`.EventLog`;
* :mod:`~regret_search_env.core.metrics`: :func:`~regret_search_env.core.metrics.episode_metrics`.

The world (:mod:`regret_search_env.world`), beliefs, station and planners are the pieces the
mechanics use; :class:`~regret_search_env.env.regret_search.RegretSearchEnv` is a thin
PettingZoo wrapper over this package. See docs/model.md section 6 for the step.
"""

from regret_search_env.core.events import EventLog, Finalisation, StepEvents
from regret_search_env.core.state import RobotStatus, SearchState

__all__ = ["EventLog", "Finalisation", "RobotStatus", "SearchState", "StepEvents"]
