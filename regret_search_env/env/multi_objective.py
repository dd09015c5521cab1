"""The environment with a reward vector per robot: Farama's multi-objective PettingZoo API.

:class:`MORegretSearchEnv` is the :class:`~regret_search_env.env.regret_search.RegretSearchEnv`
(same mechanics, observations, actions and inspection methods) whose ``step`` rewards each
robot with a ``float32`` vector instead of one cost, and which declares the vector's
``Box`` through ``reward_space(agent)``: the API of MOMAland (``MOParallelEnv``), so that
MOMAland's wrappers (``LinearizeReward``, ``NormalizeReward``), its ``mo_parallel_to_aec``
and its multi-objective learners take it as it is. Build it with
:func:`regret_search_env.regret_search_v0.mo_parallel_env`.

The vector is read from the step's events (``history[-1]``, a
:class:`~regret_search_env.core.events.StepEvents`), the prices of the line's positions in
force during the step (``human_costs`` before it) and the core's end-of-episode charges;
the mechanics are not repeated. Every entry is a reward (higher is better, MOMAland's
convention), one robot's share of the step (docs/model.md sections 3 and 6):

====  ============  ==================================================================
idx   name          entry
====  ============  ==================================================================
0     found         +1 for each of its cells declared "present" this step that holds
                    an object (by its own choice or by the human's check)
1     services      -1 for each service of the human it received this step
2     human_cost    the ``c_H(n)`` it paid this step (charged at admission or at
                    service, ``config.human_cost_at``)
3     travel_cost   ``kappa * dist`` of its move this step
4     wrong         -1 for each wrong detection of its region made final this step
                    (a false alarm or a miss; its choice, a rejection or a wrong check)
5     wrong_cost    ``c_w`` for each of those
6     unfound       on the episode's last step only: -1 per object in a non-finalised
                    cell of its region
7     unfound_cost  on the last step only: ``c_w`` per such object, the end-of-episode
                    charge
====  ============  ==================================================================

The scalar reward of the environment is ``vector @ scalar_weights``: 1 on the four cost
entries (``human_cost``, ``travel_cost``, ``wrong_cost``, ``unfound_cost``), 0 on the
counts; with ``config.reward = "incurred"`` also 0 on ``unfound_cost`` (those rewards carry
no end charge). It holds on every step to ``float32`` precision of the vector, and each
step's scalar rewards are in the infos (``infos[agent]["scalar_reward"]``). Summed over an
episode ``found`` gives ``metrics()["objects_found_pct"] * K / 100`` and ``-services``
gives ``metrics()["human_services"]``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from regret_search_env.env.regret_search import RegretSearchEnv

#: The names of the reward vector's entries, in their order (the module docstring's table).
OBJECTIVES: tuple[str, ...] = (
    "found",
    "services",
    "human_cost",
    "travel_cost",
    "wrong",
    "wrong_cost",
    "unfound",
    "unfound_cost",
)
#: Index of each entry of the reward vector by name.
OBJECTIVE_INDEX: dict[str, int] = {name: i for i, name in enumerate(OBJECTIVES)}
#: The entries that are costs the scalar reward adds up (``unfound_cost`` only with
#: ``config.reward = "mission"``).
COST_OBJECTIVES: tuple[str, ...] = ("human_cost", "travel_cost", "wrong_cost", "unfound_cost")

_FOUND, _SERVICES, _HUMAN, _TRAVEL, _WRONG, _WRONG_COST, _UNFOUND, _UNFOUND_COST = range(
    len(OBJECTIVES)
)


class MORegretSearchEnv(RegretSearchEnv):
    """:class:`RegretSearchEnv` with a reward vector per robot (MOMAland's ``MOParallelEnv``).

    Same arguments as :class:`RegretSearchEnv`. ``step`` returns each live robot's reward
    as an ``np.ndarray`` of ``float32`` with one entry per name of :data:`OBJECTIVES` (see
    the module docstring); ``reward_space(agent)`` is its ``Box``, the same object for every
    call. ``scalar_weights`` turns a vector into the scalar reward of the environment.
    """

    metadata: ClassVar[dict[str, Any]] = {
        **RegretSearchEnv.metadata,
        "name": "regret_search_mo_v0",
    }

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Build the environment; the arguments are those of :class:`RegretSearchEnv`."""
        super().__init__(*args, **kwargs)
        cfg = self.config
        cells = int(np.prod(cfg.region_shape))
        c_w = float(cfg.c_wrong)
        travel = float(cfg.kappa) * float(np.max(self.distances().table))
        low = np.zeros(len(OBJECTIVES), dtype=np.float32)
        high = np.zeros(len(OBJECTIVES), dtype=np.float32)
        high[_FOUND] = 1.0
        low[_SERVICES] = -1.0
        low[_HUMAN] = -self.layout.c_scale  # c_H(R) of the costliest schedule reachable
        low[_TRAVEL] = min(travel, 0.0)
        low[_WRONG] = -1.0
        low[_WRONG_COST] = c_w
        low[_UNFOUND] = -cells
        low[_UNFOUND_COST] = c_w * cells
        box = spaces.Box(low, high, dtype=np.float32)
        #: The reward vector's ``Box`` by agent (MOMAland's attribute; one shared object).
        self.reward_spaces: dict[str, spaces.Box] = {a: box for a in self.possible_agents}
        weights = np.zeros(len(OBJECTIVES))
        for name in COST_OBJECTIVES:
            weights[OBJECTIVE_INDEX[name]] = 1.0
        if cfg.reward != "mission":
            weights[_UNFOUND_COST] = 0.0
        weights.setflags(write=False)
        #: ``vector @ scalar_weights`` is the environment's scalar reward (read-only).
        self.scalar_weights: NDArray[np.float64] = weights
        self._admitted: dict[int, float] = {}

    def reward_space(self, agent: str) -> spaces.Box:
        """The ``Box`` of ``agent``'s reward vector (bounds per entry of :data:`OBJECTIVES`)."""
        return self.reward_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
        """Start an episode, as :meth:`RegretSearchEnv.reset`."""
        out = super().reset(seed=seed, options=options)
        self._admitted = {}
        return out

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[
        dict[str, Any],
        dict[str, NDArray[np.float32]],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """Advance one step as :meth:`RegretSearchEnv.step`; the rewards are vectors.

        The scalar rewards of the step are in ``infos[agent]["scalar_reward"]``.
        """
        prices = list(self.search.human_costs) if self.search is not None and self.agents else None
        obs, rewards, term, trunc, infos = super().step(actions)
        assert prices is not None  # the step ran, so an episode was live
        vectors = self.step_vectors(self.history[-1], prices)
        agents = self.possible_agents
        out = {a: vectors[i] for i, a in enumerate(agents)}
        for a in agents:
            infos[a]["scalar_reward"] = rewards[a]
        return obs, out, term, trunc, infos

    def step_vectors(self, ev: Any, prices: list[float]) -> NDArray[np.float32]:
        """``(R, len(OBJECTIVES))`` reward vectors of the step whose events are ``ev``.

        Args:
            ev: The step's :class:`~regret_search_env.core.events.StepEvents` (the last one
                of ``history``).
            prices: ``c_H(1..R)`` in force during the step (``human_costs`` before it).
        """
        assert self.search is not None
        cfg = self.config
        c_w = float(cfg.c_wrong)
        vec = np.zeros((cfg.n_robots, len(OBJECTIVES)))
        for f in ev.finalised:
            if f.correct:
                if f.declared_present:
                    vec[f.robot, _FOUND] += 1.0
            else:
                vec[f.robot, _WRONG] -= 1.0
                vec[f.robot, _WRONG_COST] += c_w
        at_service = cfg.human_cost_at == "service"
        admitted = self._admitted
        for r in ev.rejections:  # turned away after admission: no human cost to pay
            admitted.pop(r, None)
        for r, pos in ev.admissions:
            if at_service:
                admitted[r] = float(prices[pos - 1])
            else:
                vec[r, _HUMAN] += float(prices[pos - 1])
        for r in ev.services:
            vec[r, _SERVICES] -= 1.0
            if at_service:
                vec[r, _HUMAN] += admitted.pop(r)
        for r, _, _, cost in ev.moves:
            vec[r, _TRAVEL] += cost
        if self.search.terminated or self.search.truncated:
            for r, charge in enumerate(self.search.end_charges):
                vec[r, _UNFOUND_COST] = charge
                vec[r, _UNFOUND] = -round(charge / c_w) if charge else 0.0
        return vec.astype(np.float32)


__all__ = ["COST_OBJECTIVES", "OBJECTIVES", "OBJECTIVE_INDEX", "MORegretSearchEnv"]
