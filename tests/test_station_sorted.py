"""The ``"sorted"`` ordering: the lab's O(N log N) claim, checked against the assignment solver.

The claim: the optimal line sorts the robots by ``p`` (ascending up to a threshold position,
descending after it) and only the length has to be chosen. What holds exactly (module
docstring of :mod:`regret_search_env.station`): the kept robots are the ``M`` with the lowest
``p``, and they are placed by the rearrangement inequality, the lowest ``p`` where
``D_n = Q((c_H(n) - c_w) / c_range) - Q(c_H(n) / c_range)`` is largest, i.e. farthest from
``c_H(n) = c_w / 2``. The line is therefore Λ-shaped in ``p`` with its peak next to
``c_w / 2``, but the two branches interleave: the literal reading "the lowest ``t`` robots
ascending, then the others descending" is strictly worse on the pinned cases below, and so is a
plain ascending sort. Under expected value every order of the kept robots has the same ``G``.
"""

import numpy as np
import pytest

from regret_search_env.decision import (
    DecisionModel,
    ExpectedValueModel,
    LinearHumanCost,
    RegretModel,
    TabularHumanCost,
)
from regret_search_env.station import (
    assign_optimal,
    net_advantage_matrix,
    order_from_matrix,
    order_line,
)
from regret_search_env.station.orderings import _sorted_line

EV = ExpectedValueModel()
YG = RegretModel.preset("yg")
INV_S = RegretModel(alpha1=0.6, alpha2=1.8, alpha3=0.4, beta1=1.0, beta2=0.6)
FAMILIES = ["ev", "yg", "inv_s"]


def inverse_s(rng):
    """A Prelec inverse-S regret model in the literature's ranges."""
    return RegretModel(
        alpha1=rng.uniform(0.2, 2.0),
        alpha2=rng.uniform(0.5, 3.0),
        alpha3=rng.uniform(0.01, 1.0),
        beta1=rng.uniform(0.5, 1.5),
        beta2=rng.uniform(0.3, 1.0),
    )


def model_of(family, rng):
    return {"ev": EV, "yg": YG}.get(family) or inverse_s(rng)


def random_p(rng, n):
    kind = int(rng.integers(0, 6))
    if kind == 0:
        return rng.uniform(0.0, 1.0, n)
    if kind == 1:  # duplicated probabilities: exact ties
        return rng.choice(np.round(rng.uniform(0.0, 1.0, 3), 2), n)
    if kind == 2:  # a coarse grid including 0 and 1
        return rng.choice([0.0, 0.25, 0.5, 0.75, 1.0], n)
    if kind == 3:
        return rng.choice([0.0, 1.0], n)
    if kind == 4:  # unsure robots: often everybody willing
        return rng.uniform(0.0, 0.2, n)
    return rng.uniform(0.8, 1.0, n)  # sure robots: often nobody willing


def random_schedule(rng, n):
    if rng.random() < 0.5:
        return LinearHumanCost(-float(rng.choice([0.5, 1.5, 3.0, 10.0])))
    start = -rng.uniform(0.0, 5.0) if rng.random() < 0.7 else 0.0
    return TabularHumanCost(start - np.cumsum(rng.uniform(0.05, 12.0, n)))


def random_instance(rng, family, n_min, n_max):
    n = int(rng.integers(n_min, n_max + 1))
    model = model_of(family, rng)
    c_w = -float(rng.choice([5.0, 30.0, 60.0]))
    return random_p(rng, n), model, random_schedule(rng, n), c_w


def raw_optimum(e):
    """``G`` of the raw assignment, before any tie handling."""
    n = e.shape[0]
    slots = assign_optimal(e)
    kept = np.flatnonzero(slots < n)
    return float(e[kept, slots[kept]].sum())


def value(e, line):
    line = np.asarray(line, dtype=np.int64)
    return float(e[line, np.arange(line.size)].sum()) if line.size else 0.0


def keys(p, line):
    return [(float(p[r]), int(r)) for r in line]


def is_lambda(values):
    """Non-decreasing, then non-increasing."""
    steps = np.sign(np.diff(values))
    steps = steps[steps != 0]
    return not (np.diff(steps) > 0).any()


@pytest.mark.parametrize("family", FAMILIES)
def test_sorted_equals_optimal_on_1000_short_lines(family):
    """N = 1..12: same G as the solver (raw and after ties) and, here, the same line."""
    rng = np.random.default_rng({"ev": 101, "yg": 202, "inv_s": 303}[family])
    for _ in range(1000):
        p, model, sched, c_w = random_instance(rng, family, 1, 12)
        e = net_advantage_matrix(p, model, sched, c_w)
        best = raw_optimum(e)
        tol = 1e-9 * max(abs(best), 1e-12)
        assert abs(value(e, _sorted_line(e, p)) - best) <= tol
        opt = order_from_matrix(e, p, "optimal")
        srt = order_from_matrix(e, p, "sorted")
        assert abs(srt.value - opt.value) <= tol
        assert srt.line.tolist() == opt.line.tolist()
        assert srt.rejected.tolist() == opt.rejected.tolist()


@pytest.mark.parametrize("family", FAMILIES)
def test_structure_is_exact_on_long_lines(family):
    """N = 13..200: the structural line reaches the assignment solver's G."""
    rng = np.random.default_rng({"ev": 11, "yg": 22, "inv_s": 33}[family])
    for _ in range(100):
        p, model, sched, c_w = random_instance(rng, family, 13, 200)
        e = net_advantage_matrix(p, model, sched, c_w)
        best = raw_optimum(e)
        got = value(e, _sorted_line(e, p))
        assert abs(got - best) <= 1e-9 * max(abs(best), 1e-12)


def test_solver_keeps_the_lowest_p_in_a_lambda_shaped_line():
    """Distinct p, strictly increasing w: the raw assignment optimum has the structure.

    It keeps the ``M`` lowest ``p``; along the line ``p`` falls with the distance
    ``|c_H(n) - c_w / 2|`` (so it rises up to the position nearest ``c_w / 2``, then falls).
    """
    rng = np.random.default_rng(44)
    peaks = 0
    for _ in range(300):
        n = int(rng.integers(3, 40))
        p = rng.uniform(0.0, 0.6, n)
        model = inverse_s(rng)
        sched = random_schedule(rng, n)
        c_w = -float(rng.choice([5.0, 30.0, 60.0]))
        e = net_advantage_matrix(p, model, sched, c_w)
        slots = assign_optimal(e)
        kept = np.flatnonzero(slots < n)
        line = kept[np.argsort(slots[kept])]
        m = line.size
        assert slots[line].tolist() == list(range(m))  # positions 1..M
        assert sorted(line.tolist()) == sorted(np.argsort(p)[:m].tolist())
        assert is_lambda(p[line])
        dist = np.abs(np.asarray(sched.values(m)) - c_w / 2)
        farther = dist[:, None] > dist[None, :] + 1e-9
        assert not (farther & (p[line][:, None] > p[line][None, :])).any()
        peaks += int(m >= 3 and 0 < np.argmax(p[line]) < m - 1)
    assert peaks > 20  # the threshold falls inside the line often, not only at its end


def test_pinned_lambda_line():
    """c_H(n) = -3 n, c_w = -30: threshold at n = 5 (c_H = c_w / 2); D_n is symmetric about it."""
    p = np.array([0.07, 0.06, 0.05, 0.04, 0.03, 0.02, 0.01])
    res = order_line(p, INV_S, -3, -30, "sorted")
    opt = order_line(p, INV_S, -3, -30, "optimal")
    assert res.line.tolist() == opt.line.tolist() == [6, 5, 4, 2, 0, 1, 3]
    assert res.value == pytest.approx(opt.value, rel=1e-12)
    # |c_H(n) + 15| = 12 9 6 3 0 3 6: equal distances (positions 3 and 7, 4 and 6) have equal
    # D_n and put the lower p first; the two branches interleave, 0.04 stands last.
    assert p[res.line].tolist() == [0.01, 0.02, 0.03, 0.05, 0.07, 0.06, 0.04]


def literal_split_best(e, p):
    """Best line over M and t of: lowest t ascending, then the next M - t descending."""
    order = np.lexsort((np.arange(p.size), p))
    best = 0.0
    for m in range(1, p.size + 1):
        kept = order[:m]
        for t in range(m + 1):
            best = max(best, value(e, np.concatenate([kept[:t], kept[t:][::-1]])))
    return best


def ascending_best(e, p):
    order = np.lexsort((np.arange(p.size), p))
    return max(value(e, order[:m]) for m in range(p.size + 1))


@pytest.mark.parametrize(
    ("model", "sched", "c_w", "p", "line", "g_opt", "g_literal"),
    [
        # c_H = -1.5 n, c_w = -5: |c_H(n) + 2.5| = 1, 0.5, 2, so D_2 < D_1 < D_3.
        (INV_S, -1.5, -5.0, [0.0, 0.001, 0.01], [1, 2, 0], 1.8252292, 1.8227503),
        # |c_H(n) + 30| = 10, 4, 16: the least sure robot belongs at the end.
        (YG, [-20.0, -26.0, -46.0], -60.0, [0.0, 0.1, 0.4], [1, 2, 0], 5.2802902, 5.2511763),
        # The pinned Λ line above: the best split is [0.01 .. 0.05, 0.07, 0.06].
        (
            INV_S,
            -3.0,
            -30.0,
            [0.07, 0.06, 0.05, 0.04, 0.03, 0.02, 0.01],
            [6, 5, 4, 2, 0, 1, 3],
            5.9628458,
            5.9626472,
        ),
    ],
)
def test_counter_example_literal_split(model, sched, c_w, p, line, g_opt, g_literal):
    """'Ascending up to t, descending after' over the sorted p is strictly worse."""
    p = np.asarray(p)
    e = net_advantage_matrix(p, model, sched, c_w)
    opt = order_line(p, model, sched, c_w, "optimal")
    srt = order_line(p, model, sched, c_w, "sorted")
    assert opt.line.tolist() == srt.line.tolist() == line
    assert opt.value == pytest.approx(g_opt, abs=1e-6)
    assert literal_split_best(e, p) == pytest.approx(g_literal, abs=1e-6)
    assert literal_split_best(e, p) < opt.value - 1e-4


@pytest.mark.parametrize(
    ("model", "sched", "c_w", "p", "line"),
    [
        (INV_S, [-18.0, -24.0], -30.0, [0.0, 0.05], [1, 0]),  # both beyond c_w / 2 = -15
        (YG, -1.5, -5.0, [0.0, 0.0, 0.2], [0, 2, 1]),  # D_2 < D_1 < D_3
    ],
)
def test_counter_example_plain_ascending_sort(model, sched, c_w, p, line):
    p = np.asarray(p)
    e = net_advantage_matrix(p, model, sched, c_w)
    srt = order_line(p, model, sched, c_w, "sorted")
    assert srt.line.tolist() == order_line(p, model, sched, c_w, "optimal").line.tolist() == line
    assert ascending_best(e, p) < srt.value - 1e-2


def test_counter_example_keeping_the_surest_robots():
    # EV, c_H = -10 n, c_w = -30: e = 17, 7 (p = 0.1) and 5, -5 (p = 0.5); one robot is served.
    p = np.array([0.5, 0.1])
    res = order_line(p, EV, -10, -30, "sorted")
    assert res.line.tolist() == [1] and res.value == pytest.approx(17.0)
    e = net_advantage_matrix(p, EV, -10, -30)
    assert e[0, 0] == pytest.approx(5.0)


def test_ties_where_the_pairwise_canonicalisation_stops_short():
    """Equal p and mirror positions (c_H = -10 n, c_w = -60: D_1 = D_5, D_2 = D_4).

    ``"sorted"`` spends the equal-G freedom class by class and returns the line with the
    smallest keys from position 1; ``"optimal"``'s pairwise swaps stop at ``[2, 6, 0, 1, 3]``
    (same G), which needs a three-robot exchange to improve.
    """
    p = np.array([0.31, 0.31, 0.18, 0.18, 0.31, 0.31, 0.18, 0.79, 0.31, 0.79, 0.31])
    srt = order_line(p, YG, -10, -60, "sorted")
    opt = order_line(p, YG, -10, -60, "optimal")
    assert srt.line.tolist() == [2, 3, 0, 1, 6]
    assert srt.value == pytest.approx(opt.value, rel=1e-12)
    assert keys(p, srt.line) <= keys(p, opt.line)


@pytest.mark.parametrize("model", [EV, YG, INV_S], ids=FAMILIES)
@pytest.mark.parametrize(
    "p",
    [
        [],
        [1.0, 1.0, 1.0],  # nobody willing
        [0.0] * 6,  # everybody willing at every position
        [0.0, 1.0, 0.0, 1.0, 0.5],
        [0.3, 0.3, 0.3, 0.3],
        [0.05, 0.1, 0.15, 0.2, 0.25, 0.3],
    ],
)
def test_edge_cases_match_optimal_and_brute_force(model, p):
    for sched in (-0.5, -1.5, -3.0, -10.0):
        for c_w in (-5.0, -30.0, -60.0):
            srt = order_line(p, model, sched, c_w, "sorted")
            bf = order_line(p, model, sched, c_w, "brute_force")
            opt = order_line(p, model, sched, c_w, "optimal")
            assert srt.line.tolist() == opt.line.tolist() == bf.line.tolist()
            assert srt.value == pytest.approx(bf.value, rel=1e-9, abs=1e-12)


def test_everybody_willing_keeps_everybody():
    res = order_line([0.0] * 6, INV_S, -0.5, -30, "sorted")
    assert res.line.tolist() == list(range(6))


def test_sorted_refuses_models_without_the_structure():
    class Custom(DecisionModel):
        def _net_advantage(self, p, c_h, c_w, c_range):
            return c_h - (1.0 - p) ** 2 * c_w

    with pytest.raises(ValueError, match=r"^model = .*'sorted'"):
        order_line([0.2, 0.5], Custom(), -1.5, -30, "sorted")
    assert order_line([0.2, 0.5], Custom(), -1.5, -30, "optimal").length == 2


@pytest.mark.parametrize("method", ["optimal", "sorted"])
def test_large_unreachable_entries_do_not_blur_ties(method):
    p = np.linspace(0.0, 0.6, 200)
    e = net_advantage_matrix(p, YG, -1.5, -30)  # max |e| ~ 1e10 at position 200
    res = order_line(p, YG, -1.5, -30, method)
    # Ties scaled by every position would give 36.93 against the optimum's 40.98.
    assert res.value == pytest.approx(raw_optimum(e), rel=1e-9)
