"""Argument validation shared by every layer.

Every public function of the library refuses bad input with a :class:`ValueError` whose
message names the argument, the value it was given and the allowed range, so a researcher
can tell at a glance what to change. The helpers here build those messages in one format:

    ``<name> = <value!r> is out of range: expected <allowed>``
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

#: Largest magnitude accepted for a cost or a cost scale (``c_wrong``, ``kappa``, the human's
#: costs ``c_H(n)``, ``c_range``): generous (the paper's costs are below 100), and far
#: enough from the float64 range (1.8e308) that sums over any episode, a DP look-ahead or
#: a station's line stay finite. Finite extremes such as -1e308 overflowed to -inf.
COST_LIMIT = 1e12

#: Largest memory a configuration (:func:`regret_search_env.env.config.estimate_memory`) or
#: a world's draw may need, estimated before anything is allocated: above it the size is
#: refused, naming the field and the estimate (1,000 x 1,000 regions on screen or 10**9
#: robots died in ``std::bad_alloc`` or hung instead).
MEMORY_LIMIT_BYTES = 4 * 2**30


def fail(name: str, value: Any, allowed: str) -> ValueError:
    """Build the library's standard ``ValueError`` for a bad argument (raise it yourself)."""
    shown: Any = value
    if isinstance(value, np.ndarray) and value.size > 6:
        if value.dtype.kind in "fiub":
            finite = value[np.isfinite(value)] if value.dtype.kind == "f" else value
            nan = int(np.count_nonzero(np.isnan(value))) if value.dtype.kind == "f" else 0
            lo = finite.min() if finite.size else None
            hi = finite.max() if finite.size else None
            shown = f"array(shape={value.shape}, min={lo!r}, max={hi!r}, nan={nan})"
        else:
            shown = f"array(shape={value.shape}, dtype={value.dtype})"
        return ValueError(f"{name} = {shown} is out of range: expected {allowed}")
    return ValueError(f"{name} = {shown!r} is out of range: expected {allowed}")


def check_real(
    name: str,
    value: Any,
    *,
    low: float = -math.inf,
    high: float = math.inf,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a finite float inside the interval, or raise a named ``ValueError``.

    ``low_open``/``high_open`` make the corresponding bound exclusive.
    """
    left = "(" if low_open or math.isinf(low) else "["
    right = ")" if high_open or math.isinf(high) else "]"
    allowed = f"a finite real number in {left}{_fmt(low)}, {_fmt(high)}{right}"
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise fail(name, value, allowed)
    x = float(value)
    if not math.isfinite(x):
        raise fail(name, value, allowed)
    if (x < low) or (low_open and x == low) or (x > high) or (high_open and x == high):
        raise fail(name, value, allowed)
    return x


def check_int(name: str, value: Any, *, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` as an ``int`` in ``[low, high]`` or raise a named ``ValueError``."""
    allowed = f"an integer in [{'-inf' if low is None else low}, {'inf' if high is None else high}]"
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise fail(name, value, allowed)
    x = int(value)
    if (low is not None and x < low) or (high is not None and x > high):
        raise fail(name, value, allowed)
    return x


def check_probabilities(name: str, value: Any) -> np.ndarray:
    """Return ``value`` as a float64 array with every entry in ``[0, 1]`` (no NaN)."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.size and (np.isnan(arr).any() or arr.min() < 0.0 or arr.max() > 1.0):
        raise fail(name, value if arr.ndim == 0 else arr, "probabilities in [0, 1] (no NaN)")
    return arr


def check_choice(name: str, value: Any, choices: tuple[str, ...] | list[str]) -> str:
    """Return ``value`` if it is one of ``choices`` or raise a named ``ValueError``."""
    if not isinstance(value, str) or value not in choices:
        raise fail(name, value, "one of " + ", ".join(repr(c) for c in choices))
    return value


def check_region_shape(region_shape: Any) -> tuple[int, int]:
    """Validate ``(H, W)``: a pair of integers >= 1."""
    allowed = "a pair (H, W) of integers >= 1"
    if isinstance(region_shape, (str, bytes)) or not isinstance(
        region_shape, (Sequence, np.ndarray)
    ):
        raise fail("region_shape", region_shape, allowed)
    if len(region_shape) != 2:
        raise fail("region_shape", region_shape, allowed)
    h, w = region_shape
    return check_int("region_shape[0]", h, low=1), check_int("region_shape[1]", w, low=1)


def _fmt(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:g}"
