"""Every robot of a batch of episodes as one sub-environment of a Gymnasium ``VectorEnv``.

:class:`RobotVectorEnv` is what CleanRL-style training loops step: ``num_envs = B R``
slots (slot ``b R + r`` is robot ``r`` of episode ``b``), one shared ``Box`` observation
space and ``Discrete(2)`` action space, and Gymnasium's same-step autoreset: when an episode
ends, its ``R`` slots report ``terminated`` or ``truncated``, the returned observations are
already the next episode's, and ``infos["final_obs"]`` (with the mask ``"_final_obs"``)
holds the observations it ended with, ``infos["episode_metrics"]`` maps each ended episode
``b`` to its metrics (``env.metrics()``). ``infos["action_mask"]`` is the ``(B R, 2)`` mask of
the environment's infos. One call steps the whole batch with the compiled step
(:class:`~regret_search_env.vector.VectorSearch`).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from regret_search_env.env.regret_search import RegretSearchEnv
from regret_search_env.vector.engine import VectorSearch

__all__ = ["RobotVectorEnv"]


class RobotVectorEnv(VectorEnv):
    """The ``B x R`` robots of ``n_envs`` episodes of ``env``'s configuration (module docstring).

    Args:
        env: An environment of the configuration (its station, ordering and planner).
        n_envs: ``B``, the episodes stepped together.
        engine: The :class:`~regret_search_env.vector.VectorSearch` engine.
    """

    metadata: ClassVar[dict[str, Any]] = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, env: RegretSearchEnv, n_envs: int, *, engine: str = "auto") -> None:
        """See the class docstring."""
        self.batch = VectorSearch(env, n_envs, engine=engine)
        self.n_robots = self.batch.n_robots
        self.num_envs = self.batch.n_envs * self.n_robots
        layout = self.batch.layout
        self.single_observation_space = spaces.Box(layout.low, layout.high, dtype=np.float32)
        self.single_action_space = spaces.Discrete(2)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start every episode: episode ``b`` from ``seed + b`` (``None``: continue each one)."""
        obs, infos = self.batch.reset(seed=seed, options=options)
        return obs.reshape(self.num_envs, -1), self._infos(infos)

    def step(self, actions: NDArray[np.integer]) -> tuple[Any, Any, Any, Any, dict[str, Any]]:
        """Step every episode under the ``(B R,)`` actions; see the module docstring."""
        acts = np.asarray(actions).reshape(self.batch.n_envs, self.n_robots)
        obs, rewards, terminated, truncated, infos = self.batch.step(acts)
        r = self.n_robots
        out = self._infos(infos)
        if "final_observation" in infos:
            ended = np.repeat(terminated | truncated, r)
            out["final_obs"] = infos["final_observation"].reshape(self.num_envs, -1)
            out["_final_obs"] = ended
            out["episode_metrics"] = infos["final_metrics"]
        return (
            obs.reshape(self.num_envs, -1),
            rewards.reshape(self.num_envs),
            np.repeat(terminated, r),
            np.repeat(truncated, r),
            out,
        )

    def _infos(self, infos: dict[str, Any]) -> dict[str, Any]:
        return {"action_mask": infos["action_mask"].reshape(self.num_envs, 2)}
