"""A team's agent acting for every episode of a batch of the batched simulator.

The batch is a :class:`~regret_search_env.vector.VectorSearch`.

An :class:`~regret_search_env.agents.analytic.ObservationAgent` that is ``stateless``
(the decision models, ``always``, ``never``) decides for all ``B x R`` robots in one
vectorised call: its decision is an elementwise function of the observation rows, so each
robot gets the decision it gets in its own environment. Any other agent (``random``, whose
stream moves with every call; learned policies; a user's agent) gets one copy per episode,
reset and called exactly as :func:`~regret_search_env.agents.teams.run_episode` resets and
calls it, so the batch plays the same episodes.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from regret_search_env._validation import check_int, fail
from regret_search_env.agents.analytic import ObservationAgent
from regret_search_env.agents.base import Agent
from regret_search_env.env.observation import INDEX

__all__ = ["BatchTeam"]

_PENDING = INDEX["pending"]


class BatchTeam:
    """``agent`` acting for ``n_envs`` episodes; see the module docstring.

    Args:
        agent: The team's agent (as :func:`~regret_search_env.agents.make_team` builds it).
        n_envs: ``B``, the episodes of the batch.
        agents: The robots' agent names (the environment's ``possible_agents``), used to
            call an agent that acts on dicts.
    """

    def __init__(self, agent: Agent, n_envs: int, agents: Sequence[str]) -> None:
        """See the class docstring."""
        if not isinstance(agent, Agent):
            raise fail("agent", agent, "a regret_search_env.agents.Agent")
        self.agent = agent
        self.n_envs = check_int("n_envs", n_envs, low=1)
        self.names = list(agents)
        #: One vectorised call for the whole batch (else one agent copy per episode).
        self.vectorised = isinstance(agent, ObservationAgent) and agent.stateless
        self._copies = None if self.vectorised else [copy.deepcopy(agent) for _ in range(n_envs)]

    def reset(self, episodes: Sequence[int], seeds: Sequence[int | None]) -> None:
        """Reset the agents of ``episodes`` as each episode starts (``agent.reset(seed)``)."""
        if self._copies is None:
            for s in seeds:
                self.agent.reset(s)
            return
        for b, s in zip(episodes, seeds, strict=True):
            self._copies[b].reset(s)

    def act(self, obs: NDArray[np.float32], active: NDArray[np.bool_]) -> NDArray[np.int64]:
        """``(B, R)`` actions for the ``(B, R, D)`` observations (0 for paused episodes)."""
        n_envs, n_robots, size = obs.shape
        pending = obs[..., _PENDING] > 0.5
        if self._copies is None:
            assert isinstance(self.agent, ObservationAgent)
            decide = self.agent.decide(obs.reshape(-1, size)).reshape(n_envs, n_robots)
            return (decide & pending & active[:, None]).astype(np.int64)
        out = np.zeros((n_envs, n_robots), dtype=np.int64)
        for b in np.flatnonzero(active).tolist():
            agent = self._copies[b]
            if isinstance(agent, ObservationAgent):
                out[b] = agent.decide(obs[b]) & pending[b]
            else:
                acts = agent.act(dict(zip(self.names, obs[b], strict=True)))
                out[b] = [int(acts[a]) for a in self.names]
        return out
