"""Bayesian beliefs of a robot about its own detections (docs/model.md section 2).

A robot at cell ``x`` knows the cell's prior ``q = p(s_p)`` of holding an object and its
own sensor model: true-negative rate ``a = p(o_a | s_a)`` and true-positive rate
``d = p(o_p | s_p)``. From these it derives

* before the visit, the probability that the detection it is about to make will be
  correct, ``pbar = a (1 - q) + d q`` (:func:`detection_accuracy`, used by the planner);
* after observing ``o``, the posterior that the detection ("present" iff ``o = o_p``) is
  correct, ``p_r`` (:func:`posterior_correct`, used by every decision model), and the
  posterior that the cell holds an object (:func:`posterior_present`).

All functions are pure and vectorised: the arguments broadcast against each other like
numpy arrays, and the result is a float64 array of the broadcast shape. They never return
NaN and never emit a numpy warning, for any valid input including ``q, a, d`` in ``{0, 1}``.

Zero-probability observations. When an observation has probability zero under the model
(for example ``o_p`` with ``q = 0`` and ``a = 1``: no object can be there and the sensor
never reports a false positive), Bayes' rule is ``0 / 0``. The model requires that this never
yields NaN but leaves the value open. **Choice made here:** such an observation carries no
information, so the posterior equals the prior: ``p_r = q`` for a "present" detection and
``p_r = 1 - q`` for an "absent" one (equivalently ``P(s_p | o) = q`` either way). This only
matters for worlds that are inconsistent with the robot's model (a hand-built world, or a
sensor model that does not match the sensor); worlds drawn by
:meth:`regret_search_env.world.World.generate` never produce such an observation.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import expit

from regret_search_env._validation import check_probabilities, fail

__all__ = [
    "detection_accuracy",
    "detection_accuracy_unchecked",
    "posterior_correct",
    "posterior_correct_unchecked",
    "posterior_present",
    "posterior_present_unchecked",
]


def detection_accuracy(q: ArrayLike, a: ArrayLike, d: ArrayLike) -> NDArray[np.float64]:
    """Probability that a robot's detection at a cell will be correct, before the visit.

    ``pbar = a (1 - q) + d q``: the cell is empty with probability ``1 - q`` and the sensor
    then reads "absent" with probability ``a``; it holds an object with probability ``q``
    and the sensor then reads "present" with probability ``d``. The planner's expected local
    cost of a cell is ``(1 - pbar) c_w`` (docs/model.md section 7).

    Args:
        q: Prior probability that the cell holds an object, in ``[0, 1]``.
        a: True-negative rate of the sensor ``p(o_a | s_a)``, in ``[0, 1]``.
        d: True-positive rate of the sensor ``p(o_p | s_p)``, in ``[0, 1]``.

    Returns:
        ``pbar`` in ``[0, 1]``, float64, with the broadcast shape of the arguments.

    Raises:
        ValueError: If an argument is not a probability, or the shapes do not broadcast.
    """
    qq, aa, dd = _check_qad(q, a, d)
    return detection_accuracy_unchecked(qq, aa, dd)


def detection_accuracy_unchecked(
    q: NDArray[np.float64], a: NDArray[np.float64], d: NDArray[np.float64]
) -> NDArray[np.float64]:
    """:func:`detection_accuracy` without the checks, for arguments already validated.

    ``q``, ``a`` and ``d`` must be float64 probabilities that broadcast together (a
    configuration's sensors and a drawn world's priors are); the floats are those of
    :func:`detection_accuracy`. An episode's start computes it for every cell.
    """
    with np.errstate(under="ignore"):
        return np.clip(a * (1.0 - q) + d * q, 0.0, 1.0)


def posterior_correct(
    q: ArrayLike, a: ArrayLike, d: ArrayLike, observed_present: ArrayLike
) -> NDArray[np.float64]:
    """Posterior probability ``p_r`` that the detection is correct (docs/model.md section 2).

    The detection says "present" iff the observation is ``o_p``. Then

    * ``p_r = P(s_p | o_p) = d q / (d q + (1 - a)(1 - q))`` if ``observed_present``,
    * ``p_r = P(s_a | o_a) = a (1 - q) / (a (1 - q) + (1 - d) q)`` otherwise.

    **Convention (docs/model.md records the choice):** where the denominator is exactly 0, i.e. the
    observation has probability zero under the model, the observation is taken to carry no
    information and ``p_r`` is the prior probability of the detected state: ``q`` for a
    "present" detection, ``1 - q`` for an "absent" one. The test is exact (a factor of
    each product is 0), not a float comparison: products of tiny non-zero factors that
    would underflow are evaluated in log space instead, so they keep their precision.

    Args:
        q: Prior probability that the cell holds an object, in ``[0, 1]``.
        a: True-negative rate of the sensor, in ``[0, 1]``.
        d: True-positive rate of the sensor, in ``[0, 1]``.
        observed_present: ``True`` where the sensor read "present" (``o_p``); a bool or an
            array of bools (0/1 integers are accepted too).

    Returns:
        ``p_r`` in ``[0, 1]``, float64, with the broadcast shape of all four arguments.
        Never NaN.

    Raises:
        ValueError: If an argument is out of range, or the shapes do not broadcast.
    """
    qq, aa, dd = _check_qad(q, a, d)
    obs = _check_bools("observed_present", observed_present)
    _broadcast_shape(q=qq, a=aa, d=dd, observed_present=obs)
    return posterior_correct_unchecked(qq, aa, dd, obs)


def posterior_present(
    q: ArrayLike, a: ArrayLike, d: ArrayLike, observed_present: ArrayLike
) -> NDArray[np.float64]:
    """Posterior probability that the cell holds an object, given the observation.

    ``P(s_p | o_p) = d q / (d q + (1 - a)(1 - q))`` and
    ``P(s_p | o_a) = (1 - d) q / ((1 - d) q + a (1 - q))``; this equals
    :func:`posterior_correct` where "present" was observed and one minus it elsewhere
    (computed directly, without the cancellation of ``1 - p_r``). A zero-probability
    observation leaves the belief at the prior ``q`` (the convention of
    :func:`posterior_correct`).

    Args:
        q: Prior probability that the cell holds an object, in ``[0, 1]``.
        a: True-negative rate of the sensor, in ``[0, 1]``.
        d: True-positive rate of the sensor, in ``[0, 1]``.
        observed_present: ``True`` where the sensor read "present" (``o_p``).

    Returns:
        ``P(s_p | o)`` in ``[0, 1]``, float64, with the broadcast shape of the arguments.

    Raises:
        ValueError: If an argument is out of range, or the shapes do not broadcast.
    """
    qq, aa, dd = _check_qad(q, a, d)
    obs = _check_bools("observed_present", observed_present)
    _broadcast_shape(q=qq, a=aa, d=dd, observed_present=obs)
    return posterior_present_unchecked(qq, aa, dd, obs)


def posterior_correct_unchecked(
    q: NDArray[np.float64],
    a: NDArray[np.float64],
    d: NDArray[np.float64],
    observed_present: NDArray[np.bool_],
) -> NDArray[np.float64]:
    """:func:`posterior_correct` without the checks, for arguments already validated.

    ``q``, ``a``, ``d`` float64 probabilities and ``observed_present`` a bool array, all
    broadcasting together; the floats are those of :func:`posterior_correct`.
    """
    with np.errstate(under="ignore"):
        present_if_op = _ratio(d, q, 1.0 - a, 1.0 - q, prior=q)  # P(s_p | o_p)
        absent_if_oa = _ratio(a, 1.0 - q, 1.0 - d, q, prior=1.0 - q)  # P(s_a | o_a)
    return np.where(observed_present, present_if_op, absent_if_oa)


def posterior_present_unchecked(
    q: NDArray[np.float64],
    a: NDArray[np.float64],
    d: NDArray[np.float64],
    observed_present: NDArray[np.bool_],
) -> NDArray[np.float64]:
    """:func:`posterior_present` without the checks, for arguments already validated.

    The arguments as for :func:`posterior_correct_unchecked`; the floats are those of
    :func:`posterior_present`.
    """
    with np.errstate(under="ignore"):
        present_if_op = _ratio(d, q, 1.0 - a, 1.0 - q, prior=q)  # P(s_p | o_p)
        present_if_oa = _ratio(1.0 - d, q, a, 1.0 - q, prior=q)  # P(s_p | o_a)
    return np.where(observed_present, present_if_op, present_if_oa)


#: The smallest normal float64: a product below it has lost precision (or is 0).
_TINY = float(np.finfo(np.float64).tiny)


def _ratio(
    x1: NDArray[np.float64],
    x2: NDArray[np.float64],
    y1: NDArray[np.float64],
    y2: NDArray[np.float64],
    *,
    prior: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Return ``x1 x2 / (x1 x2 + y1 y2)``, or ``prior`` where both products are 0.

    ``x1 x2`` is the joint probability of the observation and the state of interest,
    ``y1 y2`` that of the observation and the other state (all factors in ``[0, 1]``): the
    sum is the probability of the observation, zero exactly when a factor of each product
    is zero, where the convention of the module docstring applies (no information: the
    prior). Where a product of non-zero factors falls below the smallest normal float (it
    would lose precision or underflow to 0), the ratio is computed from logarithms instead,
    as ``expit(log(x1 x2) - log(y1 y2))``, so tiny arguments keep full relative precision.
    """
    num = x1 * x2
    other = y1 * y2
    den = num + other
    shape = den.shape
    out = np.array(np.broadcast_to(prior, shape), dtype=np.float64)
    np.divide(num, den, out=out, where=den > 0.0)
    tiny = _TINY
    if not ((num < tiny).any() or (other < tiny).any()):  # every product a normal float
        return np.clip(out, 0.0, 1.0)
    num_inexact = (num < tiny) & (x1 > 0.0) & (x2 > 0.0)
    other_inexact = (other < tiny) & (y1 > 0.0) & (y2 > 0.0)
    redo = np.broadcast_to(num_inexact | other_inexact, shape)
    if redo.any():
        f = [np.broadcast_to(v, shape)[redo] for v in (x1, x2, y1, y2)]
        logs = [np.log(v, out=np.full(v.shape, -np.inf), where=v > 0.0) for v in f]
        out[redo] = expit((logs[0] + logs[1]) - (logs[2] + logs[3]))
    return np.clip(out, 0.0, 1.0)


def _check_qad(
    q: ArrayLike, a: ArrayLike, d: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Validate ``q, a, d`` as probabilities that broadcast together."""
    qq = _probabilities("q", q)
    aa = _probabilities("a", a)
    dd = _probabilities("d", d)
    _broadcast_shape(q=qq, a=aa, d=dd)
    return qq, aa, dd


def _probabilities(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """:func:`check_probabilities` that also refuses non-numeric input with a named error."""
    allowed = "probabilities in [0, 1] (no NaN)"
    if isinstance(value, (str, bytes)) or value is None:
        raise fail(name, value, allowed)
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise fail(name, value, allowed) from err
    return check_probabilities(name, arr)


def _check_bools(name: str, value: ArrayLike) -> NDArray[np.bool_]:
    """Return ``value`` as a bool array; integers must be 0 or 1."""
    arr = np.asarray(value)
    if arr.dtype == np.bool_:
        return arr
    if np.issubdtype(arr.dtype, np.integer) and (arr.size == 0 or np.isin(arr, (0, 1)).all()):
        return arr.astype(np.bool_)
    raise fail(name, value, "a bool or an array of bools (True = the sensor read 'present')")


def _broadcast_shape(**arrays: NDArray) -> tuple[int, ...]:
    """Return the broadcast shape of the named arrays or raise a named ``ValueError``."""
    try:
        return np.broadcast_shapes(*(np.shape(v) for v in arrays.values()))
    except ValueError as err:
        names = ", ".join(arrays)
        shapes = {k: np.shape(v) for k, v in arrays.items()}
        raise fail(f"shapes of ({names})", shapes, "shapes that broadcast together") from err
