"""Recorders: run one episode and keep only what a figure needs, as plain JSON-able data.

:func:`record_queue_timeline` keeps the station's ordered line at every step (docs/model.md,
sections 5-6) and :func:`record_path` a snapshot of one robot's planning problem (section
7); ``json.dump`` works on what they return, so a figure can be redrawn from a saved file.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from regret_search_env.agents.teams import make_team
from regret_search_env.figures.common import as_ints, episode_metrics


def record_queue_timeline(
    scenario: str,
    team: str,
    seed: int,
    max_steps: int | None = None,
    **make_team_kwargs: Any,
) -> dict[str, Any]:
    """Run one episode and keep the station's line at every step (docs/model.md sections 5-6).

    The line is recorded *after* the station's ordering (``StepEvents.line``), i.e. what the
    human faces when serving; that is where a newcomer placed ahead of an earlier waiter
    shows, which is the dynamic behaviour :func:`.plot_queue_timeline` draws.

    Args:
        scenario: A scenario name (docs/model.md section 8).
        team: A team name of :func:`~regret_search_env.agents.teams.make_team`.
        seed: The world's seed (``env.reset(seed)``), also the seed of a stochastic agent.
        max_steps: Stop after this many steps (``None``: play the episode to its end,
            i.e. to termination or the scenario's own truncation). Stopping here is the
            same as truncating the episode there: the recorded steps are identical.
        **make_team_kwargs: Forwarded to ``make_team`` (``ordering``, ``regret_preset`` or
            any :class:`~regret_search_env.env.config.ScenarioConfig` field).

    Returns:
        ``{"scenario", "team", "seed", "n_robots", "service_rate", "max_steps", "n_steps",
        "steps", "metrics"}`` where ``steps`` holds one dict per step run, in order:
        ``{"step", "line", "line_p", "requests", "accepted", "services", "rejections",
        "overtaken", "admissions"}`` (robot ids; ``line_p[i]`` is the ``p_r`` of
        ``line[i]``; ``admissions`` are ``[robot, position]`` pairs), and ``metrics`` are
        the episode's metrics when recording stopped. ``n_steps == len(steps)``.
    """
    env, agent = make_team(team, scenario, seed=seed, **make_team_kwargs)
    observations, _ = env.reset(seed=seed)
    agent.reset(seed)
    while env.agents and (max_steps is None or env.step_count < max_steps):
        observations, *_ = env.step(agent.act(observations))
    steps = [
        {
            "step": int(ev.step),
            "line": as_ints(ev.line),
            "line_p": [float(p) for p in ev.line_p],
            "requests": as_ints(ev.requests),
            "accepted": as_ints(ev.accepted),
            "services": as_ints(ev.services),
            "rejections": as_ints(ev.rejections),
            "overtaken": as_ints(ev.overtaken),
            "admissions": [[int(r), int(pos)] for r, pos in ev.admissions],
        }
        for ev in env.history
    ]
    cfg = env.config
    return {
        "scenario": scenario,
        "team": team,
        "seed": int(seed),
        "n_robots": int(cfg.n_robots),
        "service_rate": int(cfg.service_rate),
        "max_steps": int(cfg.max_steps),
        "n_steps": len(steps),
        "steps": steps,
        "metrics": episode_metrics(env),
    }


def record_path(
    scenario: str = "path_planning",
    team: str = "regret",
    seed: int = 0,
    at_step: int | None = None,
    **kw: Any,
) -> dict[str, Any]:
    """Run an episode to ``at_step``; snapshot robot 0's planning problem (docs/model.md §7).

    Args:
        scenario: A scenario name (default ``"path_planning"``: one robot on 20 x 20 cells).
        team: A team name of :func:`~regret_search_env.agents.teams.make_team`.
        seed: The world's seed.
        at_step: Steps to run before the snapshot; ``None`` means a third of the cells of
            robot 0's region (a path long enough to show, with much left to plan). The
            snapshot is taken earlier if the episode ends first.
        **kw: Forwarded to ``make_team`` (any ScenarioConfig field, ``ordering``, ...).

    Returns:
        ``{"scenario", "team", "seed", "robot", "step", "region_shape", "horizon",
        "kappa", "c_wrong", "expected_cost", "finalised", "objects", "visited_path",
        "current", "planned_path", "metrics"}``. Maps are ``H x W`` nested lists
        (``expected_cost`` floats ``(1 - pbar) c_w``, ``finalised`` and ``objects``
        bools); paths are lists of ``[row, col]``: ``visited_path`` from the start cell to
        ``current`` (included), ``planned_path`` the plan from ``current`` (excluded) to
        the horizon's end.
    """
    env, agent = make_team(team, scenario, seed=seed, **kw)
    cfg = env.config
    target = cfg.cells_per_region // 3 if at_step is None else int(at_step)
    observations, _ = env.reset(seed=seed)
    agent.reset(seed)
    while env.agents and env.step_count < target:
        observations, *_ = env.step(agent.act(observations))
    world = env.world
    assert world is not None  # reset() drew it
    return {
        "scenario": scenario,
        "team": team,
        "seed": int(seed),
        "robot": 0,
        "step": int(env.step_count),
        "region_shape": [int(v) for v in cfg.region_shape],
        "horizon": int(cfg.horizon),
        "kappa": float(cfg.kappa),
        "c_wrong": float(cfg.c_wrong),
        "expected_cost": env.expected_cost_map(0).tolist(),
        "finalised": env.finalised_map(0).tolist(),
        "objects": np.asarray(world.objects[0], dtype=bool).tolist(),
        "visited_path": [[int(r), int(c)] for r, c in env.robot_path(0)],
        "current": [int(v) for v in env.robot_cell(0)],
        "planned_path": [[int(r), int(c)] for r, c in env.planned_path(0)],
        "metrics": episode_metrics(env),
    }
