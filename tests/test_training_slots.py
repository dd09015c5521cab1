"""Training through the batched simulator (RobotSlots) is training through SuperSuit.

Both give every robot of every copy one slot, the same worlds, rewards and resets, so PPO
and DQN, seeded alike, must learn the very same weights through either.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="the rl extra: pip install '.[rl]'")
pytest.importorskip("supersuit", reason="the rl extra: pip install '.[rl]'")

from regret_search_env.agents.learned import read_metadata
from regret_search_env.regret_search_v0 import mo_parallel_env, parallel_env
from regret_search_env.training.common import tradeoff_rewards
from regret_search_env.training.slots import RobotSlots
from regret_search_env.vector import VectorSearch

SMALL = {"n_steps": 32, "batch_size": 64, "n_epochs": 1}
SMALL_DQN = {"learning_starts": 50, "buffer_size": 2_000, "batch_size": 32, "train_freq": 4}


def weights(path) -> dict[str, np.ndarray]:
    data = np.load(path / "policy.npz")
    return {k: data[k] for k in data.files}


@pytest.mark.slow
@pytest.mark.parametrize(
    ("algo", "scenario", "kw"),
    [
        ("ppo", "high_accuracy_low_cost", {"hyper": SMALL}),
        ("ppo", "low_accuracy_high_cost", {"hyper": SMALL, "workload_weight": 0.5}),
        ("ppo", "fatigue", {"hyper": SMALL, "credit": "own"}),
        ("dqn", "high_accuracy_low_cost", {"hyper": SMALL_DQN}),
    ],
)
def test_the_same_policy_through_either_engine(tmp_path, algo, scenario, kw):
    """Seeded alike, 2,000-odd robot-steps give bit-identical weights on both engines."""
    from regret_search_env.training.sb3 import train

    common = dict(n_envs=3, checkpoint_freq=0, progress_bar=False, **kw)
    for engine in ("vector", "supersuit"):
        train(algo, scenario, "regret", 1_920, 4, tmp_path / engine, engine=engine, **common)
    a, b = weights(tmp_path / "vector"), weights(tmp_path / "supersuit")
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    assert read_metadata(tmp_path / "vector")["hyperparameters"]["engine"] == "vector"


def test_slots_follow_supersuit_layout_and_rewards():
    """Slot b R + r is robot r of copy b; ends mark all R slots with their last observation."""
    env = parallel_env("high_accuracy_low_cost", n_robots=3, region_shape=(4, 4), n_objects=6)
    slots = RobotSlots(VectorSearch(env, 2))
    slots.seed(7)
    obs = slots.reset()
    assert obs.shape == (6, env.layout.size) and slots.num_envs == 6
    first, _ = env.reset(seed=7 + 1)  # copy 1 starts from seed 7 + 1
    assert np.array_equal(obs[3:], np.stack(list(first.values())))
    total = np.zeros(6)
    while True:
        slots.step_async(np.ones(6, dtype=np.int64))
        obs, rewards, dones, infos = slots.step_wait()
        assert rewards.dtype == np.float32
        total += rewards
        if dones.any():
            ended = np.flatnonzero(dones)
            assert len(ended) % 3 == 0 and all("terminal_observation" in infos[i] for i in ended)
            break


def test_tradeoff_rewards_are_the_multi_objective_signal():
    """With a workload weight each slot's reward is found - lambda * services of its step."""
    cfg = {"n_robots": 3, "region_shape": (4, 4), "n_objects": 6}
    batch = VectorSearch(parallel_env("low_accuracy_high_cost", **cfg), 1)
    slots = RobotSlots(batch, workload_weight=0.25)
    slots.seed(11)
    slots.reset()
    mo = mo_parallel_env("low_accuracy_high_cost", **cfg)
    mo.reset(seed=11)
    rng = np.random.default_rng(0)
    for _ in range(40):
        actions = rng.integers(0, 2, 3)
        slots.step_async(actions)
        _, rewards, dones, _ = slots.step_wait()
        _, vectors, *_ = mo.step(
            {a: int(x) for a, x in zip(mo.possible_agents, actions, strict=True)}
        )
        want = [tradeoff_rewards(vectors[a], 0.25) for a in mo.possible_agents]
        assert rewards.tolist() == np.float32(want).tolist()
        if dones.any():
            break
