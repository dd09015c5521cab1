"""``regret-search perf env``: how fast does the environment step, against the API floor?

For every scenario and team it measures robot-steps per second (robots x steps / seconds)
over whole episodes, next to a do-nothing PettingZoo ``ParallelEnv`` with the same agents
and spaces measured in the same run (the API floor: what any env with this interface costs),
and reports the ratio of their step times. It also splits one step's time between the
planner, the station and the rest (bookkeeping: actions, rewards, observations, infos).

The env is timed with the team's agent acting between its steps, the floor in a loop of its
own. As a second reading, ``floor_ratio_with_agent`` times the floor under the env's
conditions: the same agent acts, on the observations the env gave, between two floor steps
(what the agent's work does to the caches then costs both sides).

``--json`` prints one object keyed by scenario, each holding ``robot_steps_per_s``,
``floor_ratio``, ``floor_ratio_with_agent`` and the per-team details.
"""

from __future__ import annotations

import time
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from rich.console import Console

from regret_search_env.agents import make_team
from regret_search_env.env.config import SCENARIOS
from regret_search_env.tables import FitTable


class NullParallelEnv(ParallelEnv):
    """A ParallelEnv that does nothing, with given agents and spaces (the API floor)."""

    metadata: ClassVar[dict[str, Any]] = {
        "name": "null_v0",
        "render_modes": [],
        "is_parallelizable": True,
    }

    def __init__(self, agents: list[str], obs_space: spaces.Box, act_space: spaces.Space) -> None:
        """Mirror the agents and spaces of the env being measured."""
        self.possible_agents = list(agents)
        self.agents: list[str] = []
        self._obs_space, self._act_space = obs_space, act_space
        self._zero = np.zeros(obs_space.shape, dtype=obs_space.dtype)
        self._mask = np.array([1, 1], dtype=np.int8)

    def observation_space(self, agent: str) -> spaces.Box:  # noqa: D102
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space:  # noqa: D102
        return self._act_space

    def reset(self, seed: int | None = None, options: dict | None = None):  # noqa: D102
        self.agents = list(self.possible_agents)
        return {a: self._zero.copy() for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions: dict[str, Any]):  # noqa: D102
        obs = {a: self._zero.copy() for a in self.agents}
        rew = {a: 0.0 for a in self.agents}
        term = {a: False for a in self.agents}
        trunc = {a: False for a in self.agents}
        infos = {a: {"action_mask": self._mask} for a in self.agents}
        return obs, rew, term, trunc, infos


def _episode_time(env: Any, agent: Any, seed: int, max_steps: int) -> tuple[float, int, float]:
    """(seconds stepping, steps, seconds acting) of one episode, at most ``max_steps``."""
    obs, _ = env.reset(seed=seed)
    return timed_steps(env, agent, obs, max_steps)


def timed_steps(env: Any, agent: Any, obs: Any, max_steps: int) -> tuple[float, int, float]:
    """Step ``env`` from ``obs`` with ``agent`` until the episode ends or ``max_steps``.

    Returns (seconds in ``env.step``, steps, seconds in ``agent.act``), timed apart.
    """
    steps, stepping, acting = 0, 0.0, 0.0
    while env.agents and steps < max_steps:
        t0 = time.perf_counter()
        actions = agent.act(obs)
        t1 = time.perf_counter()
        obs, *_ = env.step(actions)
        stepping += time.perf_counter() - t1
        acting += t1 - t0
        steps += 1
    return stepping, steps, acting


def floor_step_seconds(env: Any, steps: int = 1000, repeats: int = 5) -> float:
    """Seconds per step of a do-nothing ParallelEnv with ``env``'s agents and spaces.

    The loop is warmed up first and timed ``repeats`` times; the fastest run counts (the
    ``timeit`` convention: slower runs measure interruptions, not the API). Timed cold, the
    first floor of a process read up to a third slower, which flattered the env's ratio.
    """
    agent_names = env.possible_agents
    null = NullParallelEnv(
        agent_names, env.observation_space(agent_names[0]), env.action_space(agent_names[0])
    )
    null.reset()
    actions = {a: 0 for a in agent_names}
    for _ in range(steps):  # warm-up
        null.step(actions)
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            null.step(actions)
        best = min(best, time.perf_counter() - t0)
    return best / steps


def floor_with_agent(
    env: Any, agent: Any, null: NullParallelEnv, seeds: range, max_steps: int
) -> float:
    """Seconds per step of ``null`` with ``agent`` acting between its steps, as for ``env``.

    The agent acts on the observations ``env`` gives in the episodes of ``seeds`` (recorded
    first, untimed), so that it does the same work as when ``env`` is timed.
    """
    recorded: list[Any] = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        steps = 0
        while env.agents and steps < max_steps:
            recorded.append(obs)
            obs, *_ = env.step(agent.act(obs))
            steps += 1
    null.reset()
    total = 0.0
    for obs in recorded:
        actions = agent.act(obs)
        t0 = time.perf_counter()
        null.step(actions)
        total += time.perf_counter() - t0
    return total / max(1, len(recorded))


def measure(
    scenarios: list[str] | None = None,
    teams: tuple[str, ...] = ("regret", "ev"),
    episodes: int = 3,
    max_steps: int = 400,
    quick: bool = False,
) -> dict[str, Any]:
    """Measure every scenario and team; return a JSON-serialisable dict keyed by scenario."""
    if quick:  # one short episode per team (for tests)
        episodes, max_steps = 1, 30
    results: dict[str, Any] = {}
    for scenario in scenarios or list(SCENARIOS):
        per_team: dict[str, Any] = {}
        floor = None
        for team in teams:
            env, agent = make_team(team, scenario)
            floor = floor_step_seconds(env) if floor is None else floor
            # Warm-up: the first steps load (or compile) the numba kernels, once per process.
            t0 = time.perf_counter()
            _episode_time(env, agent, episodes, 20)
            warmup = time.perf_counter() - t0
            total, steps, acting = 0.0, 0, 0.0
            parts = {"planner": 0.0, "station": 0.0, "total": 0.0}
            for seed in range(episodes):
                s, n, a = _episode_time(env, agent, seed, max_steps)
                total, steps, acting = total + s, steps + n, acting + a
                for key in parts:
                    parts[key] += env.timings[key]
            step_s = total / steps
            names = env.possible_agents
            null = NullParallelEnv(
                names, env.observation_space(names[0]), env.action_space(names[0])
            )
            floor_agent = floor_with_agent(env, agent, null, range(episodes), max_steps)
            per_team[team] = {
                "steps": steps,
                "step_seconds": step_s,
                "robot_steps_per_s": env.config.n_robots / step_s,
                "floor_ratio": step_s / floor,
                "floor_step_seconds_with_agent": floor_agent,
                "floor_ratio_with_agent": step_s / floor_agent,
                "agent_seconds_per_step": acting / steps,
                "warmup_seconds": warmup,
                "split": {
                    "planner": parts["planner"] / parts["total"],
                    "station": parts["station"] / parts["total"],
                    "bookkeeping": 1.0 - (parts["planner"] + parts["station"]) / parts["total"],
                },
            }
        assert floor is not None
        n_robots = make_team(teams[0], scenario)[0].config.n_robots
        results[scenario] = {
            "robot_steps_per_s": float(
                np.mean([t["robot_steps_per_s"] for t in per_team.values()])
            ),
            "floor_ratio": float(np.mean([t["floor_ratio"] for t in per_team.values()])),
            "floor_ratio_with_agent": float(
                np.mean([t["floor_ratio_with_agent"] for t in per_team.values()])
            ),
            "floor_step_seconds": floor,
            "floor_robot_steps_per_s": n_robots / floor,
            "teams": per_team,
        }
    return results


def report(results: dict[str, Any], console: Console | None = None) -> None:
    """Print the results as a table."""
    console = console or Console()
    t = FitTable(
        "Environment speed (whole episodes) against the do-nothing ParallelEnv",
        keys=2,
        caption="ratio: step time over the floor's; planner, station, rest: shares of a "
        "step's time (rest: actions, rewards, observations, infos)",
    )
    for col in (
        "scenario",
        "team",
        "robot-steps/s",
        "µs/step",
        "floor µs/step",
        "ratio",
        "planner",
        "station",
        "rest",
    ):
        t.add_column(col)
    for scenario, res in results.items():
        for team, r in res["teams"].items():
            t.add_row(
                scenario,
                team,
                f"{r['robot_steps_per_s']:,.0f}",
                f"{r['step_seconds'] * 1e6:,.0f}",
                f"{res['floor_step_seconds'] * 1e6:,.1f}",
                f"{r['floor_ratio']:,.1f}x",
                f"{r['split']['planner']:.0%}",
                f"{r['split']['station']:.0%}",
                f"{r['split']['bookkeeping']:.0%}",
            )
    console.print(t)
    console.print(
        "Ratio with the floor timed as the env is, the agent acting between its steps: "
        + ", ".join(
            f"{name} {res['floor_ratio_with_agent']:,.1f}x" for name, res in results.items()
        )
    )
