"""PettingZoo API conformance, determinism, observation bounds and rendering of the env."""

from __future__ import annotations

import inspect
import os
import re
import warnings

import numpy as np
import pytest

# render_test opens a pygame window in "human" mode: use SDL's dummy video driver.
os.environ["SDL_VIDEODRIVER"] = "dummy"
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

with warnings.catch_warnings():
    # pettingzoo.test imports its own classic environments through a deprecated path; the
    # DeprecationWarning it raises at import is PettingZoo's, not ours.
    warnings.simplefilter("ignore", DeprecationWarning)
    from pettingzoo.test import (
        api_test,
        parallel_api_test,
        parallel_seed_test,
        render_test,
        seed_test,
        state_test,
    )

from regret_search_env import regret_search_v0
from regret_search_env.env.observation import FATIGUE_FIELD, OBSERVATION_FIELDS
from regret_search_env.env.regret_search import RegretSearchEnv

SCENARIOS = ("high_accuracy_low_cost", "low_accuracy_high_cost", "path_planning", "fatigue")

# path_planning's DP with h = 50 over 400 cells is the slow part of its steps; h = 10 keeps
# the API checks fast and leaves the scenario otherwise the same (the API does not depend
# on the horizon). The two ten-robot scenarios run unchanged: their episodes are short.
FAST = {
    "high_accuracy_low_cost": {},
    "low_accuracy_high_cost": {},
    "path_planning": {"horizon": 10},
    "fatigue": {},
}
# The API checks step through at most this many cycles (episodes end sooner anyway with
# the random actions PettingZoo samples); the full 1000 default only repeats the same checks.
NUM_CYCLES = 60
#: Why a test that needs pygame is skipped without it.
RENDER_EXTRA = "needs the 'render' extra: pip install 'regret-search-env[render]'"


def _masked_random_actions(env, infos, rng):
    """A random action for robots that decide, the no-op 0 for the others."""
    return {a: int(rng.integers(2)) if infos[a]["action_mask"][1] else 0 for a in env.agents}


# -- PettingZoo's own checks -----------------------------------------------------------------
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_parallel_api(scenario):
    parallel_api_test(regret_search_v0.parallel_env(scenario, **FAST[scenario]), NUM_CYCLES)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_parallel_seed(scenario):
    parallel_seed_test(lambda: regret_search_v0.parallel_env(scenario, **FAST[scenario]))


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_aec_api(scenario):
    api_test(regret_search_v0.env(scenario, **FAST[scenario]), num_cycles=NUM_CYCLES)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_aec_seed(scenario):
    seed_test(lambda: regret_search_v0.env(scenario, **FAST[scenario]), num_cycles=NUM_CYCLES)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_render(scenario, monkeypatch):
    # render_test also opens the "human" window, which needs pygame (an optional extra).
    pytest.importorskip("pygame", reason=RENDER_EXTRA)
    # "human" mode caps the frame rate at render_fps (4: a quarter second asleep per frame);
    # lift the cap so the check does not wait. Nothing render_test checks depends on it.
    monkeypatch.setitem(RegretSearchEnv.metadata, "render_fps", 1000)

    def make(render_mode=None):
        return regret_search_v0.env(scenario, render_mode=render_mode, **FAST[scenario])

    render_test(make)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_state(scenario):
    state_test(
        regret_search_v0.env(scenario, **FAST[scenario]),
        regret_search_v0.parallel_env(scenario, **FAST[scenario]),
        num_cycles=NUM_CYCLES,
    )
    env = regret_search_v0.parallel_env(scenario, **FAST[scenario])
    obs, _ = env.reset(seed=0)
    state = env.state()
    assert state.shape == env.state_space.shape and env.state_space.contains(state)
    assert np.array_equal(state, np.concatenate([obs[a] for a in env.possible_agents]))


# -- metadata --------------------------------------------------------------------------------
def test_metadata():
    for meta in (RegretSearchEnv.metadata, regret_search_v0.metadata):
        assert meta["name"] == "regret_search_v0"
        assert meta["render_modes"] == ["ansi", "rgb_array", "human"]
        assert isinstance(meta["render_fps"], int) and meta["render_fps"] > 0
        assert meta["is_parallelizable"] is True
    env = regret_search_v0.env()
    assert env.metadata["name"] == "regret_search_v0"
    assert regret_search_v0.parallel_env().possible_agents == [f"robot_{i}" for i in range(10)]


# -- determinism -----------------------------------------------------------------------------
def _episode(scenario, seed, **overrides):
    """A whole episode under a fixed, seeded policy: everything observable, step by step."""
    env = regret_search_v0.parallel_env(scenario, **overrides)
    obs, infos = env.reset(seed=seed)
    rng = np.random.default_rng(1234)  # the policy's randomness, fixed
    trace = [(obs, infos)]
    while env.agents:
        out = env.step(_masked_random_actions(env, infos, rng))
        infos = out[4]
        trace.append((out, env.metrics()))
    return env, trace


def _assert_identical(a, b):
    """Bit-identical nested dicts / tuples / lists of arrays and scalars."""
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            _assert_identical(a[k], b[k])
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            _assert_identical(x, y)
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape
        assert a.tobytes() == b.tobytes()
    else:
        assert type(a) is type(b) and a == b


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_same_seed_gives_bit_identical_episode(scenario):
    env1, trace1 = _episode(scenario, 7, **FAST[scenario])
    env2, trace2 = _episode(scenario, 7, **FAST[scenario])
    assert len(trace1) > 2
    _assert_identical(trace1, trace2)
    assert env1.world == env2.world
    assert [e.line for e in env1.history] == [e.line for e in env2.history]
    assert [e.moves for e in env1.history] == [e.moves for e in env2.history]


def test_different_seed_gives_different_world():
    env = regret_search_v0.parallel_env()
    env.reset(seed=0)
    w0 = env.world
    env.reset(seed=1)
    w1 = env.world
    assert not np.array_equal(w0.priors, w1.priors)
    assert not np.array_equal(w0.objects, w1.objects)
    env.reset(seed=0)
    assert env.world == w0  # the seed alone decides the world


def test_unseeded_reset_continues_the_seeded_generator():
    # Gymnasium convention: reset(seed) seeds, later reset() continues; so a run seeded once
    # (as vectorised trainers do) draws a reproducible sequence of different worlds.
    worlds = []
    for _ in range(2):
        env = regret_search_v0.parallel_env()
        env.reset(seed=3)
        first = env.world
        env.reset()
        worlds.append(env.world)
        assert env.world != first
    assert worlds[0] == worlds[1]


# -- observations ----------------------------------------------------------------------------
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_observations_stay_inside_the_box(scenario):
    env = regret_search_v0.parallel_env(scenario, **FAST[scenario])
    rng = np.random.default_rng(5)
    fields = OBSERVATION_FIELDS + ((FATIGUE_FIELD,) if scenario == "fatigue" else ())
    low = np.array([f[1] for f in fields], dtype=np.float32)
    high = np.array([f[2] for f in fields], dtype=np.float32)
    steps = 0
    for seed in range(2):
        obs, infos = env.reset(seed=seed)
        while True:
            for agent, o in obs.items():
                space = env.observation_space(agent)
                assert o.dtype == np.float32 and o.shape == (len(fields),)
                assert space.contains(o), (agent, o)
                assert np.all(o >= low) and np.all(o <= high)
                mask = infos[agent]["action_mask"]
                assert mask.dtype == np.int8 and mask[0] == 1
                assert mask[1] == o[3]  # the mask says exactly "pending"
            if not env.agents:
                break
            obs, _, _, _, infos = env.step(_masked_random_actions(env, infos, rng))
            steps += 1
    assert steps > 20


def test_docstring_table_lists_the_observation_fields_in_order():
    doc = inspect.cleandoc(RegretSearchEnv.__doc__)  # Python 3.13 dedents docstrings itself
    rows = re.findall(r"^(\d+)\s+(\w+)\s+(\S+, \S+)\s", doc, flags=re.MULTILINE)
    fields = (*OBSERVATION_FIELDS, FATIGUE_FIELD)  # the last only with a fatigue model
    assert [int(r[0]) for r in rows] == list(range(len(fields)))
    assert [r[1] for r in rows] == [f[0] for f in fields]
    for (_, name, rng), (_, low, high, _) in zip(rows, fields, strict=True):
        lo, hi = (float(x.strip("[](){}")) for x in rng.split(", "))
        assert (lo, hi) == (low, high), name
    env = regret_search_v0.parallel_env()
    assert env.observation_space("robot_0").shape == (len(OBSERVATION_FIELDS),)
    tired = regret_search_v0.parallel_env("fatigue")
    assert tired.observation_space("robot_0").shape == (len(fields),)
    assert tired.unwrapped.layout.fields == fields


# -- rendering -------------------------------------------------------------------------------
def _run_until_line(env):
    _obs, infos = env.reset(seed=0)
    for _ in range(3):
        _obs, _, _, _, infos = env.step({a: int(infos[a]["action_mask"][1]) for a in env.agents})
        if env.line:
            break
    assert env.line, "the all-H policy should leave robots waiting"


def test_ansi_render_shows_step_and_line():
    env = regret_search_v0.parallel_env(render_mode="ansi", service_rate=1)
    _run_until_line(env)
    text = env.render()
    assert isinstance(text, str)
    assert f"step {env.step_count}/{env.config.max_steps}" in text
    shown = " ".join(f"{i + 1}:r{r}(p={env.pending_p(r):.2f})" for i, r in enumerate(env.line))
    assert f"line: {shown}\n" in text


def test_rgb_render_is_a_non_uniform_uint8_frame():
    env = regret_search_v0.parallel_env(render_mode="rgb_array", service_rate=1)
    _run_until_line(env)
    frame = env.render()
    assert isinstance(frame, np.ndarray)
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[0] > 50 and frame.shape[1] > 50
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10


def test_render_without_mode_returns_none():
    env = regret_search_v0.parallel_env()
    env.reset(seed=0)
    assert env.render() is None
