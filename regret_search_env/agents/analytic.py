"""Analytic agents: decision models and simple baselines acting from observations only.

Every robot with a pending detection (observation entry ``pending``) decides; every other
robot returns 0, which the environment ignores. The decision-model agents ask for the human
iff the model's net advantage at the next free line position is positive:

    ``e(p_r, c_H(L + 1), c_w, c_range) > 0``

with ``p_r`` read from the observation, the line length ``L`` recovered exactly from it, and
``c_H``, ``c_w``, ``c_range`` from the environment's public configuration. With a fatigue
model ``c_H(L + 1)`` also depends on the human's fatigue, which the observation holds
exactly (:meth:`~regret_search_env.env.observation.ObservationLayout.human_cost_at`).
"""

from __future__ import annotations

from abc import abstractmethod
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from regret_search_env._validation import check_real
from regret_search_env.agents.base import Agent, stack_observations
from regret_search_env.decision.models import (
    DecisionModel,
    ExpectedValueModel,
    RegretModel,
    check_costs,
)
from regret_search_env.decision.presets import DEFAULT_PRESET
from regret_search_env.env.observation import INDEX, ObservationLayout

_P = INDEX["p_correct"]
_PENDING = INDEX["pending"]


class ObservationAgent(Agent):
    """An agent whose decision is a vectorised function of the observation rows.

    Subclasses write :meth:`decide` on an ``(n, D)`` array; :meth:`act` stacks the
    observations and keeps the decisions of the pending robots. A batch of episodes
    (:class:`~regret_search_env.agents.batch.BatchTeam`) calls :meth:`decide` once on
    every robot of every episode when the agent is :attr:`stateless`.
    """

    #: Whether :meth:`decide` depends on the rows alone (no state between calls): then
    #: one call on the rows of many episodes gives each row the decision it gets alone.
    stateless: ClassVar[bool] = True

    def __init__(self, layout: ObservationLayout, c_wrong: float, c_range: float) -> None:
        self.layout = layout
        self.c_wrong = float(c_wrong)
        self.c_range = float(c_range)

    @classmethod
    def for_env(cls, env: Any, **kwargs: Any) -> ObservationAgent:
        """Build the agent from ``env``'s public configuration (a wrapped env is fine)."""
        base = getattr(env, "unwrapped", env)
        cfg = base.config
        return cls(layout=base.layout, c_wrong=cfg.c_wrong, c_range=cfg.cost_range, **kwargs)

    def act(self, observations: dict[str, NDArray[np.float32]]) -> dict[str, int]:
        """Actions for every agent in ``observations``."""
        if not observations:
            return {}
        names = list(observations)
        obs = stack_observations(observations, names)
        decide = self.decide(obs) & (obs[:, _PENDING] > 0.5)
        return {a: int(d) for a, d in zip(names, decide, strict=True)}

    @abstractmethod
    def decide(self, obs: NDArray[np.float32]) -> NDArray[np.bool_]:
        """Whether each robot (one row of ``obs``) asks for the human, if it is pending."""


class DecisionModelAgent(ObservationAgent):
    """Asks for the human iff its decision model's net advantage is positive."""

    def __init__(
        self, layout: ObservationLayout, c_wrong: float, c_range: float, model: DecisionModel
    ) -> None:
        """Act with ``model``; costs and layout come from the environment's configuration."""
        super().__init__(layout, c_wrong, c_range)
        self.model = model
        # Validated once here (as net_advantage would at every call): p is clipped to [0, 1]
        # and the costs come from the layout, so decide() can call the model's unchecked
        # net_advantage_unchecked on the very arrays net_advantage would pass it (same results).
        _, _, self._cw, self._cr = check_costs(0.5, -1.0, self.c_wrong, self.c_range)

    def decide(self, obs: NDArray[np.float32]) -> NDArray[np.bool_]:  # noqa: D102
        p = np.clip(obs[:, _P].astype(np.float64), 0.0, 1.0)
        costs = self.layout.human_cost_at(obs)  # c_H(L + 1), at the observed fatigue
        e = self.model.net_advantage_unchecked(p, costs, self._cw, self._cr)
        return np.asarray(e > 0.0)


class RegretAgent(DecisionModelAgent):
    """Robots that decide with the regret model (by default the env station's, if regret)."""

    name = "regret"

    @classmethod
    def for_env(  # type: ignore[override]
        cls, env: Any, model: RegretModel | None = None, regret_preset: str | None = None
    ) -> RegretAgent:
        """Use ``model``, else the env's regret station model, else ``regret_preset``."""
        base = getattr(env, "unwrapped", env)
        if model is None:
            station = base.station_model
            if isinstance(station, RegretModel) and regret_preset is None:
                model = station
            else:
                model = RegretModel.preset(regret_preset or DEFAULT_PRESET)
        cfg = base.config
        return cls(base.layout, cfg.c_wrong, cfg.cost_range, model)


class ExpectedValueAgent(DecisionModelAgent):
    """Robots that decide with expected value: H iff ``c_H(L + 1) - (1 - p) c_w > 0``."""

    name = "ev"

    @classmethod
    def for_env(cls, env: Any) -> ExpectedValueAgent:  # type: ignore[override]
        """Build from ``env``'s configuration."""
        base = getattr(env, "unwrapped", env)
        cfg = base.config
        return cls(base.layout, cfg.c_wrong, cfg.cost_range, ExpectedValueModel())


class AlwaysRequestAgent(ObservationAgent):
    """Every pending robot asks for the human."""

    name = "always"

    def decide(self, obs: NDArray[np.float32]) -> NDArray[np.bool_]:  # noqa: D102
        return np.ones(obs.shape[0], dtype=bool)


class NeverRequestAgent(ObservationAgent):
    """No robot ever asks for the human (option R always)."""

    name = "never"

    def decide(self, obs: NDArray[np.float32]) -> NDArray[np.bool_]:  # noqa: D102
        return np.zeros(obs.shape[0], dtype=bool)


class RandomAgent(ObservationAgent):
    """Each pending robot asks for the human with probability ``p_request``.

    Seeded by :meth:`reset` (``seed``) or at construction, so runs are reproducible.
    """

    name = "random"
    stateless: ClassVar[bool] = False  # its random stream moves with every call

    def __init__(
        self,
        layout: ObservationLayout,
        c_wrong: float,
        c_range: float,
        p_request: float = 0.5,
        seed: int | None = None,
    ) -> None:
        """``p_request`` in [0, 1]; ``seed`` for the agent's own random stream."""
        super().__init__(layout, c_wrong, c_range)
        self.p_request = check_real("p_request", p_request, low=0.0, high=1.0)
        self._rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> None:
        """Reseed the agent's random stream."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)

    def decide(self, obs: NDArray[np.float32]) -> NDArray[np.bool_]:  # noqa: D102
        return self._rng.random(obs.shape[0]) < self.p_request
