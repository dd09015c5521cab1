"""The batched simulator (regret_search_env.vector) against the environment, step by step.

Every episode of a batch must be bit-identical to the PettingZoo environment on the same
seed and configuration: observations, rewards, ends and metrics at every step, for every
team, ordering, planner, stop rule, accounting option and fatigue. Configurations the
compiled step does not cover run on the reference engine and must say so.
"""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from regret_search_env.agents import make_team, run_episode
from regret_search_env.agents.batch import BatchTeam
from regret_search_env.experiments.batch import play_seeds
from regret_search_env.regret_search_v0 import parallel_env
from regret_search_env.vector import VectorSearch, compiled_support

SEED = 10_000
SMALL = {"n_robots": 4, "region_shape": (5, 6), "n_objects": 12, "horizon": 4}


def lockstep(team: str, scenario: str, n: int, engine: str = "auto", **kw) -> tuple[int, bool]:
    """Step ``n`` episodes in a batch and in ``n`` environments side by side; compare all.

    Returns the steps taken and whether the batch ran compiled.
    """
    ordering = kw.pop("ordering", "paper")
    env, _ = make_team(team, scenario, ordering=ordering, **kw)
    batch = VectorSearch(env, n, engine=engine, autoreset=False)
    seeds = list(range(SEED, SEED + n))
    obs, infos = batch.reset(seed=seeds)
    players = []
    for b, seed in enumerate(seeds):
        e, a = make_team(team, scenario, ordering=ordering, seed=seed, **kw)
        o, info = e.reset(seed=seed)
        a.reset(seed)
        players.append([e, a, o])
        assert np.array_equal(np.stack(list(o.values())), obs[b])
        masks = np.stack([info[x]["action_mask"] for x in e.possible_agents])
        assert np.array_equal(masks, infos["action_mask"][b])
    steps = 0
    while batch.active.any():
        actions = np.zeros((n, batch.n_robots), dtype=np.int64)
        for b, (e, a, o) in enumerate(players):
            if e.agents:
                chosen = a.act(o)
                actions[b] = [chosen[x] for x in e.possible_agents]
        obs, rewards, terminated, truncated, infos = batch.step(actions)
        for b, player in enumerate(players):
            e = player[0]
            if not e.agents:
                assert rewards[b].tolist() == [0.0] * batch.n_robots
                assert not terminated[b] and not truncated[b]
                continue
            o, r, term, trunc, info = e.step(
                {x: int(v) for x, v in zip(e.possible_agents, actions[b], strict=True)}
            )
            player[2] = o
            ended = term["robot_0"] or trunc["robot_0"]
            mine = infos["final_observation"][b] if ended else obs[b]
            assert np.array_equal(np.stack(list(o.values())), mine), (steps, b)
            assert rewards[b].tolist() == list(r.values()), (steps, b)
            assert (terminated[b], truncated[b]) == (term["robot_0"], trunc["robot_0"])
            masks = np.stack([info[x]["action_mask"] for x in e.possible_agents])
            if not ended:
                assert np.array_equal(masks, infos["action_mask"][b])
            assert batch.cells()[b].tolist() == e.search.cell.tolist()
            if ended:
                assert infos["final_metrics"][b] == e.metrics()
                assert infos["final_returns"][b].tolist() == e.returns().tolist()
                assert batch.metrics(b) == e.metrics()
                assert batch.overtakes(b) == sum(len(ev.overtaken) for ev in e.history)
                for robot in range(batch.n_robots):
                    assert batch.path_cells(b, robot) == e.path_cells(robot)
        steps += 1
    assert all(not p[0].agents for p in players)
    return steps, batch.compiled


COMPILED_CASES = [
    ("regret", "high_accuracy_low_cost", {}),
    ("ev", "high_accuracy_low_cost", {}),
    ("regret_robots", "high_accuracy_low_cost", {}),
    ("regret_station", "high_accuracy_low_cost", {}),
    ("always", "high_accuracy_low_cost", {}),
    ("never", "high_accuracy_low_cost", {}),
    ("random", "high_accuracy_low_cost", {}),
    ("ev_cw0.5", "high_accuracy_low_cost", {}),
    ("regret", "low_accuracy_high_cost", {}),
    ("always", "low_accuracy_high_cost", {"ordering": "fifo"}),
    ("regret", "low_accuracy_high_cost", {"stop_rule": "all_cells", **SMALL}),
    ("regret", "path_planning", {}),
    ("random", "fatigue", {}),
    ("regret", "fatigue", {"stop_rule": "all_cells", **SMALL}),
    ("always", "high_accuracy_low_cost", {"planner": "greedy", **SMALL}),
    ("regret", "high_accuracy_low_cost", {"reward": "incurred", "human_cost_at": "admission"}),
    ("random", "low_accuracy_high_cost", {"exchange": "same_step", **SMALL}),
    ("regret", "high_accuracy_low_cost", {"decision_p": "prior_predictive", **SMALL}),
    ("always", "high_accuracy_low_cost", {"service_rate": 1, "max_steps": 40, **SMALL}),
]


@pytest.mark.parametrize(("team", "scenario", "kw"), COMPILED_CASES)
def test_compiled_batch_is_the_environment_step_by_step(team, scenario, kw):
    """12 episodes per case (228 in all), every step compared with its environment."""
    steps, compiled = lockstep(team, scenario, 12, **dict(kw))
    assert compiled
    assert steps > 10


REFERENCE_CASES = [
    ("regret", "high_accuracy_low_cost", {"ordering": "optimal", **SMALL}),
    ("ev", "high_accuracy_low_cost", {"ordering": "sorted", **SMALL}),
    ("always", "path_planning", {"planner": "lawnmower", "region_shape": (6, 6), "n_objects": 9}),
    ("regret", "high_accuracy_low_cost", {"revisits": False, **SMALL}),
]


@pytest.mark.parametrize(("team", "scenario", "kw"), REFERENCE_CASES)
def test_reference_engine_covers_the_rest(team, scenario, kw):
    """Orderings and planners without a compiled twin run on the environment's own step."""
    env, _ = make_team(team, scenario, ordering=kw.get("ordering", "paper"),
                       **{k: v for k, v in kw.items() if k != "ordering"})  # fmt: skip
    assert compiled_support(env)
    with pytest.raises(ValueError, match="engine"):
        VectorSearch(env, 2, engine="compiled")
    _, compiled = lockstep(team, scenario, 4, **dict(kw))
    assert not compiled


def test_reference_engine_on_request_matches_compiled():
    """engine='reference' gives what the compiled step gives."""
    _, compiled = lockstep("regret", "high_accuracy_low_cost", 3, engine="reference", **SMALL)
    assert not compiled


def test_play_seeds_reuses_slots_and_matches_run_episode():
    """Three slots play ten seeds; each episode's metrics are run_episode's."""
    env, agent = make_team("random", "low_accuracy_high_cost", **SMALL)
    batch = VectorSearch(env, 3, autoreset=False)
    team = BatchTeam(agent, 3, env.possible_agents)
    seeds = list(range(SEED, SEED + 10))
    got = {seed: metrics for seed, metrics, _ in play_seeds(batch, team, seeds)}
    assert sorted(got) == seeds
    for seed in seeds:
        e, a = make_team("random", "low_accuracy_high_cost", seed=seed, **SMALL)
        want = run_episode(e, a, seed=seed)
        want["overtakes"] = float(sum(len(ev.overtaken) for ev in e.history))
        assert got[seed] == want


def test_autoreset_continues_each_episode_generator():
    """An ended episode restarts in the same step, as env.reset() continues the generator."""
    env, agent = make_team("never", "high_accuracy_low_cost", **SMALL)
    batch = VectorSearch(env, 2)
    team = BatchTeam(agent, 2, env.possible_agents)
    obs, _ = batch.reset(seed=[SEED, SEED + 1])
    ended = None
    while ended is None:
        obs, _, term, trunc, infos = batch.step(team.act(obs, batch.active))
        if (term | trunc).any():
            ended = int(np.flatnonzero(term | trunc)[0])
    e, a = make_team("never", "high_accuracy_low_cost", **SMALL)
    run_episode(e, a, seed=SEED + ended)
    assert infos["final_metrics"][ended] == e.metrics()
    o, _ = e.reset()  # the generator continues
    assert np.array_equal(np.stack(list(o.values())), obs[ended])
    assert batch.metrics(ended)["duration_steps"] == 0.0
    assert batch.active.all()


def test_same_seeds_same_batch_bit_for_bit():
    """Two batches from the same seeds give the same observations and rewards throughout."""
    runs = []
    for _ in range(2):
        env, agent = make_team("regret", "fatigue", **SMALL)
        batch = VectorSearch(env, 5)
        team = BatchTeam(agent, 5, env.possible_agents)
        obs, _ = batch.reset(seed=SEED)
        trace = [obs]
        for _ in range(60):
            obs, rewards, *_ = batch.step(team.act(obs, batch.active))
            trace += [obs, rewards]
        runs.append(trace)
    for x, y in zip(*runs, strict=True):
        assert np.array_equal(x, y)


def test_bad_input_is_refused_by_name():
    """Sizes, engines, seeds and actions outside their range are refused in one message."""
    env = parallel_env("high_accuracy_low_cost", **SMALL)
    with pytest.raises(ValueError, match="n_envs"):
        VectorSearch(env, 0)
    with pytest.raises(ValueError, match="engine"):
        VectorSearch(env, 2, engine="gpu")
    with pytest.raises(ValueError, match="env"):
        VectorSearch("high_accuracy_low_cost", 2)  # type: ignore[arg-type]
    batch = VectorSearch(env, 2)
    with pytest.raises(gymnasium.error.ResetNeeded):
        batch.step(np.zeros((2, 4), dtype=np.int64))
    with pytest.raises(ValueError, match="seed"):
        batch.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="seed"):
        batch.reset(seed=[-1, 2])
    batch.reset(seed=SEED)
    with pytest.raises(ValueError, match="actions"):
        batch.step(np.zeros((2, 3), dtype=np.int64))
    with pytest.raises(ValueError, match="actions"):
        batch.step(np.full((2, 4), 2))
    with pytest.raises(ValueError, match="actions"):
        batch.step(np.zeros((2, 4)))  # floats
    with pytest.raises(ValueError, match="episode"):
        batch.metrics(2)
    with pytest.raises(ValueError, match="episode 1 twice"):
        batch.reset_episodes([1, 1], [3, 4])


def test_paused_episodes_are_not_stepped():
    """A paused episode keeps its state; its actions are ignored."""
    env = parallel_env("high_accuracy_low_cost", **SMALL)
    batch = VectorSearch(env, 2)
    batch.reset(seed=SEED)
    batch.pause([1])
    before = batch.metrics(1)
    for _ in range(5):
        _obs, rewards, *_ = batch.step(np.ones((2, 4), dtype=np.int64))
        assert not rewards[1].any()
    assert batch.metrics(1) == before
    assert batch.metrics(0)["duration_steps"] == 5.0


def test_memory_per_episode_is_stated():
    """The batch reports its bytes; about 200 KiB an episode in high_accuracy_low_cost."""
    env = parallel_env("high_accuracy_low_cost")
    batch = VectorSearch(env, 16)
    per_episode = batch.memory_bytes() / 16
    assert 100 * 2**10 < per_episode < 300 * 2**10


def test_gymnasium_vector_env_over_robots():
    """RobotVectorEnv: B x R slots, same-step autoreset; slot returns are the env's rewards."""
    from regret_search_env.vector.gym import RobotVectorEnv

    env, _ = make_team("always", "high_accuracy_low_cost", **SMALL)
    venv = RobotVectorEnv(env, 3)
    assert venv.num_envs == 12 and venv.metadata["autoreset_mode"].value == "SameStep"
    obs, infos = venv.reset(seed=SEED)
    assert obs.shape == (12, env.layout.size) and obs in venv.observation_space
    assert infos["action_mask"].shape == (12, 2)
    returns = np.zeros(12)
    while True:
        obs, rewards, terminated, truncated, infos = venv.step(np.ones(12, dtype=np.int64))
        returns += rewards
        ended = terminated | truncated
        if ended.any():
            break
    assert obs in venv.observation_space
    episodes = np.flatnonzero(ended.reshape(3, 4).all(axis=1))
    assert ended.reshape(3, 4).any(axis=1).tolist() == ended.reshape(3, 4).all(axis=1).tolist()
    assert np.array_equal(infos["_final_obs"], ended)
    for b in episodes.tolist():
        e, a = make_team("always", "high_accuracy_low_cost", **SMALL)
        run_episode(e, a, seed=SEED + b)
        assert returns.reshape(3, 4)[b].tolist() == e.returns().tolist()
        assert np.array_equal(
            infos["final_obs"].reshape(3, 4, -1)[b], infos["final_obs"][4 * b : 4 * b + 4]
        )


def test_counts_are_the_reward_vector_sums():
    """found and services per robot equal the multi-objective env's summed vectors."""
    from regret_search_env.env.multi_objective import OBJECTIVE_INDEX
    from regret_search_env.regret_search_v0 import mo_parallel_env

    for engine in ("auto", "reference"):
        env, agent = make_team("random", "low_accuracy_high_cost", **SMALL)
        batch = VectorSearch(env, 1, engine=engine, autoreset=False)
        team = BatchTeam(agent, 1, env.possible_agents)
        batch.reset(seed=[SEED])
        team.reset([0], [SEED])
        mo = mo_parallel_env("low_accuracy_high_cost", station="ev", **SMALL)
        mo.reset(seed=SEED)
        sums = np.zeros((4, 2))
        while batch.active.any():
            actions = team.act(batch.obs, batch.active)
            *_, infos = batch.step(actions)
            _, vec, *_ = mo.step(
                {a: int(x) for a, x in zip(mo.possible_agents, actions[0], strict=True)}
            )
            for r, a in enumerate(mo.possible_agents):
                sums[r] += vec[a][[OBJECTIVE_INDEX["found"], OBJECTIVE_INDEX["services"]]]
        found, served = infos["final_counts"][0]
        assert found.tolist() == sums[:, 0].tolist() and served.tolist() == (-sums[:, 1]).tolist()


def test_compiled_row_sum_is_numpy_sum():
    """The batch's team-cost sum is core.metrics.numpy_sum's and numpy's, bit for bit."""
    from regret_search_env.core.metrics import numpy_sum
    from regret_search_env.vector.kernels import numpy_sum_row

    rng = np.random.default_rng(3)
    for _ in range(2000):
        n = int(rng.integers(0, 129))
        values = rng.standard_normal(n) * 10.0 ** rng.integers(-8, 14, n)  # cancellations
        padded = np.concatenate([values, rng.standard_normal(3)])  # only values[:n] is read
        want = float(values.sum()) if n else 0.0
        assert numpy_sum_row(padded, n) == want == numpy_sum(values.tolist())
    assert str(numpy_sum_row(np.array([-0.0]), 1)) == str(numpy_sum([-0.0])) == "0.0"


def test_a_batch_too_large_for_memory_is_refused_before_allocating():
    """n_envs beyond the memory limit: one message naming n_envs, its cap and the bytes."""
    from regret_search_env.vector.state import batch_memory_limit, episode_bytes

    env = parallel_env("high_accuracy_low_cost")
    per_episode = episode_bytes(env.config)
    batch = VectorSearch(env, 16)
    assert abs(batch.memory_bytes() / 16 - per_episode) < 0.01 * per_episode
    too_many = batch_memory_limit() // per_episode + 1
    with pytest.raises(ValueError, match=rf"n_envs = {too_many} .*at most .* episodes: each holds"):
        VectorSearch(env, too_many)
