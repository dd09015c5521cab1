"""The weight-conditioned policy: per-episode weights in the slots, its format, and folding."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="the rl extra: pip install '.[rl]'")

from regret_search_env.agents.learned import LearnedAgent, read_metadata, read_policy
from regret_search_env.regret_search_v0 import parallel_env
from regret_search_env.training.conditioned import conditioned_range, fold_weight
from regret_search_env.training.slots import WEIGHT_FIELD, RobotSlots, weight_input
from regret_search_env.vector import VectorSearch

CFG = {"n_robots": 3, "region_shape": (4, 4), "n_objects": 6}
SMALL = {"n_steps": 32, "batch_size": 64, "n_epochs": 1}


def slots(weight_range=(0.1, 0.3), n_envs=2, seed=5) -> RobotSlots:
    batch = VectorSearch(parallel_env("high_accuracy_low_cost", **CFG), n_envs)
    s = RobotSlots(batch, weight_range=weight_range)
    s.seed(seed)
    return s


def test_each_episode_draws_its_weight_sees_it_and_is_rewarded_with_it():
    """The entry is (lambda - lo) / (hi - lo) all episode; rewards use that episode's lambda."""
    s = slots()
    obs = s.reset()
    n = s.batch.layout.size
    assert obs.shape == (6, n + 1) and s.observation_space.shape == (n + 1,)
    assert s.observation_space.high[-1] == WEIGHT_FIELD[2]
    lams = s.weights.copy()
    assert np.all((0.1 <= lams) & (lams <= 0.3)) and lams[0] != lams[1]
    assert np.allclose(obs[:, -1], np.repeat((lams - 0.1) / 0.2, 3), atol=1e-7)
    rng = np.random.default_rng(1)
    ended = 0
    for _ in range(400):
        found0, served0 = s.batch.counts()
        s.step_async(rng.integers(0, 2, 6))
        obs, rewards, dones, infos = s.step_wait()
        found1, served1 = s.batch.counts()
        done = dones.reshape(2, 3)[:, 0]
        for b in range(2):
            if done[b]:
                continue  # its counts restarted; the ended episode is checked below
            want = (found1[b] - found0[b]) - lams[b] * (served1[b] - served0[b])
            assert np.allclose(rewards[3 * b : 3 * b + 3], want, atol=1e-6)
        for b in np.flatnonzero(done):
            ended += 1
            last = infos[3 * b]["terminal_observation"]
            assert np.isclose(last[-1], (lams[b] - 0.1) / 0.2, atol=1e-7)  # the ended one's
            assert s.weights[b] != lams[b]  # the next episode drew another
        lams = s.weights.copy()
        assert np.allclose(obs[:, -1], np.repeat((lams - 0.1) / 0.2, 3), atol=1e-7)
    assert ended >= 2


def test_weights_follow_the_seed():
    """Seeded alike, two slot sets draw the same weights; another seed draws others."""
    a, b, c = slots(seed=3), slots(seed=3), slots(seed=4)
    for s in (a, b, c):
        s.reset()
    assert np.array_equal(a.weights, b.weights) and not np.array_equal(a.weights, c.weights)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"weight_range": (0.3, 0.1)}, "weight_range"),
        ({"weight_range": (-0.1, 0.1)}, "weight_range"),
        ({"weight_range": (0.1, float("inf"))}, "weight_range"),
        ({"weight_range": (0.1, 0.2), "workload_weight": 0.1}, "workload_weight"),
    ],
)
def test_bad_ranges_are_refused(kw, match):
    batch = VectorSearch(parallel_env("high_accuracy_low_cost", **CFG), 1)
    with pytest.raises(ValueError, match=match):
        RobotSlots(batch, **kw)


def test_weight_input_maps_the_range_to_the_unit_interval():
    assert np.allclose(weight_input([0.1, 0.2, 0.3], (0.1, 0.3)), [0.0, 0.5, 1.0])


@pytest.mark.slow
def test_trained_policy_records_the_entry_and_folds_into_ordinary_policies(tmp_path):
    """Refused as it is; folded at a weight it acts as the network with that entry."""
    from regret_search_env.training.sb3 import train

    kw = {"n_envs": 2, "checkpoint_freq": 0, "progress_bar": False, "hyper": SMALL}
    train("ppo", "high_accuracy_low_cost", "ev", 1_000, 0, tmp_path / "c", **kw,
          weight_range=(0.1, 0.2))  # fmt: skip
    meta = read_metadata(tmp_path / "c")
    assert meta["conditioned"]["range"] == [0.1, 0.2] and meta["workload_weight"] is None
    assert meta["observation"]["fields"][-1] == WEIGHT_FIELD[0]
    assert meta["observation"]["shape"] == [17] and "per episode" in meta["training_signal"]
    assert conditioned_range(tmp_path / "c") == (0.1, 0.2)
    env = parallel_env("high_accuracy_low_cost", station="ev")
    with pytest.raises(ValueError, match="observation shape"):
        LearnedAgent.load(tmp_path / "c", env)

    full = read_policy(tmp_path / "c")
    obs, _ = env.reset(seed=10_000)
    x = np.stack(list(obs.values())).astype(np.float32)
    for w in (0.1, 0.14, 0.2):
        out = fold_weight(tmp_path / "c", w, tmp_path / f"w{w}")
        agent = LearnedAgent.load(out, env)
        folded = read_metadata(out)
        assert folded["workload_weight"] == w and folded["conditioned"]["folded_at"] == w
        assert folded["training_signal"] == f"found - {w:g} * services"
        assert folded["observation"] == read_metadata(tmp_path / "c")["observation"] | {
            "fields": meta["observation"]["fields"][:-1],
            "shape": [16],
            "low": meta["observation"]["low"][:-1],
            "high": meta["observation"]["high"][:-1],
        }
        entry = np.full((len(x), 1), (w - 0.1) / 0.1, dtype=np.float32)
        want = full(np.concatenate([x, entry], axis=1))
        assert np.allclose(agent.action_probabilities(x), want, atol=1e-6)
    a = read_policy(tmp_path / "w0.1")
    b = read_policy(tmp_path / "w0.2")
    assert not np.allclose(a.biases[0], b.biases[0])  # the weight moves the first layer
    with pytest.raises(ValueError, match="weight"):
        fold_weight(tmp_path / "c", 0.25, tmp_path / "out_of_range")
    fold_weight(tmp_path / "c", 0.25, tmp_path / "x", extrapolate=True)
    with pytest.raises(ValueError, match="weight-conditioned"):
        fold_weight(tmp_path / "w0.1", 0.15, tmp_path / "refold")  # a folded one


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"weight_range": (0.1, 0.2), "workload_weight": 0.1}, "workload_weight"),
        ({"weight_range": (0.1, 0.2), "engine": "supersuit"}, "engine"),
        ({"weight_range": (0.2, 0.2)}, "weight_range"),
    ],
)
def test_train_refuses_bad_conditioned_options(tmp_path, kw, match):
    from regret_search_env.training.sb3 import train

    with pytest.raises(ValueError, match=match):
        train("ppo", "high_accuracy_low_cost", "ev", 100, 0, tmp_path / "p", progress_bar=False,
              **kw)  # fmt: skip
    assert not (tmp_path / "p").exists()
