"""The perf benchmarks run and report what they claim (tiny runs; the figures are not tested)."""

from __future__ import annotations

import json

import pytest

from regret_search_env.cli import build_parser, main
from regret_search_env.perf import planner as perf_planner
from regret_search_env.perf import scaling as perf_scaling
from regret_search_env.planning import HAVE_KERNEL

pytestmark = pytest.mark.skipif(not HAVE_KERNEL, reason="numba is not installed")


def test_perf_targets_parse():
    parser = build_parser()
    for target in ("planner", "scaling"):
        args = parser.parse_args(["perf", target, "--json", "--quick"])
        assert args.target == target and args.json and args.quick


def test_perf_planner_quick_json(capsys):
    assert main(["perf", "planner", "--quick", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for r in out["episodes"].values():
        assert r["identical_fresh"] and r["identical_env"]
        assert r["maxplus_ops_per_call"] > r["kernel_env_ops_evaluated_per_call"] > 0
    assert out["random"]["identical"]
    assert out["single_core_peak_ops_per_second"]["compiled_loop"] > 0


def test_perf_scaling_measures_in_process():
    out = perf_scaling.measure(quick=True, isolate=False)
    assert [c["n_robots"] for c in out["configs"]] == [10, 100, 10, 1, 1, 1]
    assert out["configs"][-1]["region"] == [200, 200]
    for c in out["configs"]:
        assert c["steps"] > 0 and c["peak_rss_mib"] > 0
        assert 0 < c["traced_peak_mib"] <= c["estimate_mib"]
        assert abs(sum(c["split"].values()) - 1.0) < 1e-9
    # 200 x 200 cells: full matrices would take 12+ GiB; the env takes < 200 MiB.
    assert out["configs"][-1]["dense_matrices_mib_before"] > 12 * 1024
    assert out["configs"][-1]["traced_peak_mib"] < 200
    assert perf_scaling.fit_exponent([1, 10, 100], [2, 20, 200]) == pytest.approx(1.0)
    assert perf_planner.dense_ops(10, 5) == 9 * 25 and perf_planner.dense_ops(10, 1) == 0


def test_floor_with_agent_acts_on_the_env_observations():
    """The floor is stepped once per env step, after the agent acted on that step's obs."""
    from regret_search_env.agents import make_team
    from regret_search_env.perf.env import NullParallelEnv, floor_with_agent

    env, agent = make_team("regret", "high_accuracy_low_cost")
    seen, stepped = [], []

    class Recording:
        def act(self, obs):
            seen.append(obs)
            return agent.act(obs)

    class CountingNull(NullParallelEnv):
        def step(self, actions):
            stepped.append(actions)
            return super().step(actions)

    names = env.possible_agents
    null = CountingNull(names, env.observation_space(names[0]), env.action_space(names[0]))
    seconds = floor_with_agent(env, Recording(), null, range(2), 15)
    assert seconds > 0
    n = len(stepped)
    assert 2 <= n <= 30 and len(seen) == 2 * n
    assert all(a is b for a, b in zip(seen[:n], seen[n:], strict=True))  # the env's obs, again
    assert stepped[0] == agent.act(seen[0])


def test_perf_env_json_reports_both_floors(capsys):
    assert main(["perf", "env", "--quick", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for res in out.values():
        for team in res["teams"].values():
            assert team["floor_step_seconds_with_agent"] > 0
            want = team["step_seconds"] / team["floor_step_seconds_with_agent"]
            assert team["floor_ratio_with_agent"] == pytest.approx(want)
        mean = sum(t["floor_ratio_with_agent"] for t in res["teams"].values()) / len(res["teams"])
        assert res["floor_ratio_with_agent"] == pytest.approx(mean)
