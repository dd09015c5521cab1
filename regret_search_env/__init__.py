"""regret-search-env: human-multi-robot search with a regret model of human emotion.

A PettingZoo implementation of L. Jiang and Y. Wang, *Respect Your Emotion: Human-Multi-Robot
Teaming based on Regret Decision Model* (IEEE CASE 2019). The layers, each importing only
the ones above it in this list:

1. :mod:`regret_search_env.decision`: the regret and expected-value models;
2. :mod:`regret_search_env.beliefs`, :mod:`regret_search_env.world`,
   :mod:`regret_search_env.station`, :mod:`regret_search_env.planning`;
3. :mod:`regret_search_env.core`: the per-episode state, the step's mechanics, events and
   metrics;
4. the environment, :mod:`regret_search_env.regret_search_v0` (a thin PettingZoo wrapper
   over the core);
5. :mod:`regret_search_env.agents`;
6. the tools, split by job: :mod:`regret_search_env.experiments` (bench, reproduce,
   claims, calibration, fatigue), :mod:`regret_search_env.figures`,
   :mod:`regret_search_env.training` (SB3 and RLlib), :mod:`regret_search_env.elicitation`
   (a human study), :mod:`regret_search_env.perf`, and :mod:`regret_search_env.cli`, the
   ``regret-search`` command, on top of them all. Nothing in layers 1-5 imports a tool;
   none of the tools is imported by ``import regret_search_env``.
"""

__version__ = "0.1.0"

from regret_search_env import regret_search_v0

__all__ = ["__version__", "regret_search_v0"]
