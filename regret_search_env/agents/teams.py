"""Teams: an agent kind plus the station's model, under one name used everywhere.

==============  ============================  ================
team            robots                        station model
==============  ============================  ================
regret          :class:`RegretAgent`          regret (preset)
ev              :class:`ExpectedValueAgent`   expected value
regret_robots   :class:`RegretAgent`          expected value
regret_station  :class:`ExpectedValueAgent`   regret (preset)
always          :class:`AlwaysRequestAgent`   expected value
never           :class:`NeverRequestAgent`    expected value
random          :class:`RandomAgent`          expected value
ev_cw<F>        :class:`ExpectedValueAgent`   expected value
==============  ============================  ================

The paper compares ``regret`` against ``ev``; the two mixed teams (``regret_robots``,
``regret_station``) give the regret model to one side only, so that the robots' and the
station's shares of an effect can be told apart (the ``factorial`` study); the three simple
baselines bracket them and let the station (risk-neutral) decide whom to serve.
The ``ev_cw<F>`` teams (``F`` in :data:`DECISION_COST_FACTORS`, e.g. ``ev_cw0.5``) are
expected-value robots and station that decide with the wrong-detection cost ``F c_w``
instead of the scenario's ``c_w``
(:class:`~regret_search_env.decision.decision_cost.DecisionCostEVModel`); the environment
still charges ``c_w``. They trace the expected-value trade-off between the human's workload
and the objects found (the ``front`` study). ``learned:PATH`` and ``ppo`` are added by
:mod:`regret_search_env.agents.learned`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from regret_search_env._validation import fail
from regret_search_env.agents.analytic import (
    AlwaysRequestAgent,
    ExpectedValueAgent,
    NeverRequestAgent,
    RandomAgent,
    RegretAgent,
)
from regret_search_env.agents.base import Agent
from regret_search_env.decision.decision_cost import DecisionCostEVModel
from regret_search_env.decision.models import DecisionModel, RegretModel
from regret_search_env.env.config import ScenarioConfig
from regret_search_env.env.regret_search import RegretSearchEnv
from regret_search_env.regret_search_v0 import parallel_env


@dataclass(frozen=True)
class TeamSpec:
    """How to build a team: the station's model and a factory for the robots' agent.

    ``station`` is ``"regret"`` or ``"ev"``, or a function of the scenario's configuration
    that returns the station's model.
    """

    station: str | Callable[[ScenarioConfig], DecisionModel]
    build: Callable[..., Agent]
    description: str


def _regret(env: RegretSearchEnv, **kw: Any) -> Agent:
    model = kw.get("regret_model")
    return RegretAgent.for_env(
        env, model=model, regret_preset=None if model else kw.get("regret_preset")
    )


def _own_cost_robots(env: RegretSearchEnv, **kw: Any) -> Agent:
    """Expected-value robots deciding with the station's model (its own ``c_w``)."""
    base = getattr(env, "unwrapped", env)
    cfg = base.config
    return ExpectedValueAgent(base.layout, cfg.c_wrong, cfg.cost_range, base.station_model)


def _own_cost_team(factor: float) -> TeamSpec:
    """The ``ev_cw<factor>`` team: expected value deciding with ``factor x c_w``."""
    return TeamSpec(
        lambda cfg: DecisionCostEVModel(factor * cfg.c_wrong),
        _own_cost_robots,
        f"expected value deciding with {factor:g} x c_w (charged: c_w)",
    )


#: The factors ``F`` of the ``ev_cw<F>`` teams: decision cost ``F c_w``, charged ``c_w``.
DECISION_COST_FACTORS: tuple[float, ...] = (
    0.1,
    0.2,
    0.3,
    0.4,
    0.5,
    0.6,
    0.7,
    0.85,
    1.2,
    1.5,
    2.0,
    3.0,
    4.0,
    5.0,
    7.0,
    10.0,
)

TEAMS: dict[str, TeamSpec] = {
    "regret": TeamSpec("regret", _regret, "regret robots, regret station (the paper's team)"),
    "ev": TeamSpec("ev", lambda env, **kw: ExpectedValueAgent.for_env(env), "expected value"),
    "regret_robots": TeamSpec("ev", _regret, "regret robots, expected-value station"),
    "regret_station": TeamSpec(
        "regret",
        lambda env, **kw: ExpectedValueAgent.for_env(env),
        "expected-value robots, regret station",
    ),
    "always": TeamSpec("ev", lambda env, **kw: AlwaysRequestAgent.for_env(env), "always ask"),
    "never": TeamSpec("ev", lambda env, **kw: NeverRequestAgent.for_env(env), "never ask"),
    "random": TeamSpec(
        "ev",
        lambda env, **kw: RandomAgent.for_env(env, seed=kw.get("seed")),
        "ask with probability 1/2",
    ),
    **{f"ev_cw{f:g}": _own_cost_team(f) for f in DECISION_COST_FACTORS},
}


def team_names() -> list[str]:
    """Names accepted by :func:`make_team` (``learned:PATH`` and ``ppo`` included)."""
    return [*TEAMS, "ppo", "learned:PATH"]


def make_team(
    team: str,
    scenario: str = "high_accuracy_low_cost",
    *,
    ordering: str = "paper",
    regret_preset: str | None = None,
    regret_model: RegretModel | None = None,
    seed: int | None = None,
    render_mode: str | None = None,
    trusted: bool = False,
    **overrides: Any,
) -> tuple[RegretSearchEnv, Agent]:
    """Build the environment and the agent of a named team.

    Args:
        team: A name of :data:`TEAMS`, ``"ppo"`` (the shipped policy for ``scenario``) or
            ``"learned:PATH"`` (a saved policy).
        scenario: A scenario name; ``overrides`` change any of its fields.
        ordering: The station's ordering method.
        regret_preset: The regret preset of the regret side of a team (the robots of
            ``regret`` and ``regret_robots``, the station of ``regret`` and
            ``regret_station``).
        regret_model: A regret model used instead of a preset (wherever the preset is), e.g. a
            measured person's, ``RegretModel.from_profile(path)``.
        seed: Seed of a stochastic agent (the world's seed goes to ``env.reset``).
        render_mode: Passed to the environment.
        trusted: Let a learned team load a raw SB3/RLlib file, which executes code from it
            (see :meth:`~regret_search_env.agents.learned.LearnedAgent.load`).
        **overrides: Any field of :class:`~regret_search_env.env.config.ScenarioConfig`.
    """
    if team == "ppo" or team.startswith("learned:"):
        from regret_search_env.agents.learned import make_learned_team

        return make_learned_team(
            team,
            scenario,
            ordering=ordering,
            regret_preset=regret_preset,
            render_mode=render_mode,
            trusted=trusted,
            **overrides,
        )
    if team not in TEAMS:
        raise fail("team", team, "one of " + ", ".join(repr(t) for t in team_names()))
    spec = TEAMS[team]
    station: Any = spec.station
    if callable(station):
        station = station(ScenarioConfig.from_scenario(scenario, **overrides))
    elif station == "regret" and regret_model is not None:
        station = regret_model
    env = parallel_env(
        scenario,
        station=station,
        ordering=ordering,
        render_mode=render_mode,
        regret_preset=regret_preset,
        **overrides,
    )
    return env, spec.build(env, regret_preset=regret_preset, regret_model=regret_model, seed=seed)


def run_episode(
    env: RegretSearchEnv, agent: Agent, seed: int | None = None, max_steps: int | None = None
) -> dict[str, float]:
    """Play one episode of ``agent`` in ``env`` from ``reset(seed)``; return its metrics."""
    observations, _ = env.reset(seed=seed)
    agent.reset(seed)
    steps = 0
    while env.agents and (max_steps is None or steps < max_steps):
        observations, *_ = env.step(agent.act(observations))
        steps += 1
    return env.metrics()
