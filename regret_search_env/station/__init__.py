"""The station: which waiting robots the human serves, and in what order (docs/model.md section 5).

The station holds the line of robots waiting for the human, each with the probability
``p_r`` that its own detection is correct. Given a decision model ``e(p, c_H(n))`` it decides
which requests to reject (those robots fall back to option R) and the order of the rest, to
maximise the team's total net advantage

    ``G = sum over kept robots r of e(p_r, c_H(position of r))``  (a rejected robot adds 0).

:func:`order_line` offers five methods:

``"paper"``
    Algorithm 1 of the paper with its length rule repaired (see
    :func:`~regret_search_env.station.orderings.order_paper`).
``"optimal"``
    The exact maximiser of ``G``, as a rectangular linear assignment of robots to positions
    on ``max(e, 0)`` (equivalent to robots x positions plus one zero-valued reject slot per
    robot) solved by :func:`scipy.optimize.linear_sum_assignment`. Polynomial, not ``N!``.
``"brute_force"``
    Enumeration of every admissible line; a test oracle, refused above 8 robots.
``"fifo"``
    First come, first served: robots in the given order, each rejected only if its own model
    says R at the position it would hold.
``"sorted"``
    The same optimum as ``"optimal"``, found from the structure of the two models instead of
    an assignment solver (see :mod:`~regret_search_env.station.orderings`): ``O(N log N)``
    beyond one pass over ``e``, then the ``O(N^2)`` tie pass it shares with ``"optimal"``.

The structure ``"sorted"`` relies on is explained in
:mod:`regret_search_env.station.orderings`.

Ties. The model breaks every tie "by lower ``p_r``, then lower robot index". Values are
compared with a relative tolerance of :data:`TIE_RTOL` so that floating-point noise (for
instance in the expected-value model, whose differences ``e(n+1) - e(n)`` are equal for all
robots in exact arithmetic) cannot decide a tie. For ``"optimal"`` and ``"brute_force"``
(and ``"sorted"``) the model does not say which of several lines of equal ``G`` to return;
we choose, and document, the *shortest* such line (a tie between serving and not serving is
R) and among those the one whose robots, read from position 1, have the lexicographically
smallest keys ``(p_r, index)``: the less sure a robot is, the earlier it stands.

The package, from the top: :mod:`~regret_search_env.station.api` (:func:`order_line`,
:func:`order_from_matrix`, :func:`net_advantage_matrix`, :class:`LineOrder`),
:mod:`~regret_search_env.station.orderings` (the five methods on a matrix),
:mod:`~regret_search_env.station.ties` (the tie rule in numpy) and
:mod:`~regret_search_env.station.kernels` (the compiled twins, numba). The names above are
re-exported here, so ``from regret_search_env.station import order_line`` keeps working.
"""

from regret_search_env.station.api import (
    BRUTE_FORCE_MAX,
    METHODS,
    SORTED_MODELS,
    LineOrder,
    net_advantage_matrix,
    order_from_matrix,
    order_line,
)
from regret_search_env.station.kernels import HAVE_LINE_KERNEL, line_kernel
from regret_search_env.station.orderings import assign_optimal
from regret_search_env.station.ties import TIE_RTOL

__all__ = [
    "BRUTE_FORCE_MAX",
    "HAVE_LINE_KERNEL",
    "METHODS",
    "SORTED_MODELS",
    "TIE_RTOL",
    "LineOrder",
    "assign_optimal",
    "line_kernel",
    "net_advantage_matrix",
    "order_from_matrix",
    "order_line",
]
