"""Layer 4: agents that act on the environment, analytic and learned, behind one interface.

* :class:`Agent`: ``act(observations) -> actions`` and ``reset()``;
* analytic agents: :class:`RegretAgent`, :class:`ExpectedValueAgent`,
  :class:`AlwaysRequestAgent`, :class:`NeverRequestAgent`, :class:`RandomAgent`, each built
  with ``.for_env(env, ...)``;
* teams (:data:`TEAMS`, :func:`make_team`, :func:`run_episode`): an agent plus the station's
  model under one name (``regret``, ``ev``, ``always``, ``never``, ``random``).
"""

from regret_search_env.agents.analytic import (
    AlwaysRequestAgent,
    DecisionModelAgent,
    ExpectedValueAgent,
    NeverRequestAgent,
    RandomAgent,
    RegretAgent,
)
from regret_search_env.agents.base import Agent
from regret_search_env.agents.teams import TEAMS, TeamSpec, make_team, run_episode, team_names

__all__ = [
    "TEAMS",
    "Agent",
    "AlwaysRequestAgent",
    "DecisionModelAgent",
    "ExpectedValueAgent",
    "NeverRequestAgent",
    "RandomAgent",
    "RegretAgent",
    "TeamSpec",
    "make_team",
    "run_episode",
    "team_names",
]
