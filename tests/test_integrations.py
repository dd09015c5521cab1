"""The environment with the RL libraries researchers use (docs/integrations/).

* PettingZoo's whole test battery (api, parallel_api, seed, parallel_seed, max_cycles,
  render, state, performance_benchmark) in both observation modes: ``"box"`` (the
  default, for SB3 / SuperSuit / RLlib) and ``"dict"`` (PettingZoo Classic's
  ``{"observation", "action_mask"}``, for the clients that read masks there);
* ``max_cycles``, PettingZoo's name for ``max_steps``, on ``env``, ``raw_env`` and
  ``parallel_env``;
* the action masks: int8, fresh and writable after every ``reset()`` and ``step()``,
  equal in the infos and the observation, and right (``[1, 1]`` exactly when pending);
* TorchRL's ``PettingZooWrapper`` (``check_env_specs``, a rollout through a collector),
  SuperSuit's wrappers, RLlib PPO with two policies: each runs when its client is
  installed (the ``torchrl``, ``rl`` and ``ray`` extras).
"""

from __future__ import annotations

import contextlib
import functools
import importlib
import os
import random
import time
import types
import warnings
from collections.abc import Iterator

import numpy as np
import pytest

os.environ["SDL_VIDEODRIVER"] = "dummy"  # render_test opens the "human" window
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

with warnings.catch_warnings():
    # pettingzoo.test imports its classic environments through a deprecated path (its warning).
    warnings.simplefilter("ignore", DeprecationWarning)
    from pettingzoo.test import (
        api_test,
        max_cycles_test,
        parallel_api_test,
        parallel_seed_test,
        performance_benchmark,
        render_test,
        seed_test,
        state_test,
    )
    from pettingzoo.utils import random_demo
    from pettingzoo.utils.wrappers import BaseWrapper

from regret_search_env import regret_search_v0
from regret_search_env.env.observation import INDEX
from regret_search_env.env.regret_search import RegretSearchEnv, RobotStatus

MODES = ("box", "dict")
SMALL = {"n_robots": 4, "region_shape": (3, 4), "n_objects": 4}
NUM_CYCLES = 60
#: PettingZoo's api_test advises against any observation but a Box or Discrete and warns
#: for dict observations of an env outside its own Classic list: the two advisories are
#: what the dict mode is (PettingZoo Classic gets the first too). Any other warning fails.
DICT_ADVISORIES = (
    "Observation space for each agent probably should be",
    "Observation is not a NumPy array",
)


@contextlib.contextmanager
def advisories(mode: str) -> Iterator[None]:
    """Ignore exactly PettingZoo's two dict-observation advisories in the ``"dict"`` mode."""
    with warnings.catch_warnings():
        if mode == "dict":
            for message in DICT_ADVISORIES:
                warnings.filterwarnings("ignore", message=message, category=UserWarning)
        yield


def mode_module(mode: str) -> types.SimpleNamespace:
    """``regret_search_v0``'s entry points with ``observation_mode=mode`` bound."""
    return types.SimpleNamespace(
        **{
            name: functools.partial(getattr(regret_search_v0, name), observation_mode=mode)
            for name in ("env", "raw_env", "parallel_env")
        }
    )


# -- PettingZoo's battery in both modes ------------------------------------------------------
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("scenario", ["high_accuracy_low_cost", "fatigue"])
def test_pettingzoo_api_tests(mode, scenario):
    mod = mode_module(mode)
    with advisories(mode):
        parallel_api_test(mod.parallel_env(scenario), NUM_CYCLES)
        api_test(mod.env(scenario), num_cycles=NUM_CYCLES)
        parallel_seed_test(lambda: mod.parallel_env(scenario))
        seed_test(lambda: mod.env(scenario), num_cycles=NUM_CYCLES)
        state_test(mod.env(scenario), mod.parallel_env(scenario), num_cycles=NUM_CYCLES)


@pytest.mark.parametrize("mode", MODES)
def test_pettingzoo_max_cycles_test(mode):
    max_cycles_test(mode_module(mode))


@pytest.mark.parametrize("mode", MODES)
def test_pettingzoo_render_test(mode, monkeypatch):
    pytest.importorskip("pygame", reason="needs the 'render' extra")
    monkeypatch.setitem(RegretSearchEnv.metadata, "render_fps", 1000)  # no frame-rate sleep
    mod = mode_module(mode)
    render_test(lambda render_mode=None: mod.env(render_mode=render_mode, **SMALL))


@pytest.mark.slow
@pytest.mark.parametrize("mode", MODES)
def test_pettingzoo_performance_benchmark(mode, monkeypatch, capsys):
    # It steps for 5 s of its clock: run its clock five times faster (1 s of ours).
    start = time.time()
    clock = types.SimpleNamespace(time=lambda: start + 5 * (time.time() - start))
    # (pettingzoo.test's attribute of that name is the function, not its module)
    module = importlib.import_module("pettingzoo.test.performance_benchmark")
    monkeypatch.setattr(module, "time", clock)
    performance_benchmark(mode_module(mode).env(**SMALL))
    out = capsys.readouterr().out
    assert "Finished performance benchmark" in out
    turns = float(out.split(" turns per second")[0].split()[-1])
    assert turns > 0


# -- max_cycles ------------------------------------------------------------------------------
@pytest.mark.parametrize("entry", ["env", "raw_env", "parallel_env"])
def test_max_cycles_is_max_steps(entry):
    env = getattr(regret_search_v0, entry)(max_cycles=7, **SMALL)
    assert env.unwrapped.config.max_steps == 7
    same = getattr(regret_search_v0, entry)(max_cycles=7, max_steps=7, **SMALL)
    assert same.unwrapped.config == env.unwrapped.config


def test_max_cycles_truncates_the_episode_there():
    env = regret_search_v0.parallel_env(max_cycles=3)
    env.reset(seed=0)
    for step in range(1, 4):
        _, _, term, trunc, _ = env.step(dict.fromkeys(env.agents, 0))
        assert all(trunc.values()) == (step == 3) and not any(term.values())
    assert env.agents == [] and env.step_count == 3


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"max_cycles": 4, "max_steps": 5}, r"max_cycles = 4 .*same as max_steps = 5"),
        ({"max_cycles": 0}, r"max_cycles = 0 .*\[1, inf\]"),
        ({"max_cycles": 2.5}, r"max_cycles = 2\.5"),
        ({"max_cycles": 3, "max_steps": "3"}, r"max_steps"),
    ],
)
def test_max_cycles_refuses_bad_values_by_name(overrides, match):
    with pytest.raises(ValueError, match=match):
        regret_search_v0.parallel_env(**overrides)


def test_observation_mode_is_checked_by_name():
    with pytest.raises(ValueError, match=r"observation_mode = 'tuple' .*'box', 'dict'"):
        regret_search_v0.parallel_env(observation_mode="tuple")
    with pytest.raises(ValueError, match=r"observation_mode = None"):
        RegretSearchEnv(observation_mode=None)


# -- the masks ---------------------------------------------------------------------------
def _masked_actions(env, infos, rng):
    return {a: int(rng.integers(2)) if infos[a]["action_mask"][1] else 0 for a in env.agents}


def _check_masks(env, obs, infos):
    """Int8, writable, not shared, right; in the dict mode equal in observation and info."""
    masks = [infos[a]["action_mask"] for a in env.possible_agents]
    if env.observation_mode == "dict":
        for a, mask in zip(env.possible_agents, list(masks), strict=True):
            assert env.observation_space(a).contains(obs[a])
            assert np.array_equal(obs[a]["action_mask"], mask)
            masks.append(obs[a]["action_mask"])
    for i, mask in enumerate(masks):
        assert type(mask) is np.ndarray and mask.dtype == np.int8 and mask.shape == (2,)
        assert mask.flags.writeable
        assert not any(np.shares_memory(mask, other) for other in masks[i + 1 :])
    for r, a in enumerate(env.possible_agents):
        pending = env.robot_status(r) == RobotStatus.PENDING
        assert infos[a]["action_mask"].tolist() == [1, int(pending)]
    return masks


@pytest.mark.parametrize("mode", MODES)
def test_masks_are_fresh_writable_int8_and_right(mode):
    env = regret_search_v0.parallel_env(observation_mode=mode, **SMALL)
    rng = np.random.default_rng(0)
    obs, infos = env.reset(seed=3)
    seen, pending_turns, turns = [], 0, 0
    while True:
        masks = _check_masks(env, obs, infos)
        assert not any(np.shares_memory(m, old) for m in masks for old in seen)
        pending_turns += sum(int(infos[a]["action_mask"][1]) for a in env.possible_agents)
        turns += len(env.possible_agents)
        actions = _masked_actions(env, infos, rng)
        for m in masks:  # a client may write its copies: nothing of the env changes
            m[:] = 0
        seen.extend(masks)
        if not env.agents:
            break
        obs, _, _, _, infos = env.step(actions)
    assert 0 < pending_turns < turns  # both kinds of mask were checked


def test_dict_mode_plays_the_box_mode_episode():
    """Same seed, same actions: the dict observations hold the box ones, bit for bit."""
    box = regret_search_v0.parallel_env(**SMALL)
    dic = regret_search_v0.parallel_env(observation_mode="dict", **SMALL)
    rng = np.random.default_rng(1)
    (obs_b, inf_b), (obs_d, _) = box.reset(seed=5), dic.reset(seed=5)
    while True:
        for a in box.possible_agents:
            assert obs_d[a]["observation"].tobytes() == obs_b[a].tobytes()
            assert box.observation_space(a).contains(obs_b[a])
        assert np.array_equal(box.state(), dic.state())
        if not box.agents:
            break
        actions = _masked_actions(box, inf_b, rng)
        obs_b, rew_b, *_, inf_b = box.step(actions)
        obs_d, rew_d, *_, inf_d = dic.step(actions)
        assert rew_b == rew_d
        assert all(np.array_equal(inf_b[a]["action_mask"], inf_d[a]["action_mask"]) for a in inf_b)
    assert box.metrics() == dic.metrics() and not dic.agents


class _MaskAudit(BaseWrapper):
    """Counts the actions given against the agent's mask (the env's, in its infos)."""

    def __init__(self, env):
        super().__init__(env)
        self.legal = self.illegal = 0

    def step(self, action):
        if action is not None:
            ok = bool(self.infos[self.agent_selection]["action_mask"][action])
            self.legal, self.illegal = self.legal + ok, self.illegal + (not ok)
        super().step(action)


@pytest.mark.parametrize("mode", MODES)
def test_pettingzoo_random_demo_obeys_the_masks_only_in_dict_mode(mode, capsys):
    """PettingZoo's random demo samples from ``observation["action_mask"]``, if there is one.

    (Its ``average_total_reward`` calls ``last(observe=False)`` and so never sees a mask.)
    """
    random.seed(0)
    audit = _MaskAudit(regret_search_v0.env(observation_mode=mode, **SMALL))
    for i, agent in enumerate(audit.possible_agents):  # the demo samples from the spaces
        audit.action_space(agent).seed(i)
    random_demo(audit, render=False, episodes=4)
    assert "Average total reward" in capsys.readouterr().out
    assert audit.legal > 0
    assert (audit.illegal == 0) == (mode == "dict")


# -- TorchRL -------------------------------------------------------------------------------
def _torchrl():
    pytest.importorskip("torchrl", reason="needs the 'torchrl' extra")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # torchrl's own, at import
        from torchrl.collectors import Collector
        from torchrl.envs import PettingZooWrapper
        from torchrl.envs.utils import check_env_specs
    return Collector, PettingZooWrapper, check_env_specs


@pytest.mark.slow
@pytest.mark.parametrize("mode", MODES)
def test_torchrl_pettingzoo_wrapper_specs_and_collector(mode):
    collector_cls, wrapper, check_env_specs = _torchrl()
    import torch
    from tensordict.nn import TensorDictModule

    with warnings.catch_warnings():
        # TorchRL names the PettingZoo version it is tested with (1.24.3; ours is newer).
        warnings.filterwarnings("ignore", message="PettingZoo in TorchRL is tested using")
        env = wrapper(env=regret_search_v0.parallel_env(observation_mode=mode, **SMALL), seed=0)
    assert env.group_map == {"robot": [f"robot_{i}" for i in range(4)]}
    spec = env.observation_spec["robot"]
    assert "action_mask" in spec.keys()  # read from the infos (box) or the observation (dict)
    check_env_specs(env, seed=0)

    def masked_random(mask):
        return torch.distributions.Categorical(probs=mask.float()).sample()

    policy = TensorDictModule(
        masked_random, in_keys=[("robot", "action_mask")], out_keys=[("robot", "action")]
    )
    collector = collector_cls(
        env, policy, frames_per_batch=30, total_frames=60, auto_register_policy_transforms=False
    )
    try:
        batches = list(collector)
    finally:
        collector.shutdown()
    assert len(batches) == 2
    batch = torch.cat(batches)
    mask, action = batch["robot", "action_mask"], batch["robot", "action"]
    obs = batch["robot", "observation"]
    obs = obs["observation"] if mode == "dict" else obs
    assert mask.shape == (60, 4, 2) and action.shape == (60, 4)
    # The masks are the env's: [1, 1] exactly for the pending robots, and obeyed.
    assert torch.equal(mask[..., 1], obs[..., INDEX["pending"]] == 1) and mask[..., 0].all()
    assert mask.gather(-1, action.unsqueeze(-1)).all()
    assert 0 < int(mask[..., 1].sum()) < mask[..., 1].numel()


# -- SuperSuit -----------------------------------------------------------------------------
def _supersuit_vec(ss, seed):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # SB3's vec env module path
        env = regret_search_v0.parallel_env(**SMALL)
        env = ss.clip_reward_v0(env, lower_bound=-1.0, upper_bound=0.0)
        env = ss.frame_stack_v1(env, 2)
        env = ss.dtype_v0(env, np.float32)
        vec = ss.pettingzoo_env_to_vec_env_v1(env)
        vec = ss.concat_vec_envs_v1(vec, 2, num_cpus=0, base_class="stable_baselines3")
    # The concatenated env has no seed() (SB3's vec.seed fails): seed through its reset;
    # copy i draws its worlds from seed + i.
    vec.venv.reset(seed=seed)
    return vec


@pytest.mark.slow
def test_supersuit_wrappers():
    ss = pytest.importorskip("supersuit", reason="needs the 'rl' extra")
    runs = []
    for _ in range(2):
        vec = _supersuit_vec(ss, seed=0)
        assert vec.num_envs == 8 and vec.observation_space.shape == (2 * 16,)
        obs = vec.reset()
        assert obs.shape == (8, 32) and obs.dtype == np.float32
        assert not np.array_equal(obs[:4], obs[4:])  # two copies, two worlds
        trace, rewards = [obs], []
        for _ in range(5):
            obs, rew, _, _ = vec.step(np.ones(8, dtype=np.int64))
            trace.append(obs)
            rewards.append(rew)
            assert all(vec.observation_space.contains(o) for o in obs)
        vec.close()
        rewards = np.concatenate(rewards)
        assert (rewards >= -1.0).all() and (rewards <= 0.0).all() and (rewards < 0).any()
        runs.append((np.stack(trace), rewards))
    (trace_a, rew_a), (trace_b, rew_b) = runs
    assert trace_a.tobytes() == trace_b.tobytes() and rew_a.tobytes() == rew_b.tobytes()
    assert np.array_equal(trace_a[1, :, :16], trace_a[0, :, 16:])  # stacked: previous frame


# -- RLlib, two policies -------------------------------------------------------------------
def _even_odd(agent_id, episode, **kwargs):
    return "even" if int(agent_id.rsplit("_", 1)[1]) % 2 == 0 else "odd"


@pytest.mark.slow
def test_rllib_ppo_with_two_policies():
    pytest.importorskip("ray.rllib", reason="needs the 'ray' extra")
    import ray
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
    from ray.tune.registry import register_env

    register_env(
        "regret_search_two_policies",
        lambda cfg: ParallelPettingZooEnv(regret_search_v0.parallel_env(**SMALL)),
    )
    specs = {"even": RLModuleSpec(), "odd": RLModuleSpec()}
    config = (
        PPOConfig()
        .environment("regret_search_two_policies")
        .multi_agent(policies=set(specs), policy_mapping_fn=_even_odd)
        .rl_module(rl_module_spec=MultiRLModuleSpec(rl_module_specs=specs))
        .env_runners(num_env_runners=0)
        .training(train_batch_size_per_learner=40, minibatch_size=40, num_epochs=1)
        .debugging(seed=0)
    )
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        algo = config.build_algo()
        try:
            result = algo.train()
            weights = {p: algo.get_module(p).get_state() for p in specs}
        finally:
            algo.stop()
    finally:
        ray.shutdown()
    learners = result["learners"]
    assert {"even", "odd"} <= set(learners)
    steps = result["env_runners"]["num_module_steps_sampled"]
    assert steps["even"] == steps["odd"] > 0  # two robots each, every step
    first = next(iter(weights["even"]))
    assert not np.array_equal(np.asarray(weights["even"][first]), np.asarray(weights["odd"][first]))


# -- the analytic and learned agents act in both modes -----------------------------------
@pytest.mark.parametrize("team", ["ev", "regret", "ppo"])
def test_agents_act_alike_in_both_modes(team):
    from regret_search_env.agents import make_team

    (box, agent), (dic, agent_d) = make_team(team), make_team(team, observation_mode="dict")
    assert dic.observation_mode == "dict"
    obs_b, _ = box.reset(seed=4)
    obs_d, _ = dic.reset(seed=4)
    asked = 0
    while box.agents:
        act_b, act_d = agent.act(obs_b), agent_d.act(obs_d)
        assert act_b == act_d
        asked += sum(act_b.values())
        obs_b, *_ = box.step(act_b)
        obs_d, *_ = dic.step(act_d)
    assert asked > 0 and box.metrics() == dic.metrics()
