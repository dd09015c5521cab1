"""Distances between the cells of a region (docs/model.md section 7).

Cells are indexed row-major, ``0 .. H*W - 1``; the centre of cell ``i = row * W + col`` is
``(row, col)`` and distances are Euclidean between centres. The planners read the
``O(H W)`` :func:`distance_table`; the full matrix (:func:`region_distances`) is for
inspection and tests of small regions.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from regret_search_env._validation import check_region_shape, fail

__all__ = ["MATRIX_LIMIT_BYTES", "RegionDistances", "distance_table", "region_distances"]

#: Largest full ``(H*W, H*W)`` matrix :func:`region_distances` (and the ``distances`` and
#: ``transition_cost`` properties of :class:`~regret_search_env.planning.dp.DPPlanner`)
#: will build: 256 MiB of float64.
#: The planners never need it; they read the ``(H, W)`` :func:`distance_table`.
MATRIX_LIMIT_BYTES = 256 * 2**20


def distance_table(region_shape: Sequence[int]) -> NDArray[np.float64]:
    """Euclidean distance of every cell offset ``(|dr|, |dc|)`` of a region, as ``(H, W)``.

    The distance between the centres of cells ``(r1, c1)`` and ``(r2, c2)`` depends only on
    ``(|r1 - r2|, |c1 - c2|)``, so this ``O(H W)`` table holds every distance of the region:
    ``table[abs(r1 - r2), abs(c1 - c2)]``. The entries are the very floats of
    :func:`region_distances` (the same ``np.hypot`` of the same integers; a test checks
    equality with ``==``), which is what keeps the planners' choices bit for bit.

    Args:
        region_shape: ``(H, W)``, each ``>= 1``.

    Returns:
        float64 array of shape ``(H, W)``; ``table[dr, dc] = sqrt(dr**2 + dc**2)``.

    Raises:
        ValueError: If ``region_shape`` is not a pair of integers >= 1.
    """
    height, width = check_region_shape(region_shape)
    return np.hypot(np.arange(height)[:, None], np.arange(width)[None, :]).astype(np.float64)


def region_distances(region_shape: Sequence[int]) -> NDArray[np.float64]:
    """Euclidean distances between the centres of all pairs of cells of a region.

    An ``(H*W)^2`` matrix: for inspection and tests of small regions only (a 100 x 100
    region would take 800 MiB). The planners and the environment read the ``O(H W)``
    :func:`distance_table` instead, whose entries are these floats.

    Args:
        region_shape: ``(H, W)``, each ``>= 1``, with ``(H*W)^2 * 8`` bytes at most
            :data:`MATRIX_LIMIT_BYTES`.

    Returns:
        float64 array of shape ``(H*W, H*W)``; entry ``[i, j]`` is the distance between
        cell ``i = row_i * W + col_i`` and cell ``j``. Symmetric, zero on the diagonal.

    Raises:
        ValueError: If ``region_shape`` is not a pair of integers >= 1, or the matrix would
            exceed :data:`MATRIX_LIMIT_BYTES` (the message gives its size).
    """
    height, width = check_region_shape(region_shape)
    n = height * width
    if n * n * 8 > MATRIX_LIMIT_BYTES:
        raise fail(
            "region_shape",
            (height, width),
            f"at most {MATRIX_LIMIT_BYTES // 2**20} MiB for the full distance matrix (this one "
            f"would take {n * n * 8 / 2**30:.1f} GiB); use distance_table(region_shape), "
            "indexed by (|dr|, |dc|), for larger regions",
        )
    rows, cols = np.divmod(np.arange(n), width)
    drow = rows[:, None] - rows[None, :]
    dcol = cols[:, None] - cols[None, :]
    return np.hypot(drow, dcol).astype(np.float64)


class RegionDistances:
    """The distance matrix of a region, read from its :func:`distance_table`, never stored.

    ``d[i, j]`` is the distance between cells ``i`` and ``j`` (the float of
    :func:`region_distances`); each of ``i``, ``j`` may be an integer, an integer array or
    a bool mask over the cells, and arrays broadcast against each other (so ``d[i, mask]``
    is the row of ``i`` on the masked cells). ``O(H W)`` memory whatever is read.

    Args:
        region_shape: ``(H, W)``, each ``>= 1``.
    """

    def __init__(self, region_shape: Sequence[int]) -> None:
        """Build the ``(H, W)`` table of the region."""
        height, width = check_region_shape(region_shape)
        self.table: NDArray[np.float64] = distance_table((height, width))
        self.table.setflags(write=False)
        self.width = width
        self.n_cells = height * width
        #: The table as nested lists, for scalar reads on Python ints (the env's moves).
        self.table_list: list[list[float]] = self.table.tolist()

    @property
    def shape(self) -> tuple[int, int]:
        """``(H*W, H*W)``, the shape of the matrix it stands for."""
        return (self.n_cells, self.n_cells)

    def distance(self, i: int, j: int) -> float:
        """The distance between cells ``i`` and ``j`` (Python ints, not validated), fast."""
        w = self.width
        return self.table_list[abs(i // w - j // w)][abs(i % w - j % w)]

    def __getitem__(self, key: Any) -> Any:
        """``d[i, j]`` as the full matrix would give it (see the class docstring)."""
        if not isinstance(key, tuple) or len(key) != 2:
            raise fail("key", key, "a pair [i, j] of cell indices, index arrays or masks")
        idx = [self._cells(name, k) for name, k in zip(("i", "j"), key, strict=True)]
        rows = [np.divmod(k, self.width) for k in idx]
        return self.table[np.abs(rows[0][0] - rows[1][0]), np.abs(rows[0][1] - rows[1][1])]

    def _cells(self, name: str, key: Any) -> Any:
        arr = np.asarray(key)
        if arr.dtype == np.bool_:
            if arr.shape != (self.n_cells,):
                raise fail(name, arr, f"a mask of shape ({self.n_cells},)")
            return np.flatnonzero(arr)
        if arr.dtype.kind not in "iu" or (
            arr.size and (arr.min() < -self.n_cells or arr.max() >= self.n_cells)
        ):
            raise fail(name, key, f"cell indices in [0, {self.n_cells - 1}]")
        return np.where(arr < 0, arr + self.n_cells, arr).astype(np.int64)
