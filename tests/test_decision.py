"""Layer 1: the Q and w functions, the two models, the human-cost schedules."""

import re
import warnings

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from regret_search_env.decision import (
    PRESETS,
    ExpectedValueModel,
    LinearHumanCost,
    RegretModel,
    TabularHumanCost,
    as_human_cost,
    probability_weight,
    regret_q,
)

pos = st.floats(min_value=1e-3, max_value=20.0)
alphas = st.tuples(pos, st.floats(0.05, 10.0), pos)
betas = st.tuples(st.floats(0.05, 5.0), st.floats(0.2, 6.0))


@st.composite
def gammas(draw):
    g1 = draw(st.floats(0.05, 1.0))
    g0 = draw(st.floats(0.0, 1.0 - g1))
    return g0, g1


@st.composite
def regret_models(draw):
    a1, a2, a3 = draw(alphas)
    b1, b2 = draw(betas)
    g0, g1 = draw(gammas())
    return RegretModel(a1, a2, a3, b1, b2, g0, g1)


models = st.one_of(regret_models(), st.just(ExpectedValueModel()))


# -- Q ----------------------------------------------------------------------------------------
@given(alphas, st.floats(-3.0, 3.0))
def test_q_is_odd(a, d):
    assert regret_q(-d, *a) == pytest.approx(-regret_q(d, *a), rel=1e-12, abs=1e-300)


@given(alphas, st.floats(-3.0, 3.0), st.floats(1e-3, 2.0))
def test_q_is_strictly_increasing(a, d, step):
    assert regret_q(d + step, *a) > regret_q(d, *a)


def test_q_matches_formula_and_yg_preset():
    d = np.linspace(-2, 2, 9)
    assert np.allclose(
        regret_q(d, 1.305, 2.388, 8.541e-9), 8.541e-9 * d + 1.305 * np.sinh(2.388 * d)
    )
    m = RegretModel.preset("yg")
    assert np.allclose(m.Q(d), 8.541e-9 * d + 1.305 * np.sinh(2.388 * d))


# -- w ----------------------------------------------------------------------------------------
@given(betas, gammas(), st.lists(st.floats(0.0, 1.0), min_size=2, max_size=30))
def test_w_in_range_and_non_decreasing(b, g, ps):
    p = np.sort(np.asarray(ps))
    w = probability_weight(p, *b, *g)
    assert ((w >= 0) & (w <= 1)).all()
    assert (np.diff(w) >= 0).all()


@given(betas, gammas(), st.floats(0.02, 0.97), st.floats(0.005, 0.02))
def test_w_strictly_increasing_inside(b, g, p, step):
    w0, w1 = probability_weight([p, p + step], *b, *g)
    assume(w0 > g[0] + 1e-9 and w1 < g[0] + g[1] - 1e-9)  # away from floating-point saturation
    assert w1 > w0


@given(betas, gammas())
def test_w_endpoints(b, g):
    assert probability_weight(0.0, *b, *g) == 0.0
    assert probability_weight(1.0, *b, *g) == 1.0


def test_w_matches_formula_and_prelec_default():
    p = np.array([0.01, 0.3, 0.7, 0.99])
    expect = 0.0575 + 0.8853 * np.exp(-3.26 * (-np.log(p)) ** 5.215)
    assert np.allclose(RegretModel.preset("yg").w(p), expect)
    assert np.allclose(probability_weight(p, 1.0, 0.65), np.exp(-((-np.log(p)) ** 0.65)))


# -- the models -------------------------------------------------------------------------------
def test_expected_value_formula():
    ev = ExpectedValueModel()
    p = np.array([0.0, 0.5, 0.9, 1.0])
    assert np.allclose(ev.net_advantage(p, -1.5, -30), -1.5 + (1 - p) * 30)
    assert ev.prefers_human(0.9, -3.0, -30) == np.False_  # e = 0: a tie is R
    assert ev.prefers_human(0.9, -2.9, -30)


def test_regret_formula():
    m = RegretModel(1.0, 2.0, 0.5, 1.0, 0.7)
    p, ch, cw, cr = 0.8, -3.0, -30.0, 25.0
    w = np.exp(-((-np.log(p)) ** 0.7))

    def q(x):
        return np.sinh(2 * x) + 0.5 * x

    expect = w * q(ch / cr) + (1 - w) * q((ch - cw) / cr)
    assert m.net_advantage(p, ch, cw, cr) == pytest.approx(expect)
    # c_range defaults to |c_w|
    assert m.net_advantage(p, ch, cw) == pytest.approx(m.net_advantage(p, ch, cw, 30.0))


def test_net_advantage_broadcasts():
    m = RegretModel.preset("yg")
    p = np.linspace(0, 1, 7)[:, None]
    ch = -1.5 * np.arange(1, 5)[None, :]
    e = m.net_advantage(p, ch, -30)
    assert e.shape == (7, 4)
    assert e[3, 2] == pytest.approx(m.net_advantage(p[3, 0], ch[0, 2], -30))


@given(models, st.floats(0.0, 1.0), st.floats(-100, -0.01), st.floats(1e-3, 5), st.floats(-200, -1))
def test_theorem_1_increasing_in_human_cost(model, p, ch, step, cw):
    """Theorem 1: e(n) is strictly increasing in c_H(n)."""
    lo = model.net_advantage(p, ch - step, cw)
    hi = model.net_advantage(p, ch, cw)
    assume(np.isfinite(hi) and abs(hi) < 1e80)  # below Q's saturation
    assert hi > lo


@given(
    models,
    st.lists(st.floats(0.0, 1.0), min_size=1, max_size=8),
    st.lists(st.floats(0.05, 10.0), min_size=2, max_size=10),
    st.floats(-100, -1),
)
def test_theorem_1_decreasing_in_position_for_any_schedule(model, ps, steps, cw):
    """For any strictly decreasing schedule, e(n) is strictly decreasing in n."""
    table = -np.cumsum(steps)
    sched = TabularHumanCost(table)
    e = model.net_advantage(np.asarray(ps)[:, None], sched.values(len(table))[None, :], cw)
    assume(np.abs(e).max() < 1e80)
    assert (np.diff(e, axis=1) < 0).all()


EXTREME_P = np.array([0.0, 1e-300, 1e-12, 0.5, 1 - 1e-12, 1.0])
EXTREME_C = np.array([-1e-300, -1e-12, -1.0, -1e12, -1e300])


@pytest.mark.parametrize(
    "model", [RegretModel.preset("yg"), ExpectedValueModel(), RegretModel(1.0, 1e4, 1.0, 0.5, 0.5)]
)
def test_no_nan_and_no_warning_for_extreme_inputs(model):
    p = EXTREME_P[:, None, None, None]
    ch = EXTREME_C[None, :, None, None]
    cw = EXTREME_C[None, None, :, None]
    cr = np.abs(EXTREME_C)[None, None, None, :]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        e = model.net_advantage(p, ch, cw, cr)
        e_default = model.net_advantage(p, ch, cw)
    assert np.isfinite(e).all() and np.isfinite(e_default).all()


def test_q_saturates_for_huge_arguments():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = np.array([-1e4, -1.0, 0.0, 1.0, 1e4, 1e300])
        q = regret_q(d, 1.0, 1.0, 1.0)
        big = regret_q(np.array([1e4]), 1.0, 1e4, 1.0)  # alpha2 * D = 1e8
    assert np.isfinite(q).all() and np.isfinite(big).all()
    assert (np.diff(q) > 0).all()
    assert regret_q(-1e4, 1.0, 1.0, 1.0) == -regret_q(1e4, 1.0, 1.0, 1.0)


# -- validation -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"alpha1": 0.0}, "alpha1"),
        ({"alpha2": -1.0}, "alpha2"),
        ({"alpha3": float("nan")}, "alpha3"),
        ({"beta1": 0.0}, "beta1"),
        ({"beta2": float("inf")}, "beta2"),
        ({"gamma0": -0.1}, "gamma0"),
        ({"gamma1": 0.0}, "gamma1"),
        ({"gamma0": 0.5, "gamma1": 0.6}, "gamma0 + gamma1"),
    ],
)
def test_invalid_regret_parameters_are_named(kwargs, name):
    base = {"alpha1": 1.0, "alpha2": 1.0, "alpha3": 1.0, "beta1": 1.0, "beta2": 0.5}
    with pytest.raises(ValueError, match="^" + re.escape(name) + " = .* expected"):
        RegretModel(**{**base, **kwargs})


@pytest.mark.parametrize(
    ("args", "name"),
    [
        ((1.5, -1.0, -30.0), "p"),
        ((np.nan, -1.0, -30.0), "p"),
        ((0.5, 1.0, -30.0), "c_h"),
        ((0.5, -1.0, 0.0), "c_w"),
        ((0.5, -1.0, np.inf), "c_w"),
        ((0.5, -1.0, -30.0, 0.0), "c_range"),
    ],
)
def test_invalid_costs_are_named(args, name):
    for model in (RegretModel.preset("yg"), ExpectedValueModel()):
        with pytest.raises(ValueError, match=rf"^{name} = .*expected"):
            model.net_advantage(*args)


def test_q_and_w_functions_validate_their_parameters():
    with pytest.raises(ValueError, match="alpha2"):
        regret_q(1.0, 1.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="beta2"):
        probability_weight(0.5, 1.0, -1.0)
    with pytest.raises(ValueError, match=r"^p = "):
        probability_weight(-0.1, 1.0, 1.0)


def test_presets():
    assert set(PRESETS) >= {"yg", "calibrated"}
    m = RegretModel.preset("yg")
    assert (m.alpha1, m.alpha2, m.alpha3) == (1.305, 2.388, 8.541e-9)
    assert (m.beta1, m.beta2, m.gamma0, m.gamma1) == (3.26, 5.215, 0.0575, 0.8853)
    with pytest.raises(ValueError, match="preset = 'nope'"):
        RegretModel.preset("nope")


def test_calibrated_preset_is_the_committed_calibration_output():
    import json
    from pathlib import Path

    import regret_search_env.decision as decision

    path = Path(decision.__file__).parent / "calibration.json"
    result = json.loads(path.read_text())
    assert PRESETS["calibrated"] == result["params"]
    assert result["verification"]["min_margin"] > 3.0  # every claim with a clear margin
    assert len(result["verification"]["seeds"]) >= 30
    m = RegretModel.preset("calibrated")
    assert 0.3 < m.beta2 < 1.0 and m.gamma0 == 0.0 and m.gamma1 == 1.0  # inverse-S Prelec
    for name, (lo, hi) in result["bounds"].items():
        assert lo <= getattr(m, name) <= hi


def test_model_json_round_trip(tmp_path):
    m = RegretModel(1.0, 2.0, 0.1, 0.9, 0.6, 0.05, 0.9)
    m.to_json(tmp_path / "m.json")
    assert RegretModel.from_json(tmp_path / "m.json") == m


# -- schedules --------------------------------------------------------------------------------
def test_linear_schedule():
    s = LinearHumanCost(-1.5)
    assert np.array_equal(s.values(3), [-1.5, -3.0, -4.5])
    assert s(np.array([2, 4])).tolist() == [-3.0, -6.0]
    with pytest.raises(ValueError, match="slope"):
        LinearHumanCost(0.0)
    with pytest.raises(ValueError, match="slope"):
        LinearHumanCost(2.0)


def test_tabular_schedule():
    s = TabularHumanCost([-1.0, -2.5, -7.0])
    assert s(np.array([1, 3])).tolist() == [-1.0, -7.0]
    assert s.max_position == 3
    with pytest.raises(ValueError, match=r"^n = 4 .*\[1, 3\]"):
        s(4)
    with pytest.raises(ValueError, match="number of line positions"):
        s.values(4)


@pytest.mark.parametrize("bad", [[-1.0, -1.0], [-2.0, -1.0], [-1.0, np.nan], [1.0, -1.0], []])
def test_non_decreasing_schedules_are_refused(bad):
    with pytest.raises(ValueError, match="human_cost"):
        TabularHumanCost(bad)


def test_as_human_cost():
    assert as_human_cost(-10) == LinearHumanCost(-10.0)
    assert isinstance(as_human_cost([-1.0, -2.0]), TabularHumanCost)
    sched = as_human_cost(lambda n: -(n**2))
    assert sched.values(3).tolist() == [-1.0, -4.0, -9.0]
    bad = as_human_cost(lambda n: -np.ones_like(n, dtype=float))
    with pytest.raises(ValueError, match="strictly decreasing"):
        bad.values(3)
    with pytest.raises(ValueError, match="human_cost"):
        as_human_cost("cheap")
