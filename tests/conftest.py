"""Shared test configuration: hypothesis profiles sized for a 2-core CI machine."""

import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "default", max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("thorough", max_examples=2000, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


@pytest.fixture(autouse=True)
def _fresh_rllib_env_registration():
    """Each RLlib algorithm registers its env under one gymnasium id, and a second
    registration in the same process warns (an error under ``filterwarnings = error``):
    tests that build RLlib algorithms in one xdist worker would fail by order. Forget the
    id before each test, as a fresh process would."""
    import sys

    gymnasium = sys.modules.get("gymnasium")
    if gymnasium is not None:
        gymnasium.envs.registry.pop("rllib-multi-agent-env-v0", None)
    yield
