"""regret-search-env: human-multi-robot search with a regret model of human emotion.

A PettingZoo implementation of L. Jiang and Y. Wang, *Respect Your Emotion: Human-Multi-Robot
Teaming based on Regret Decision Model* (IEEE CASE 2019). The layers, each importing only
the ones above it in this list:

1. :mod:`regret_search_env.decision`: the regret and expected-value models;
2. :mod:`regret_search_env.beliefs`, :mod:`regret_search_env.world`,
   :mod:`regret_search_env.station`, :mod:`regret_search_env.planners`;
3. :mod:`regret_search_env.core`: the per-episode state, the step's mechanics, events and
   metrics;
4. the environment, :mod:`regret_search_env.regret_search_v0` (a thin PettingZoo wrapper
   over the core);
5. :mod:`regret_search_env.agents`.
"""

__version__ = "0.1.0"

from regret_search_env import regret_search_v0

__all__ = ["__version__", "regret_search_v0"]
