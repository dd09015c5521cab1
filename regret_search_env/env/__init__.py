"""Layer 3: the PettingZoo environment, its configuration, observations and rendering."""

from regret_search_env.env.config import SCENARIOS, ScenarioConfig
from regret_search_env.env.multi_objective import MORegretSearchEnv
from regret_search_env.env.observation import OBSERVATION_FIELDS, OBSERVATION_VERSION
from regret_search_env.env.regret_search import RegretSearchEnv, RobotStatus, StepEvents

__all__ = [
    "OBSERVATION_FIELDS",
    "OBSERVATION_VERSION",
    "SCENARIOS",
    "MORegretSearchEnv",
    "RegretSearchEnv",
    "RobotStatus",
    "ScenarioConfig",
    "StepEvents",
]
