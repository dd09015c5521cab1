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
  ``infos[slot]["terminal_observation"]`` and returns the next episode's observations;
* with a range of workload weights (``weight_range=(lo, hi)``, the weight-conditioned
  policy of docs/guide/learned.md) every episode draws its own ``lambda`` uniformly in
  ``[lo, hi]`` when it starts, its robots are rewarded ``found - lambda * services``, and
  each observation has one more entry, :data:`WEIGHT_FIELD`, ``(lambda - lo) / (hi - lo)``
  (:func:`weight_input`), so that one policy learns the trade-off for every weight.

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

from regret_search_env._validation import fail
from regret_search_env.vector import VectorSearch

__all__ = ["WEIGHT_FIELD", "RobotSlots", "check_range", "weight_input"]

#: The observation entry a weight-conditioned policy reads its workload weight from (appended
#: after the environment's entries): the weight's place in the training range, in ``[0, 1]``.
WEIGHT_FIELD: tuple[str, float, float, str] = (
    "workload_weight",
    0.0,
    1.0,
    "(lambda - lo) / (hi - lo): the workload weight's place in the training range [lo, hi]",
)


def weight_input(weight: Any, weight_range: tuple[float, float]) -> Any:
    """The :data:`WEIGHT_FIELD` entry of ``weight`` (a number or an array) in ``weight_range``."""
    lo, hi = weight_range
    return (np.asarray(weight, dtype=np.float64) - lo) / (hi - lo)


class RobotSlots(VecEnv):
    """The ``B x R`` robot slots of ``batch`` as an SB3 vector env (module docstring).

    Args:
        batch: The episodes (built with ``autoreset=True``).
        workload_weight: ``None`` (rewards: the environment's) or ``lambda >= 0`` (rewards:
            ``found - lambda * services`` of each robot's step).
        weight_range: ``(lo, hi)`` with ``0 <= lo < hi``: each episode draws its ``lambda``
            in it and the observations carry :data:`WEIGHT_FIELD` (instead of one
            ``workload_weight``, which must then be ``None``).
    """

    def __init__(
        self,
        batch: VectorSearch,
        workload_weight: float | None = None,
        weight_range: tuple[float, float] | None = None,
    ) -> None:
        """See the class docstring."""
        if not batch.autoreset:
            raise ValueError(
                "batch = a VectorSearch built with autoreset=False: RobotSlots needs "
                "autoreset=True (ended episodes restart in the step)"
            )
        if weight_range is not None and workload_weight is not None:
            raise fail(
                "workload_weight",
                workload_weight,
                "None with a weight_range (each episode draws its weight in the range)",
            )
        self.batch = batch
        self.workload_weight = None if workload_weight is None else float(workload_weight)
        self.weight_range = None if weight_range is None else check_range(weight_range)
        self.n_robots = batch.n_robots
        layout = batch.layout
        low, high = layout.low, layout.high
        if self.weight_range is not None:
            low = np.append(low, np.float32(WEIGHT_FIELD[1]))
            high = np.append(high, np.float32(WEIGHT_FIELD[2]))
        box = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        super().__init__(batch.n_envs * batch.n_robots, box, spaces.Discrete(2))
        self._actions: NDArray[np.int64] | None = None
        self._next_seed: int | None = None
        self._counts: tuple[NDArray[np.int64], NDArray[np.int64]] | None = None
        self._rng = np.random.default_rng()
        #: Each episode's workload weight (``weight_range`` only; drawn when it starts).
        self.weights = np.zeros(batch.n_envs, dtype=np.float64)

    @property
    def _tradeoff(self) -> bool:
        return self.workload_weight is not None or self.weight_range is not None

    # -- the VecEnv interface ---------------------------------------------------------------
    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Seed the next :meth:`reset`: episode ``b`` from ``seed + b``.

        With a ``weight_range`` the episodes' weights are drawn from a generator seeded with
        ``seed`` too (their worlds' generators are not touched).
        """
        self._next_seed = None if seed is None else int(seed)
        if seed is not None:
            self._rng = np.random.default_rng(int(seed))
        return [self._next_seed] * self.num_envs

    def reset(self) -> NDArray[np.float32]:
        """Start every episode (from the seeds of :meth:`seed`, else continuing)."""
        obs, _ = self.batch.reset(seed=self._next_seed)
        self._next_seed = None
        self._counts = self.batch.counts() if self._tradeoff else None
        self.reset_infos = [{} for _ in range(self.num_envs)]
        if self.weight_range is not None:
            self.weights = self._rng.uniform(*self.weight_range, size=self.batch.n_envs)
        return self._with_weights(obs).reshape(self.num_envs, -1)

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
        if self._tradeoff:
            assert before is not None
            found, served = self._counts_after(infos, done)
            weight = (
                self.weights[:, None] if self.weight_range is not None else self.workload_weight
            )
            signal = (found - before[0]) - weight * (served - before[1])
            rewards = signal.astype(np.float64)
            self._counts = self.batch.counts()  # only the trade-off signal reads them
        n = self.num_envs
        slot_infos: list[dict[str, Any]] = [{} for _ in range(n)]
        if done.any():
            final = self._with_weights(infos["final_observation"])  # the ended episodes' weights
            if self.weight_range is not None:
                ended = np.flatnonzero(done)
                self.weights[ended] = self._rng.uniform(*self.weight_range, size=len(ended))
            for b in np.flatnonzero(done).tolist():
                for r in range(self.n_robots):
                    slot_infos[b * self.n_robots + r]["terminal_observation"] = final[b, r]
        dones = np.repeat(done, self.n_robots)
        return (
            self._with_weights(obs).reshape(n, -1),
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

    def _with_weights(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        """``obs`` (``(B, R, n)``) with each episode's :data:`WEIGHT_FIELD` appended (a range)."""
        if self.weight_range is None:
            return obs
        entry = weight_input(self.weights, self.weight_range).astype(np.float32)
        column = np.broadcast_to(entry[:, None, None], (*obs.shape[:2], 1))
        return np.concatenate([obs, column], axis=2)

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


def check_range(weight_range: Any) -> tuple[float, float]:
    """``weight_range`` as ``(lo, hi)`` with ``0 <= lo < hi`` finite (else a ``ValueError``)."""
    try:
        lo, hi = (float(x) for x in weight_range)
    except (TypeError, ValueError):
        lo = hi = float("nan")
    if not (np.isfinite(lo) and np.isfinite(hi) and 0.0 <= lo < hi):
        raise fail("weight_range", weight_range, "(lo, hi), two finite numbers with 0 <= lo < hi")
    return lo, hi
