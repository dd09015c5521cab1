"""The ground truth of one episode: priors, objects and every possible observation.

A :class:`World` is drawn once from the reset seed (docs/model.md section 1, "common random
numbers") and then only read: every decision model run on the same seed faces the same
priors, the same objects, the same robot sensor readings and the same human checks, so
comparisons between teams are paired. Every observation a robot or the human could make is
drawn up front, one per cell, which is what makes the world independent of the order in
which the cells are visited, of the decision model and of the path planner.

Arrays have shape ``(R, H, W)``: robot ``r`` owns region ``r`` of ``H x W`` cells.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from regret_search_env._validation import (
    MEMORY_LIMIT_BYTES,
    check_int,
    check_probabilities,
    check_real,
    check_region_shape,
    fail,
)

__all__ = ["World", "smallest_keys"]


@dataclass(frozen=True, eq=False)
class World:
    """An immutable search world of ``R`` regions of ``H x W`` cells.

    Build one with :meth:`generate` (random, docs/model.md section 1) or :meth:`from_arrays` (by
    hand, for tests). The constructor validates and copies its arguments into read-only
    arrays, so a world cannot be changed after it is made. Two worlds compare equal when
    all their arrays are equal.

    Attributes:
        priors: float64 ``(R, H, W)``, the prior ``q_x`` of each cell holding an object.
        objects: bool ``(R, H, W)``, True where a cell holds an object.
        observations: bool ``(R, H, W)``, True where robot ``r``'s sensor at that cell reads
            "present" (``o_p``).
        human_observations: bool ``(R, H, W)``, what the human's check of that cell reads
            (True = present); equal to ``objects`` when the human's accuracy is 1.
    """

    priors: NDArray[np.float64]
    objects: NDArray[np.bool_]
    observations: NDArray[np.bool_]
    human_observations: NDArray[np.bool_]

    def __post_init__(self) -> None:
        """Validate the arrays and store read-only copies."""
        priors = _as_float_array("priors", self.priors)
        if priors.ndim != 3 or min(priors.shape) < 1:
            raise fail("priors.shape", priors.shape, "a 3-D shape (R, H, W) with every size >= 1")
        priors = check_probabilities("priors", priors)
        arrays: dict[str, np.ndarray] = {"priors": priors}
        for name in ("objects", "observations", "human_observations"):
            arr = _as_bool_array(name, getattr(self, name))
            if arr.shape != priors.shape:
                raise fail(f"{name}.shape", arr.shape, f"the shape of priors, {priors.shape}")
            arrays[name] = arr
        bad = arrays["objects"] & (priors <= 0.0)
        if bad.any():
            where = tuple(int(i) for i in np.argwhere(bad)[0])
            index = ", ".join(str(i) for i in where)
            raise fail(
                f"objects[{index}]",
                True,
                f"False, since priors[{index}] = {float(priors[where])!r} "
                "(an object needs a prior > 0)",
            )
        for name, arr in arrays.items():
            frozen = np.array(arr, copy=True)
            frozen.setflags(write=False)
            object.__setattr__(self, name, frozen)

    def __eq__(self, other: object) -> bool:
        """Return True when ``other`` is a :class:`World` with identical arrays."""
        if not isinstance(other, World):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, name), getattr(other, name))
            for name in ("priors", "objects", "observations", "human_observations")
        )

    __hash__ = None  # type: ignore[assignment]  # compared by (array) value: unhashable

    @property
    def n_robots(self) -> int:
        """Number of robots ``R`` (one region each)."""
        return int(self.priors.shape[0])

    @property
    def region_shape(self) -> tuple[int, int]:
        """Shape ``(H, W)`` of one region."""
        return (int(self.priors.shape[1]), int(self.priors.shape[2]))

    @property
    def n_objects(self) -> int:
        """Number of objects ``K`` in the whole domain."""
        return int(np.count_nonzero(self.objects))

    @classmethod
    def from_arrays(
        cls,
        priors: ArrayLike,
        objects: ArrayLike,
        observations: ArrayLike,
        human_observations: ArrayLike | None = None,
    ) -> World:
        """Build a world by hand (validated; the arrays are copied).

        Args:
            priors: Priors in ``[0, 1]``, shape ``(R, H, W)`` with every size >= 1.
            objects: Bools of the same shape; an object needs a prior > 0.
            observations: Bools of the same shape, True where the robot's sensor reads
                "present".
            human_observations: Bools of the same shape, what the human's check reads;
                ``None`` (default) means a perfect human, equal to ``objects``.

        Returns:
            The world.

        Raises:
            ValueError: If a shape or a value is invalid (the message names the argument).
        """
        if human_observations is None:
            human_observations = _as_bool_array("objects", objects)
        return cls(
            priors=priors,  # type: ignore[arg-type]
            objects=objects,  # type: ignore[arg-type]
            observations=observations,  # type: ignore[arg-type]
            human_observations=human_observations,  # type: ignore[arg-type]
        )

    @classmethod
    def generate(
        cls,
        rng: np.random.Generator,
        *,
        n_robots: int,
        region_shape: Sequence[int],
        n_objects: int,
        prior_range: Sequence[float],
        sensors: ArrayLike,
        human_accuracy: float = 1.0,
    ) -> World:
        """Draw a random world following docs/model.md section 1.

        The draws come from ``rng`` in a fixed order, each of a size that depends only on
        the shape ``(R, H, W)``, so that the same seed gives a bit-identical world and
        changing one parameter changes only what depends on it:

        1. priors: ``R*H*W`` uniforms, ``q_x ~ U[prior_low, prior_high]`` i.i.d.;
        2. objects: ``R*H*W`` standard exponentials ``E_x``; the ``K`` cells with the
           smallest keys ``E_x / q_x`` hold an object (cells with ``q_x = 0`` never do).
           This is exactly sampling ``K`` cells without replacement, one after the other,
           each with probability proportional to ``q_x`` among those not yet drawn
           (Efraimidis and Spirakis' exponential keys);
        3. robot sensor readings: ``R*H*W`` uniforms ``u_x``; robot ``r``'s reading at
           ``x`` is correct iff ``u_x < d_r`` (cell with an object) or ``u_x < a_r`` (empty
           cell), so it reads "present" with probability ``d_r`` on an object and "absent"
           with probability ``a_r`` on an empty cell;
        4. human checks: ``R*H*W`` uniforms ``v_x``, drawn even when ``human_accuracy`` is
           1; the check is correct iff ``v_x < human_accuracy``. Worlds that differ only in
           ``human_accuracy`` differ only in ``human_observations``.

        Args:
            rng: The source of randomness (seed it from the reset seed).
            n_robots: Number of robots ``R >= 1``.
            region_shape: ``(H, W)``, each ``>= 1``.
            n_objects: Number of objects ``K``, at least 0 and at most the number of cells
                whose prior is > 0.
            prior_range: ``(prior_low, prior_high)`` with ``0 <= low <= high <= 1``.
            sensors: Array of shape ``(R, 2)`` of ``(a_r, d_r)`` probabilities: the
                true-negative and true-positive rates of each robot's sensor.
            human_accuracy: Probability in ``[0, 1]`` that a human check is correct.

        Returns:
            The world.

        Raises:
            ValueError: If an argument is invalid (the message names it and its range).
        """
        if not isinstance(rng, np.random.Generator):
            raise fail("rng", rng, "a numpy.random.Generator (np.random.default_rng(seed))")
        n_r = check_int("n_robots", n_robots, low=1)
        height, width = check_region_shape(region_shape)
        shape = (n_r, height, width)
        n_cells = n_r * height * width
        if n_cells * _DRAW_BYTES_PER_CELL > MEMORY_LIMIT_BYTES:
            raise fail(
                "region_shape" if height * width >= n_r else "n_robots",
                (height, width) if height * width >= n_r else n_r,
                f"a world under {MEMORY_LIMIT_BYTES / 2**30:g} GiB to draw: {n_r} robots x "
                f"{height} x {width} cells need about "
                f"{n_cells * _DRAW_BYTES_PER_CELL / 2**30:.3g} GiB",
            )
        k = check_int("n_objects", n_objects, low=0, high=n_cells)
        low, high = _check_prior_range(prior_range)
        if high == 0.0 and k > 0:
            raise fail("n_objects", k, "0 when every prior is 0 (prior_range = (0, 0))")
        acc_tn, acc_tp = _check_sensors(sensors, n_r)
        h_acc = check_real("human_accuracy", human_accuracy, low=0.0, high=1.0)

        # 1. Priors.
        priors = rng.uniform(low, high, size=shape)  # = low everywhere when low == high
        # 2. Objects.
        n_possible = int(np.count_nonzero(priors > 0.0))
        if k > n_possible:
            raise fail(
                "n_objects", k, f"an integer in [0, {n_possible}] (the cells with a prior > 0)"
            )
        objects = _draw_objects(rng, priors, k)
        # 3. Robot sensor readings.
        u = rng.random(size=shape)
        rate = np.where(objects, acc_tp[:, None, None], acc_tn[:, None, None])
        robot_correct = u < rate
        observations = np.where(robot_correct, objects, ~objects)
        # 4. Human checks.
        v = rng.random(size=shape)
        human_correct = v < h_acc
        human_observations = np.where(human_correct, objects, ~objects)
        return cls._drawn(priors, objects, observations, human_observations)

    @classmethod
    def _drawn(
        cls,
        priors: NDArray[np.float64],
        objects: NDArray[np.bool_],
        observations: NDArray[np.bool_],
        human_observations: NDArray[np.bool_],
    ) -> World:
        """A world from arrays :meth:`generate` has just drawn: frozen, not checked or copied.

        The draws are valid by construction (priors in ``[prior_low, prior_high]``, objects
        only where ``q > 0``, one owner of each array), so the checks and copies of
        ``__post_init__`` are skipped: an episode's start draws one world.
        """
        world = object.__new__(cls)
        for name, arr in (
            ("priors", priors),
            ("objects", objects),
            ("observations", observations),
            ("human_observations", human_observations),
        ):
            arr.setflags(write=False)
            object.__setattr__(world, name, arr)
        return world


#: Bytes per cell that drawing a world takes at its peak (four float64 draws, the keys, their
#: argsort, the boolean arrays and the world's copies), an upper estimate.
_DRAW_BYTES_PER_CELL = 96


def _draw_objects(
    rng: np.random.Generator, priors: NDArray[np.float64], k: int
) -> NDArray[np.bool_]:
    """Choose ``k`` cells without replacement with probability proportional to ``priors``.

    Draws exactly ``priors.size`` standard exponentials ``E`` and keeps the ``k`` cells
    with the smallest keys ``E / q`` (``+inf`` where ``q = 0``; ties by lowest flat index).
    The key of a cell is exponential with rate ``q``, so the smallest key falls on cell
    ``x`` with probability ``q_x / sum q`` and, by memorylessness, the next ones follow the
    same rule among the remaining cells: this is successive sampling proportional to ``q``.
    The caller guarantees ``k <= count(q > 0)``.
    """
    q = priors.ravel()
    e = rng.standard_exponential(size=q.size)
    keys = np.full(q.size, np.inf)
    np.divide(e, q, out=keys, where=q > 0.0)
    return smallest_keys(keys, k).reshape(priors.shape)


def smallest_keys(keys: NDArray[np.float64], k: int) -> NDArray[np.bool_]:
    """A mask of the ``k`` smallest of ``keys`` (NaN-free), ties broken by the lowest index.

    The cells of ``np.argsort(keys, kind="stable")[:k]``, found in linear time: every key
    below the ``k``-th smallest value is chosen, then the lowest-index keys equal to it
    until there are ``k``.
    """
    chosen = np.zeros(keys.size, dtype=np.bool_)
    if k <= 0:
        return chosen
    if k >= keys.size:
        chosen[:] = True
        return chosen
    kth = np.partition(keys, k - 1)[k - 1]
    np.less(keys, kth, out=chosen)
    missing = k - int(np.count_nonzero(chosen))
    if missing:
        chosen[np.flatnonzero(keys == kth)[:missing]] = True
    return chosen


def _check_prior_range(prior_range: Any) -> tuple[float, float]:
    """Validate ``(prior_low, prior_high)`` with ``0 <= low <= high <= 1``."""
    allowed = "a pair (prior_low, prior_high) with 0 <= prior_low <= prior_high <= 1"
    if isinstance(prior_range, (str, bytes)) or not isinstance(prior_range, (Sequence, np.ndarray)):
        raise fail("prior_range", prior_range, allowed)
    if len(prior_range) != 2:
        raise fail("prior_range", prior_range, allowed)
    low = check_real("prior_range[0] (prior_low)", prior_range[0], low=0.0, high=1.0)
    high = check_real("prior_range[1] (prior_high)", prior_range[1], low=0.0, high=1.0)
    if low > high:
        raise fail("prior_range", tuple(prior_range), allowed)
    return low, high


def _check_sensors(
    sensors: ArrayLike, n_robots: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Validate the ``(R, 2)`` array of ``(a_r, d_r)`` and return ``(a, d)``."""
    arr = _as_float_array("sensors", sensors)
    if arr.shape != (n_robots, 2):
        raise fail("sensors.shape", arr.shape, f"({n_robots}, 2): one (a_r, d_r) pair per robot")
    arr = check_probabilities("sensors", arr)
    return arr[:, 0].copy(), arr[:, 1].copy()


def _as_float_array(name: str, value: Any) -> NDArray[np.float64]:
    """Convert ``value`` to a float64 array or raise a named ``ValueError``."""
    allowed = "an array of real numbers"
    if isinstance(value, (str, bytes)) or value is None:
        raise fail(name, value, allowed)
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise fail(name, value, allowed) from err
    if arr.dtype != np.float64:  # pragma: no cover - asarray guarantees it
        raise fail(name, value, allowed)
    return arr


def _as_bool_array(name: str, value: Any) -> NDArray[np.bool_]:
    """Convert ``value`` to a bool array; integer arrays must hold only 0 and 1."""
    allowed = "an array of bools (0/1 integers accepted)"
    if isinstance(value, (str, bytes)) or value is None:
        raise fail(name, value, allowed)
    arr = np.asarray(value)
    if arr.dtype == np.bool_:
        return arr
    if np.issubdtype(arr.dtype, np.integer) and (arr.size == 0 or np.isin(arr, (0, 1)).all()):
        return arr.astype(np.bool_)
    raise fail(name, value, allowed)
