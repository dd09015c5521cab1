"""The multi-objective environment: reward vectors, their space, and MOMAland's API.

The vector of every step must add up (``scalar_weights``) to the scalar reward of the
environment, and its totals to the episode's metrics; seeds give bit-identical vectors.
MOMAland's own API test runs when ``momaland`` is installed (the ``mo`` extra); the same
contract is also checked here against the documented API, without it.
"""

from __future__ import annotations

import math
import random
import warnings

import numpy as np
import pytest
from gymnasium import spaces

from regret_search_env import regret_search_v0
from regret_search_env.agents import make_team
from regret_search_env.env.multi_objective import (
    COST_OBJECTIVES,
    OBJECTIVE_INDEX,
    OBJECTIVES,
    MORegretSearchEnv,
)

PAPER = ("high_accuracy_low_cost", "low_accuracy_high_cost")


def mo_team(team: str, scenario: str, seed: int, **overrides):
    """The multi-objective environment of ``team``'s station, and the team's agent."""
    env, agent = make_team(team, scenario, seed=seed, **overrides)
    mo = MORegretSearchEnv(env.config, station=env.station_model, ordering=env.ordering)
    return mo, agent


def play(env: MORegretSearchEnv, act, seed: int):
    """Play an episode; per step the ``(R, n)`` vectors and the ``(R,)`` scalar rewards."""
    obs, _ = env.reset(seed=seed)
    vectors, scalars = [], []
    while env.agents:
        obs, rew, _, _, infos = env.step(act(obs))
        vectors.append(np.stack([rew[a] for a in env.possible_agents]))
        scalars.append([infos[a]["scalar_reward"] for a in env.possible_agents])
    return np.array(vectors), np.array(scalars)


def random_actions(env: MORegretSearchEnv, seed: int):
    rng = np.random.default_rng(seed)
    return lambda obs: {a: int(rng.integers(2)) for a in env.agents}


CASES = [
    pytest.param(team, scenario, overrides, id=f"{team}-{scenario}-{'-'.join(overrides.values())}")
    for team in ("random", "regret", "ev", "always")
    for scenario in PAPER
    for overrides in ({}, {"human_cost_at": "admission"}, {"reward": "incurred"})
] + [
    pytest.param("regret", "fatigue", {}, id="regret-fatigue"),
    pytest.param("random", "fatigue", {"human_cost_at": "admission"}, id="random-fatigue-adm"),
    pytest.param("random", "path_planning", {}, id="random-path_planning"),
]


@pytest.mark.parametrize(("team", "scenario", "overrides"), CASES)
def test_vectors_sum_to_the_scalar_reward_on_every_step(team, scenario, overrides):
    env, agent = mo_team(team, scenario, seed=5, **overrides)
    agent.reset(5)
    act = random_actions(env, 5) if team == "random" else agent.act
    vectors, scalars = play(env, act, seed=5)
    assert vectors.dtype == np.float32 and vectors.shape[2] == len(OBJECTIVES)
    weighted = vectors.astype(np.float64) @ env.scalar_weights
    # float32 entries: the scalar to float32 precision, on every step of every robot
    np.testing.assert_allclose(weighted, scalars, rtol=1e-6, atol=1e-4)
    box = env.reward_space("robot_0")
    assert all(box.contains(v) for v in vectors.reshape(-1, len(OBJECTIVES)))
    # The totals are the episode's metrics.
    m = env.metrics()
    total = vectors.astype(np.float64).sum(axis=(0, 1))
    k = int(np.count_nonzero(env.world.objects))
    assert total[OBJECTIVE_INDEX["found"]] == pytest.approx(m["objects_found_pct"] * k / 100)
    assert -total[OBJECTIVE_INDEX["services"]] == m["human_services"]
    assert total[OBJECTIVE_INDEX["human_cost"]] == pytest.approx(m["cost_human"], abs=1e-3)
    assert total[OBJECTIVE_INDEX["travel_cost"]] == pytest.approx(m["cost_travel"], abs=1e-3)
    assert total[OBJECTIVE_INDEX["wrong_cost"]] == pytest.approx(m["cost_wrong"])
    assert -total[OBJECTIVE_INDEX["wrong"]] == m["false_alarms"] + m["misses"]
    assert total[OBJECTIVE_INDEX["unfound_cost"]] == pytest.approx(m["cost_missed"])
    assert -total[OBJECTIVE_INDEX["unfound"]] * env.config.c_wrong == pytest.approx(
        m["cost_missed"]
    )
    # The end charge arrives on the last step only.
    assert not vectors[:-1, :, OBJECTIVE_INDEX["unfound_cost"]].any()
    key = "mission_cost" if env.config.reward == "mission" else "incurred_cost"
    assert weighted.sum() == pytest.approx(m[key], rel=1e-6)


def test_incurred_rewards_leave_out_the_end_charge():
    mission = regret_search_v0.mo_parallel_env("low_accuracy_high_cost")
    incurred = regret_search_v0.mo_parallel_env("low_accuracy_high_cost", reward="incurred")
    weights = dict(zip(OBJECTIVES, mission.scalar_weights, strict=True))
    assert [n for n, w in weights.items() if w == 1.0] == list(COST_OBJECTIVES)
    assert incurred.scalar_weights[OBJECTIVE_INDEX["unfound_cost"]] == 0.0
    with pytest.raises(ValueError):
        mission.scalar_weights[0] = 1.0  # read-only


def test_a_rejected_waiter_pays_no_human_cost_at_service():
    """The regret station turns admitted waiters away when all ask: none of them pays c_H."""
    env = regret_search_v0.mo_parallel_env("high_accuracy_low_cost", human_cost_at="service")
    env.reset(seed=2)
    admitted, rejected_after_admission = set(), 0
    i_h = OBJECTIVE_INDEX["human_cost"]
    while env.agents:
        _, rew, *_ = env.step(dict.fromkeys(env.agents, 1))  # every pending robot asks
        ev = env.history[-1]
        for r in ev.rejections:
            if r in admitted:
                rejected_after_admission += 1
                assert rew[f"robot_{r}"][i_h] == 0.0
                admitted.discard(r)
        admitted |= {r for r, _ in ev.admissions}
        for r in ev.services:
            assert rew[f"robot_{r}"][i_h] < 0.0
            admitted.discard(r)
    assert rejected_after_admission > 0  # the premise: the case happened


def test_seeds_give_bit_identical_vectors():
    runs = []
    for _ in range(2):
        env = regret_search_v0.mo_parallel_env("high_accuracy_low_cost")
        runs.append(play(env, random_actions(env, 11), seed=11)[0])
    assert runs[0].tobytes() == runs[1].tobytes()
    other = regret_search_v0.mo_parallel_env("high_accuracy_low_cost")
    assert play(other, random_actions(other, 11), seed=12)[0].tobytes() != runs[0].tobytes()


def test_reward_space_contract():
    """MOMAland's ``MOParallelEnv`` contract, checked against the documented API."""
    env = regret_search_v0.mo_parallel_env("fatigue")
    assert env.metadata["name"] == "regret_search_mo_v0"
    assert env.unwrapped is env  # reward_space is read from ``unwrapped`` by MOMAland
    for agent in env.possible_agents:
        box = env.reward_space(agent)
        assert isinstance(box, spaces.Box) and box.dtype == np.float32
        assert box is env.reward_space(agent) is env.reward_spaces[agent]
        assert box.shape == (len(OBJECTIVES),)
        assert np.all(np.isfinite(box.low)) and np.all(np.isfinite(box.high))
        assert np.all(box.low <= box.high)
    obs, infos = env.reset(seed=0, options={"options": 1})
    assert set(obs) == set(infos) == set(env.agents) == set(env.possible_agents)
    rng = random.Random(0)
    steps = 0
    while env.agents:
        live = list(env.agents)
        actions = {a: rng.choice(np.flatnonzero(infos[a]["action_mask"]).tolist()) for a in live}
        obs, rew, term, trunc, infos = env.step(actions)
        steps += 1
        assert set(rew) == set(term) == set(trunc) == set(infos) == set(live)
        for a in live:
            assert isinstance(rew[a], np.ndarray) and rew[a].shape == (len(OBJECTIVES),)
            assert rew[a].dtype == np.float32 and np.all(np.isfinite(rew[a]))
            assert env.reward_space(a).contains(rew[a])
            assert isinstance(term[a], bool) and isinstance(trunc[a], bool)
            assert env.observation_space(a).contains(obs[a])
            assert math.isfinite(infos[a]["scalar_reward"])
    assert steps > 1 and (all(term.values()) or all(trunc.values()))


def test_mo_env_takes_the_scalar_env_arguments():
    env = regret_search_v0.mo_parallel_env(
        "high_accuracy_low_cost", station="ev", ordering="fifo", observation_mode="dict"
    )
    plain = regret_search_v0.parallel_env(
        "high_accuracy_low_cost", station="ev", ordering="fifo", observation_mode="dict"
    )
    assert env.config == plain.config and env.ordering == "fifo"
    mo_obs, _ = env.reset(seed=4)
    obs, _ = plain.reset(seed=4)
    for a in env.possible_agents:
        assert np.array_equal(mo_obs[a]["observation"], obs[a]["observation"])
    with pytest.raises(ValueError, match="ordering"):
        regret_search_v0.mo_parallel_env(ordering="nope")


def test_momaland_api_test_passes():
    """MOMAland's own API test on the AEC form it makes (the ``mo`` extra)."""
    pytest.importorskip("momaland")
    from momaland.test.api_test import api_test
    from momaland.utils.conversions import mo_parallel_to_aec
    from momaland.utils.parallel_wrappers import LinearizeReward

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        api_test(mo_parallel_to_aec(regret_search_v0.mo_parallel_env()), num_cycles=200)
    env = regret_search_v0.mo_parallel_env("low_accuracy_high_cost")
    lin = LinearizeReward(env, dict.fromkeys(env.possible_agents, env.scalar_weights))
    lin.reset(seed=3)
    while lin.agents:
        _, rew, _, _, infos = lin.step({a: lin.action_space(a).sample() for a in lin.agents})
        for a, r in rew.items():
            assert r == pytest.approx(infos[a]["scalar_reward"], abs=1e-4)
