"""Layer 2: the station's orderings (docs/model.md section 5)."""

import numpy as np
import pytest

from regret_search_env.core.metrics import numpy_sum
from regret_search_env.decision import (
    DEFAULT_PRESET,
    ExpectedValueModel,
    LinearHumanCost,
    RegretModel,
    TabularHumanCost,
)
from regret_search_env.station import (
    METHODS,
    api,
    assign_optimal,
    kernels,
    net_advantage_matrix,
    order_from_matrix,
    order_line,
    orderings,
)
from regret_search_env.station import ties as tie_rule

EV = ExpectedValueModel()
YG = RegretModel.preset("yg")
# An inverse-S regret model in the literature's ranges, to exercise non-separable structure.
INV_S = RegretModel(alpha1=0.6, alpha2=1.8, alpha3=0.4, beta1=1.0, beta2=0.6)
MODELS = [EV, YG, INV_S]


def random_instance(rng):
    n = int(rng.integers(1, 8))
    p = rng.uniform(0.0, 1.0, n)
    if rng.random() < 0.3:  # duplicated probabilities: exact ties
        p = rng.choice(np.round(rng.uniform(0.2, 1.0, 3), 2), n)
    slope = -float(rng.choice([0.5, 1.5, 3.0, 10.0]))
    if rng.random() < 0.3:
        sched = TabularHumanCost(-np.cumsum(rng.uniform(0.2, 8.0, n)))
    else:
        sched = LinearHumanCost(slope)
    c_w = -float(rng.choice([5.0, 30.0, 60.0]))
    return p, sched, c_w


def test_five_robot_case_is_pinned():
    """docs/model.md section 5: EV, c_w = -30, c_H(n) = -10 n, five robots at p = 0.1: two served.

    The paper's literal loop ends at M = 3 and serves nobody; the repaired rule keeps two.
    """
    for method in METHODS:
        res = order_line([0.1] * 5, EV, -10, -30, method)
        assert res.length == 2, method
        assert res.value == pytest.approx(17.0 + 7.0)
        assert sorted(res.rejected.tolist() + res.line.tolist()) == [0, 1, 2, 3, 4]
    # The literal tie rule of step 3: position 2 is filled first and robot 0 wins the tie.
    assert order_line([0.1] * 5, EV, -10, -30, "paper").line.tolist() == [1, 0]
    # Our documented rule for exact methods: lower (p, index) stands earlier.
    assert order_line([0.1] * 5, EV, -10, -30, "optimal").line.tolist() == [0, 1]


@pytest.mark.parametrize("model", [EV, INV_S], ids=["ev", "regret"])
def test_optimal_equals_brute_force_on_1000_instances(model):
    rng = np.random.default_rng(12345)
    same_line = 0
    for _ in range(1000):
        p, sched, c_w = random_instance(rng)
        opt = order_line(p, model, sched, c_w, "optimal")
        bf = order_line(p, model, sched, c_w, "brute_force")
        paper = order_line(p, model, sched, c_w, "paper")
        scale = max(1.0, abs(bf.value))
        assert opt.value == pytest.approx(bf.value, rel=1e-9, abs=1e-9 * scale)
        assert paper.value <= opt.value + 1e-9 * scale
        # Every kept robot gains from its place, and the line has positions 1..M.
        e = net_advantage_matrix(p, model, sched, c_w)
        assert (e[opt.line, np.arange(opt.length)] > 0).all()
        same_line += opt.line.tolist() == bf.line.tolist()
    # Both exact methods follow the same documented tie rule.
    assert same_line == 1000


def test_yg_optimal_equals_brute_force():
    rng = np.random.default_rng(7)
    for _ in range(300):
        p, sched, c_w = random_instance(rng)
        opt = order_line(p, YG, sched, c_w, "optimal")
        bf = order_line(p, YG, sched, c_w, "brute_force")
        assert opt.value == pytest.approx(bf.value, rel=1e-9, abs=1e-9)
        assert opt.line.tolist() == bf.line.tolist()


def test_raw_assignment_occupies_positions_one_to_m():
    """By Theorem 1 the assignment solver's optimum has no gaps (checked before compaction)."""
    rng = np.random.default_rng(3)
    for model in MODELS:
        for _ in range(300):
            n = int(rng.integers(1, 40))
            p = rng.uniform(0.0, 1.0, n)
            e = net_advantage_matrix(p, model, -float(rng.uniform(0.5, 10)), -30.0)
            slots = assign_optimal(e)
            used = np.sort(slots[(slots < n) & (e[np.arange(n), np.minimum(slots, n - 1)] > 0)])
            assert used.tolist() == list(range(used.size))


def test_paper_and_optimal_on_large_lines():
    rng = np.random.default_rng(11)
    for model in MODELS:
        p = rng.uniform(0.2, 1.0, 200)
        opt = order_line(p, model, -0.2, -30, "optimal")
        paper = order_line(p, model, -0.2, -30, "paper")
        assert paper.value <= opt.value + 1e-9 * abs(opt.value)
        assert opt.length > 0


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("model", MODELS, ids=["ev", "yg", "inv_s"])
def test_methods_are_deterministic(method, model):
    rng = np.random.default_rng(5)
    for _ in range(20):
        p, sched, c_w = random_instance(rng)
        a = order_line(p, model, sched, c_w, method)
        b = order_line(p.copy(), model, sched, c_w, method)
        assert a.line.tolist() == b.line.tolist() and a.value == b.value


def test_ties_break_by_lower_p_then_lower_index():
    # Keep step: three robots willing, only two kept; equal values -> lower index kept.
    res = order_line([0.5, 0.5, 0.5], EV, -10, -30, "paper")  # e(n) = 15 - 10 n
    assert res.line.size == 1 and res.line.tolist() == [0]
    # EV with distinct p: the exact methods serve the least sure robot first.
    res = order_line([0.4, 0.1, 0.3], EV, -1.0, -30, "optimal")
    assert res.line.tolist() == [1, 2, 0]
    res = order_line([0.4, 0.1, 0.3], EV, -1.0, -30, "brute_force")
    assert res.line.tolist() == [1, 2, 0]


def test_paper_step_three_uses_marginal_loss():
    """Step 3: from the back, place the robot that loses least by standing later."""
    p = np.array([0.2, 0.6, 0.9])
    res = order_line(p, INV_S, -1.5, -30, "paper")
    e = net_advantage_matrix(p, INV_S, -1.5, -30)
    m = res.length
    remaining = list(res.line)
    for pos in range(m, 0, -1):
        nxt = e[remaining, pos] if pos < m else np.zeros(len(remaining))
        diff = nxt - e[remaining, pos - 1]
        assert remaining[int(np.argmax(diff))] == res.line[pos - 1]
        remaining.remove(res.line[pos - 1])


def test_fifo_keeps_arrival_order_and_rejects_by_own_model():
    # e(n) = -10 n + 30 (1 - p): p = 0.1 -> 17, 7, -3; p = 0.9 -> -7 ...
    res = order_line([0.1, 0.9, 0.1, 0.1], EV, -10, -30, "fifo")
    assert res.line.tolist() == [0, 2]
    assert res.rejected.tolist() == [1, 3]
    assert res.value == pytest.approx(17 + 7)


def test_empty_line():
    for method in METHODS:
        res = order_line([], YG, -1.5, -30, method)
        assert res.length == 0 and res.value == 0.0


def test_nobody_willing():
    for method in METHODS:
        res = order_line([1.0, 1.0], EV, -1.5, -30, method)
        assert res.length == 0 and res.rejected.tolist() == [0, 1]


def test_callable_schedule():
    a = order_line([0.2, 0.3, 0.6], YG, lambda n: -1.5 * n, -30, "optimal")
    b = order_line([0.2, 0.3, 0.6], YG, -1.5, -30, "optimal")
    assert a == b


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"method": "greedy"}, r"^method = 'greedy' .*'paper'"),
        ({"p": [0.5, 1.2]}, r"^p = .*\[0, 1\]"),
        ({"c_w": 0.0}, r"^c_w = 0.0 .*\(-inf, 0\)"),
        ({"c_range": -1.0}, r"^c_range = -1.0"),
        ({"human_cost": [-1.0, -1.0, -2.0]}, r"^human_cost = .*strictly decreasing"),
        ({"human_cost": lambda n: 0.0 * n - 1.0}, r"^human_cost = .*strictly decreasing"),
        ({"human_cost": [-1.0, -2.0]}, r"^number of line positions = 3 .*at most 2"),
        ({"human_cost": 1.5}, r"^human_cost slope = 1.5"),
        ({"model": "regret"}, r"^model = 'regret'"),
        ({"p": [0.5] * 9, "method": "brute_force"}, r"^len\(p\) = 9 .*at most 8"),
    ],
)
def test_invalid_arguments_are_named(kwargs, pattern):
    args = {"p": [0.2, 0.5, 0.7], "model": YG, "human_cost": -1.5, "c_w": -30.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=pattern):
        order_line(**args)


def test_compiled_and_numpy_tie_passes_agree(monkeypatch):
    """The compiled tie pass equals its numpy reference, line for line (numpy "optimal")."""
    monkeypatch.setattr(orderings, "COMPILED_LINE", 0)  # both on the numpy "optimal" path
    rng = np.random.default_rng(99)
    cases = []
    for _ in range(400):
        p, sched, c_w = random_instance(rng)
        for model in MODELS:
            cases.append((p, model, sched, c_w))
    compiled = [order_line(p, m, s, c, "optimal") for p, m, s, c in cases]
    monkeypatch.setattr(orderings, "canonical_ties_kernel", None)
    reference = [order_line(p, m, s, c, "optimal") for p, m, s, c in cases]
    assert compiled == reference


def has_ties(e, line, rejected, tol):
    """Whether a swap of two kept robots, or of a kept and a rejected one, keeps ``G``."""
    m = line.size
    cross = e[line, :m]  # cross[i, j] = e[line[i], j]
    diag = cross.diagonal()
    swap = cross.T + cross - diag[:, None] - diag[None, :]
    if np.count_nonzero(np.abs(swap) <= tol) > m:  # the diagonal is always 0
        return True
    return bool(rejected.size) and bool((np.abs(e[rejected, :m] - diag) <= tol).any())


needs_numba = pytest.mark.skipif(
    kernels.optimal_prepare_kernel is None, reason="numba is not installed"
)


def compiled_and_reference(e, p):
    """``"optimal"`` from ``e`` on the compiled path and on the numpy reference path."""
    assert orderings.order_optimal_compiled(e, p) is not None  # the compiled path applies
    compiled = order_from_matrix(e, p, "optimal")
    reference = api.line_order(e, p.size, orderings.order_optimal(e, p), "optimal")
    return compiled, reference


def assert_bit_identical(compiled, reference):
    """Same line, same rejected robots, the same float ``G`` (not merely close)."""
    assert compiled.line.dtype == reference.line.dtype == np.int64
    assert compiled.rejected.dtype == reference.rejected.dtype == np.int64
    assert compiled.line.tolist() == reference.line.tolist()
    assert compiled.rejected.tolist() == reference.rejected.tolist()
    assert compiled.value == reference.value  # bit for bit (both are sums of the same terms)
    assert type(compiled.value) is type(reference.value) is float


@needs_numba
def test_compiled_optimal_equals_reference_bit_for_bit():
    """The compiled short-line "optimal" path returns exactly what the numpy path returns.

    Random lines of 1..12 robots (and some up to the compiled path's bound), with exact
    ties (duplicated p, the EV model, the yg preset's saturated weight, c_H = -10 n with
    c_w = -30), lines where nobody is willing, and matrices narrower or wider than N.
    """
    rng = np.random.default_rng(2024)
    models = [*MODELS, RegretModel.preset(DEFAULT_PRESET)]
    checked = ties = empty = long_lines = 0
    for trial in range(3000):
        n = int(rng.integers(1, 13)) if trial % 10 else int(rng.integers(13, 65))
        p = rng.uniform(0.0, 1.0, n)
        kind = rng.random()
        if kind < 0.3:  # duplicated probabilities: exact ties
            p = rng.choice(np.round(rng.uniform(0.2, 1.0, 3), 2), n)
        elif kind < 0.4:  # yg saturates w below p ~ 0.3: equal rows
            p = rng.uniform(0.0, 0.3, n)
        model = models[trial % len(models)]
        if trial % 7 == 0:  # mirrored cost differences: e(1) - e(2) independent of w
            sched, c_w = LinearHumanCost(-10.0), -30.0
        elif trial % 7 == 1:  # nobody (or almost nobody) willing
            sched, c_w = LinearHumanCost(-float(rng.choice([40.0, 200.0]))), -30.0
        elif trial % 7 == 2:
            sched = TabularHumanCost(-np.cumsum(rng.uniform(0.2, 8.0, n + 3)))
            c_w = -float(rng.choice([5.0, 30.0, 60.0]))
        else:
            slope = float(rng.choice([0.05, 0.5, 1.5, 3.0, 10.0]))
            sched, c_w = LinearHumanCost(-slope), -float(rng.choice([5.0, 30.0, 60.0]))
        width = n
        if trial % 5 == 0:  # fewer (or more) positions than robots
            width = int(rng.integers(1, n + 3))
        e = net_advantage_matrix(p, model, sched, c_w, n_positions=width)
        compiled, reference = compiled_and_reference(e, p)
        assert_bit_identical(compiled, reference)
        checked += 1
        empty += compiled.length == 0
        long_lines += compiled.length >= 8
        tol = tie_rule.usable_tolerance(e)
        line = compiled.line
        ties += compiled.length > 0 and has_ties(e, line, compiled.rejected, tol)
    assert checked == 3000
    # The draws exercise what they claim to: empty lines, long sums, real ties.
    assert empty > 100 and long_lines > 100 and ties > 300


@needs_numba
@pytest.mark.parametrize("method", ["paper", "fifo"])
def test_compiled_paper_and_fifo_equal_their_numpy_references(method):
    """order_from_matrix's compiled "paper"/"fifo" against orderings.order_paper/order_fifo.

    Random lines with exact ties (duplicated p, the EV model, yg's saturated weight, rounded
    matrices), matrices narrower and wider than N; non-finite entries take the numpy path.
    """
    rng = np.random.default_rng(77)
    models = [*MODELS, RegretModel.preset(DEFAULT_PRESET)]
    shortened = 0
    for trial in range(2000):
        n = int(rng.integers(1, 14))
        p = rng.uniform(0.0, 1.0, n)
        if trial % 3 == 0:
            p = rng.choice(np.round(rng.uniform(0.0, 1.0, 3), 2), n)
        if trial % 4 == 0:  # a rounded matrix: many exact ties of values and differences
            e = np.round(rng.normal(0.5, 1.0, (n, int(rng.integers(1, n + 3)))), 1)
            e = -np.sort(-e, axis=1)  # rows decrease (Theorem 1)
        else:
            slope = float(rng.choice([0.05, 0.5, 1.5, 3.0, 10.0]))
            width = n if trial % 5 else int(rng.integers(1, n + 3))
            e = net_advantage_matrix(p, models[trial % 4], -slope, -30.0, n_positions=width)
        assert orderings.order_compiled(e, p, method) is not None  # the compiled path applies
        got = order_from_matrix(e, p, method)
        line = orderings.order_paper(e, p) if method == "paper" else orderings.order_fifo(e)
        assert got == api.line_order(e, n, line, method)
        shortened += got.length < n
    assert shortened > 300
    bad = np.array([[np.nan, 1.0, -np.inf], [2.0, 1.0, np.inf], [np.inf, -1.0, 0.0]])
    keys = np.array([0.1, np.nan, 0.2])
    if method == "paper":  # non-finite values: the numpy reference serves
        assert orderings.order_compiled(bad, np.array([0.1, 0.2, 0.3]), method) is None
        assert orderings.order_compiled(bad[:, 1:2], keys, method) is None
    else:  # fifo compares e > 0 only, as numpy does, whatever the values
        assert orderings.order_compiled(bad, keys, method) == orderings.order_fifo(bad)
    assert order_from_matrix(bad, keys, method).line.tolist() == (
        orderings.order_paper(bad, keys) if method == "paper" else orderings.order_fifo(bad)
    )


@needs_numba
def test_compiled_optimal_on_handmade_ties():
    """Equal rows, a robot tied with a rejected one, ties within rounding, one robot."""
    cases = [
        (np.array([[5.0, 3.0, 1.0]] * 3), np.array([0.5, 0.5, 0.5])),
        (np.array([[5.0, 3.0, 1.0]] * 3), np.array([0.7, 0.2, 0.5])),
        (np.array([[4.0, 1.0], [4.0, -1.0], [2.0, 0.5]]), np.array([0.3, 0.1, 0.2])),
        (np.array([[1.0, -1.0], [1.0 + 1e-14, -1.0]]), np.array([0.4, 0.2])),
        (np.array([[0.0, -1.0], [-2.0, -3.0]]), np.array([0.4, 0.2])),
        (np.array([[2.0]]), np.array([0.9])),
        (np.array([[-2.0]]), np.array([0.9])),
    ]
    for e, p in cases:
        assert_bit_identical(*compiled_and_reference(e, p))


@needs_numba
def test_compiled_line_sum_rounds_as_numpy():
    """G of the compiled path is numpy's pairwise sum, bit for bit, up to 128 terms.

    So is core.metrics.numpy_sum, its twin on Python lists.
    """
    rng = np.random.default_rng(5)
    for _ in range(3000):
        m = int(rng.integers(0, orderings.COMPILED_LINE + 1))
        terms = rng.standard_normal(m) * 10.0 ** rng.integers(-8, 14, m)  # cancellations
        e = np.zeros((m, m))
        line = rng.permutation(m).astype(np.int64)
        e[line, np.arange(m)] = terms
        expected = float(e[line, np.arange(m)].sum()) if m else 0.0
        assert kernels.line_sum_kernel(e, line, m) == expected
        assert numpy_sum(e[line, np.arange(m)].tolist()) == expected  # the Python twin
    assert orderings.COMPILED_LINE <= 128


@needs_numba
def test_compiled_optimal_steps_aside():
    """Long lines, non-float64 input and non-finite entries take the numpy path."""
    rng = np.random.default_rng(8)
    n = orderings.COMPILED_LINE + 1
    p = rng.uniform(0.0, 1.0, n)
    e = net_advantage_matrix(p, YG, -0.2, -30.0)
    assert orderings.order_optimal_compiled(e, p) is None
    p = rng.uniform(0.0, 1.0, 4)
    e = net_advantage_matrix(p, YG, -1.5, -30.0)
    assert orderings.order_optimal_compiled(e.astype(np.float32), p) is None
    bad = e.copy()
    bad[2, 3] = np.inf
    assert orderings.order_optimal_compiled(bad, p) is None
    assert orderings.order_optimal_compiled(e, np.array([0.1, np.nan, 0.3, 0.4])) is None
    assert orderings.order_optimal_compiled(e, p) is not None
