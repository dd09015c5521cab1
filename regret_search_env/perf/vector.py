"""``regret-search perf vector``: the batched simulator against the environment, side by side.

In ``high_accuracy_low_cost`` with the DP planner and the regret team deciding, for
``B`` in 1, 64, 256 and 1,024 episodes at once, on one core, it measures in one run:

* the environment (:class:`~regret_search_env.env.regret_search.RegretSearchEnv`) stepped
  by the team's agent over whole episodes, and the do-nothing PettingZoo ``ParallelEnv``
  with the same agents and spaces (the API floor, :mod:`regret_search_env.perf.env`);
* the batch (:class:`~regret_search_env.vector.VectorSearch`) in its steady state: every
  slot restarts when its episode ends (``autoreset``), the team acting on the whole batch
  (:class:`~regret_search_env.agents.batch.BatchTeam`) between steps;
* ``identical``: the batch plays the environment's seeds
  (:func:`~regret_search_env.experiments.batch.play_seeds`) and every episode's metrics
  must equal the environment's.

``robot_steps_per_s`` counts robots x steps of the episodes running, agent included (the
environment's figure too); ``step_robot_steps_per_s`` counts the simulator's step alone.
``speedup_vs_parallel_env`` is the ratio of the first to the environment's. The batch's
time is split between its phases
(``VectorSearch.timings``) and the DP kernel's work counters
give the max-plus operations per robot-step and the time each takes, the compute the
planner needs (as ``perf planner`` counts it). ``--json`` prints one object.
"""

from __future__ import annotations

import time
from typing import Any

from rich.console import Console

from regret_search_env.agents import make_team, run_episode
from regret_search_env.agents.batch import BatchTeam
from regret_search_env.experiments.batch import play_seeds
from regret_search_env.experiments.seeds import EVALUATION_SEEDS
from regret_search_env.perf.env import floor_step_seconds
from regret_search_env.planning import COUNTER_NAMES
from regret_search_env.tables import FitTable
from regret_search_env.vector import VectorSearch

__all__ = ["measure", "report"]

SCENARIO = "high_accuracy_low_cost"
TEAM = "regret"


def _environment(episodes: int) -> tuple[dict[str, Any], dict[int, dict[str, float]]]:
    """The environment's speed over ``episodes`` whole episodes, and their metrics by seed."""
    env, agent = make_team(TEAM, SCENARIO)
    run_episode(env, agent, seed=0, max_steps=20)  # compiles the kernels
    metrics: dict[int, dict[str, float]] = {}
    robot_steps, start = 0, time.perf_counter()
    for seed in range(EVALUATION_SEEDS.start, EVALUATION_SEEDS.start + episodes):
        metrics[seed] = run_episode(env, agent, seed=seed)
        robot_steps += int(metrics[seed]["duration_steps"]) * env.config.n_robots
    seconds = time.perf_counter() - start
    return {
        "episodes": episodes,
        "seconds": seconds,
        "robot_steps_per_s": robot_steps / seconds,
        "episodes_per_s": episodes / seconds,
        "floor_robot_steps_per_s": env.config.n_robots / floor_step_seconds(env),
    }, metrics


def _steady(n_envs: int, seconds: float) -> dict[str, Any]:
    """The batch of ``n_envs`` episodes stepped for about ``seconds``, every slot restarting."""
    env, agent = make_team(TEAM, SCENARIO)
    batch = VectorSearch(env, n_envs)
    team = BatchTeam(agent, n_envs, env.possible_agents)
    obs, _ = batch.reset(seed=EVALUATION_SEEDS.start)
    for _ in range(3):  # compiles the kernels
        obs, *_ = batch.step(team.act(obs, batch.active))
    batch.timings = dict.fromkeys(batch.timings, 0.0)
    batch.memo.counters[:] = 0
    steps = episodes = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds or steps < 5:
        obs, _, terminated, truncated, _ = batch.step(team.act(obs, batch.active))
        episodes += int((terminated | truncated).sum())
        steps += 1
    wall = time.perf_counter() - start
    robot_steps = steps * n_envs * batch.n_robots
    timings = batch.timings
    work = dict(zip(COUNTER_NAMES, batch.memo.counters.tolist(), strict=True))
    return {
        "steps": steps,
        "seconds": wall,
        "robot_steps_per_s": robot_steps / wall,
        "step_robot_steps_per_s": robot_steps / timings["total"],
        "episodes_per_s": episodes / wall,
        "split": {name: timings[name] / wall for name in ("station", "planner", "move", "reset")}
        | {"agent": 1.0 - timings["total"] / wall},
        "dp_ops_per_robot_step": work["ops"] / robot_steps,
        "dp_rows_per_robot_step": work["rows"] / robot_steps,
        "dp_dense_ops_per_robot_step": work["dense_ops"] / robot_steps,
        "dp_ns_per_op": 1e9 * timings["planner"] / max(work["ops"], 1),
        "memory_bytes_per_episode": batch.memory_bytes() / n_envs,
    }


def _identical(n_envs: int, want: dict[int, dict[str, float]]) -> bool:
    """Whether the batch plays the environment's seeds to the environment's metrics."""
    env, agent = make_team(TEAM, SCENARIO)
    batch = VectorSearch(env, n_envs, autoreset=False)
    team = BatchTeam(agent, n_envs, env.possible_agents)
    for seed, metrics, _ in play_seeds(batch, team, sorted(want)):
        metrics.pop("overtakes")
        if metrics != want[seed]:
            return False
    return True


def measure(quick: bool = False) -> dict[str, Any]:
    """Measure every batch size; return a JSON-serialisable dict."""
    sizes = (1, 8) if quick else (1, 64, 256, 1024)
    env_episodes = 4 if quick else 40
    seconds = 0.5 if quick else 8.0
    environment, metrics = _environment(env_episodes)
    out: dict[str, Any] = {"scenario": SCENARIO, "team": TEAM, "environment": environment}
    for n in sizes:
        res = _steady(n, seconds)
        res["speedup_vs_parallel_env"] = res["robot_steps_per_s"] / environment["robot_steps_per_s"]
        res["floor_ratio"] = res["robot_steps_per_s"] / environment["floor_robot_steps_per_s"]
        res["identical"] = _identical(min(n, env_episodes), metrics)
        out[str(n)] = res
    env, _ = make_team(TEAM, SCENARIO)
    out["memory_bytes_10000"] = VectorSearch(env, 10_000).memory_bytes()
    return out


def report(results: dict[str, Any], console: Console | None = None) -> None:
    """Print the results as a table."""
    console = console or Console()
    environment = results["environment"]
    t = FitTable(
        f"Batched simulator, {results['scenario']}, team {results['team']} (one core)",
        keys=1,
        caption="robot-steps/s with the agent acting; step only: the simulator's step alone; "
        f"environment: {environment['robot_steps_per_s']:,.0f} robot-steps/s, do-nothing "
        f"ParallelEnv floor: {environment['floor_robot_steps_per_s']:,.0f}",
    )
    for col in ("B", "robot-steps/s", "step only", "episodes/s", "x env", "x floor",
                "planner", "station", "move", "reset", "agent", "ns/DP op", "KiB/episode",
                "identical"):  # fmt: skip
        t.add_column(col)
    for key, r in results.items():
        if not key.isdigit():
            continue
        split = r["split"]
        t.add_row(
            key,
            f"{r['robot_steps_per_s']:,.0f}",
            f"{r['step_robot_steps_per_s']:,.0f}",
            f"{r['episodes_per_s']:,.0f}",
            f"{r['speedup_vs_parallel_env']:.1f}x",
            f"{r['floor_ratio']:.2f}x",
            *(f"{split[k]:.0%}" for k in ("planner", "station", "move", "reset", "agent")),
            f"{r['dp_ns_per_op']:.1f}",
            f"{r['memory_bytes_per_episode'] / 2**10:,.0f}",
            "yes" if r["identical"] else "NO",
        )
    console.print(t)
    console.print(
        f"B = 10,000 episodes hold {results['memory_bytes_10000'] / 2**30:.2f} GiB; "
        "DP work per robot-step: "
        + ", ".join(
            f"B={k}: {r['dp_ops_per_robot_step']:.1f} max-plus ops "
            f"({r['dp_dense_ops_per_robot_step']:,.0f} for the dense DP)"
            for k, r in results.items()
            if k.isdigit()
        )
    )
