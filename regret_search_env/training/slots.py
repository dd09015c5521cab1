"""Every robot of a batch of episodes as one slot of a Stable-Baselines3 vector env.

:class:`RobotSlots` is an SB3 :class:`~stable_baselines3.common.vec_env.VecEnv` over a
:class:`~regret_search_env.vector.VectorSearch` of ``B`` episodes: slot ``b R + r`` is robot
``r`` of episode ``b``, the layout SuperSuit's ``pettingzoo_env_to_vec_env_v1`` +
``concat_vec_envs_v1`` give ``B`` environment copies. It follows their conventions exactly,
so a policy trained through it sees the very experience it would see through SuperSuit,
in one compiled step per vector step instead of ``B`` Python steps:

* episode ``b`` is first reset from seed ``S + b`` (:meth:`RobotSlots.seed`, then
  :meth:`RobotSlots.reset`), and every later reset continues its generator;
* rewards are the environment's (the mission cost) as ``float32``, or with a workload
  weight ``lambda`` the trade-off ``found - lambda * services`` of the step
  (:func:`~regret_search_env.training.common.tradeoff_rewards` on the multi-objective
  reward vector's two entries);
* an episode that ends marks its ``R`` slots done, puts each robot's last observation in
  ``infos[slot]["terminal_observation"]`` and returns the next episode's observations.

``tests/test_training_slots.py`` trains the same tiny policy both ways and compares the
weights.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.vec_env import VecEnv

from regret_search_env.vector import VectorSearch

__all__ = ["RobotSlots"]


class RobotSlots(VecEnv):
    """The ``B x R`` robot slots of ``batch`` as an SB3 vector env (module docstring).

    Args:
        batch: The episodes (built with ``autoreset=True``).
        workload_weight: ``None`` (rewards: the environment's) or ``lambda >= 0`` (rewards:
            ``found - lambda * services`` of each robot's step).
    """

    def __init__(self, batch: VectorSearch, workload_weight: float | None = None) -> None:
        """See the class docstring."""
        if not batch.autoreset:
            raise ValueError(
                "batch = a VectorSearch built with autoreset=False: RobotSlots needs "
                "autoreset=True (ended episodes restart in the step)"
            )
        self.batch = batch
        self.workload_weight = None if workload_weight is None else float(workload_weight)
        self.n_robots = batch.n_robots
        layout = batch.layout
        box = spaces.Box(layout.low, layout.high, dtype=np.float32)
        super().__init__(batch.n_envs * batch.n_robots, box, spaces.Discrete(2))
        self._actions: NDArray[np.int64] | None = None
        self._next_seed: int | None = None
        self._counts: tuple[NDArray[np.int64], NDArray[np.int64]] | None = None

    # -- the VecEnv interface ---------------------------------------------------------------
    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Seed the next :meth:`reset`: episode ``b`` from ``seed + b``."""
        self._next_seed = None if seed is None else int(seed)
        return [self._next_seed] * self.num_envs

    def reset(self) -> NDArray[np.float32]:
        """Start every episode (from the seeds of :meth:`seed`, else continuing)."""
        obs, _ = self.batch.reset(seed=self._next_seed)
        self._next_seed = None
        self._counts = self.batch.counts() if self.workload_weight is not None else None
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs.reshape(self.num_envs, -1)

    def step_async(self, actions: NDArray[np.integer]) -> None:  # noqa: D102
        self._actions = np.asarray(actions, dtype=np.int64).reshape(
            self.batch.n_envs, self.n_robots
        )

    def step_wait(self) -> tuple[Any, Any, Any, list[dict[str, Any]]]:
        """Step every episode; the slots' observations, rewards, dones and infos."""
        assert self._actions is not None, "step_async() first"
        before = self._counts
        obs, rewards, terminated, truncated, infos = self.batch.step(self._actions)
        done = terminated | truncated
        if self.workload_weight is not None:
            assert before is not None
            found, served = self._counts_after(infos, done)
            signal = (found - before[0]) - self.workload_weight * (served - before[1])
            rewards = signal.astype(np.float64)
            self._counts = self.batch.counts()  # only the trade-off signal reads them
        n = self.num_envs
        slot_infos: list[dict[str, Any]] = [{} for _ in range(n)]
        if done.any():
            final = infos["final_observation"]
            for b in np.flatnonzero(done).tolist():
                for r in range(self.n_robots):
                    slot_infos[b * self.n_robots + r]["terminal_observation"] = final[b, r]
        dones = np.repeat(done, self.n_robots)
        return (
            obs.reshape(n, -1),
            rewards.astype(np.float32).reshape(n),
            dones,
            slot_infos,
        )

    def _counts_after(
        self, infos: dict[str, Any], done: NDArray[np.bool_]
    ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Each robot's found and served counts at the end of the step (before any restart)."""
        found, served = self.batch.counts()
        for b in np.flatnonzero(done).tolist():
            found[b], served[b] = infos["final_counts"][b]
        return found, served

    def close(self) -> None:  # noqa: D102
        return None

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:  # noqa: D102
        value = None if attr_name == "render_mode" else getattr(self.batch, attr_name)
        return [value] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:  # noqa: D102
        raise AttributeError(f"RobotSlots does not set {attr_name!r} on its slots")

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kw: Any) -> list:  # noqa: D102
        raise AttributeError(f"RobotSlots has no per-slot method {method_name!r}")

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:  # noqa: D102
        return [False] * len(self._indices(indices))

    def _indices(self, indices: Any) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)
