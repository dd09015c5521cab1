"""The learning signal both trainers share (regret_search_env.training.common), written once."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np
import pytest

from regret_search_env.env.config import SCENARIOS
from regret_search_env.training.common import (
    TRAIN_SEED_OFFSET,
    reward_scale,
    shape_rewards,
)

COMMON = "regret_search_env.training.common"
TRAINING = Path(__file__).resolve().parents[1] / "regret_search_env" / "training"


def test_team_reward_is_the_mean_of_each_copy():
    # two copies of three robots, env-major (SuperSuit's slot order)
    rewards = np.array([-1.0, -2.0, -6.0, 0.0, 0.0, -3.0], dtype=np.float32)
    shaped = shape_rewards(rewards, 3, team=True, scale=0.5)
    assert shaped.dtype == np.float32
    np.testing.assert_array_equal(shaped, [-1.5, -1.5, -1.5, -0.5, -0.5, -0.5])


def test_own_reward_is_only_scaled():
    rewards = [-1.0, -2.0, -6.0]
    shaped = shape_rewards(rewards, 3, team=False, scale=0.25)
    assert shaped.dtype == np.float64
    np.testing.assert_array_equal(shaped, [-0.25, -0.5, -1.5])


def test_a_copy_that_does_not_divide_the_slots_is_refused():
    with pytest.raises(ValueError):
        shape_rewards([1.0, 2.0, 3.0], 2, team=True, scale=1.0)


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_reward_scale_makes_a_wrong_declaration_cost_one(scenario):
    config = SCENARIOS[scenario]
    assert reward_scale(config) * abs(config.c_wrong) == pytest.approx(1.0)
    assert reward_scale(config) > 0


def test_both_trainers_take_the_signal_from_common():
    """Neither trainer computes the team mean, the scale or the seed offset itself."""
    for name in ("sb3.py", "rllib.py"):
        source = (TRAINING / name).read_text()
        tree = ast.parse(source)
        imported = {
            alias.name
            for node in ast.walk(tree)
            if isinstance(node, ast.ImportFrom)
            and node.module == "regret_search_env.training.common"
            for alias in node.names
        }
        assert {"reward_scale", "shape_rewards", "TRAIN_SEED_OFFSET"} <= imported, name
        assert "c_wrong" not in source, name
        literals = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)}
        assert TRAIN_SEED_OFFSET not in literals, name
        assert not re.search(r"\.mean\(|sum\(rewards", source), name
