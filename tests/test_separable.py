"""Each decision model says its net advantage once: the separable form (decision/models.py).

* The built-in models' separable form computes, bit for bit, the expressions of
  docs/model.md section 4 (``c_H - (1 - p) c_w`` and ``w Q(.) + (1 - w) Q(.)``).
* A model takes the path it declares: a new :class:`SeparableModel` class, or a subclass of
  :class:`RegretModel` that changes a term, goes through the compiled line kernel with its
  own weights and terms; a subclass that overrides ``_net_advantage``, a class declaring
  no rule and a plain :class:`DecisionModel` go through the numpy path with
  their own net advantage (the documented fallback), never silently through another.
"""

from __future__ import annotations

import numpy as np
import pytest

import regret_search_env.core.mechanics as mechanics
from regret_search_env import regret_search_v0
from regret_search_env.decision import (
    COMBINE_SHIFTED,
    COMBINE_WEIGHTED,
    DecisionModel,
    ExpectedValueModel,
    RegretModel,
    SeparableModel,
    combine_terms,
)
from regret_search_env.decision.functions import regret_q_unchecked
from regret_search_env.station import (
    HAVE_LINE_KERNEL,
    line_kernel,
    net_advantage_matrix,
    order_from_matrix,
    order_line,
)

YG = RegretModel.preset("yg")
CALIBRATED = RegretModel.preset("calibrated")


def grid(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, float, float]:
    p = np.concatenate([[0.0, 1.0, 0.5], rng.random(40)])[:, None]
    c_h = -np.concatenate([[0.0], np.cumsum(rng.uniform(0.01, 9.0, 30))])[None, :]
    return p, c_h, -float(rng.choice([1.0, 30.0, 60.0])), float(rng.choice([0.5, 30.0, 90.0]))


def test_the_form_computes_the_documented_expressions_bit_for_bit():
    rng = np.random.default_rng(0)
    for _ in range(50):
        p, c_h, c_w, c_r = grid(rng)
        cw, cr = np.float64(c_w), np.float64(c_r)
        ev = ExpectedValueModel().net_advantage(p, c_h, c_w, c_r)
        assert np.array_equal(ev, c_h - (1.0 - p) * cw)
        for model in (YG, CALIBRATED):
            w = model.w(p)
            with np.errstate(over="ignore"):
                qr = regret_q_unchecked(c_h / cr, model.alpha1, model.alpha2, model.alpha3)
                qw = regret_q_unchecked((c_h - cw) / cr, model.alpha1, model.alpha2, model.alpha3)
            e = model.net_advantage(p, c_h, c_w, c_r)
            assert np.array_equal(e, w * qr + (1.0 - w) * qw)
    # The two rules differ in floating point, which is why there are two.
    p, c_h, c_w = np.array([0.1, 0.3, 0.7]), np.array([-1.1, -2.7, -13.3]), -29.3
    shifted = combine_terms(COMBINE_SHIFTED, p, c_h, c_w)
    weighted = combine_terms(COMBINE_WEIGHTED, p, c_h, c_h - c_w)
    assert np.allclose(shifted, weighted) and not np.array_equal(shifted, weighted)


def test_the_built_in_models_declare_their_rules():
    assert ExpectedValueModel().separable_rule() == COMBINE_SHIFTED
    assert YG.separable_rule() == COMBINE_WEIGHTED
    assert isinstance(YG, SeparableModel) and isinstance(ExpectedValueModel(), SeparableModel)


# -- models that take one path or the other -------------------------------------------------
class LinearWeight(SeparableModel):
    """A new model in one class: regret-like terms with a linear weight ``w = p``."""

    combine_rule = COMBINE_WEIGHTED
    name = "linear"

    def weight_unchecked(self, p):
        return p * 1.0

    def terms_unchecked(self, c_h, c_w, c_range):
        return c_h / c_range, (c_h - c_w) / c_range


class LinearWeightByHand(DecisionModel):
    """The same net advantage, written only as ``_net_advantage`` (no separable form)."""

    def _net_advantage(self, p, c_h, c_w, c_range):
        w = p * 1.0
        return w * (c_h / c_range) + (1.0 - w) * ((c_h - c_w) / c_range)


class PessimisticRegret(RegretModel):
    """A subclass of the regret model that changes one term: still separable."""

    def weight_unchecked(self, p):
        return 0.5 * super().weight_unchecked(p)


class PessimisticRegretByHand(DecisionModel):
    def _net_advantage(self, p, c_h, c_w, c_range):
        wp = 0.5 * YG.weight_unchecked(p)
        q_right, q_wrong = YG.regrets_unchecked(c_h, c_w, c_range)
        return wp * q_right + (1.0 - wp) * q_wrong


class ShiftedRegret(RegretModel):
    """Overrides the net advantage itself: it gives up the separable form."""

    def _net_advantage(self, p, c_h, c_w, c_range):
        return super()._net_advantage(p, c_h, c_w, c_range) - 1.0


def yg_like(cls):
    return cls(**YG.params())


def play(station, monkeypatch, ordering="paper", seed=3):
    """Rewards of an episode where every pending robot asks; which ordering path ran."""
    calls = {"kernel": 0, "numpy": 0}

    def counted_kernel(*args):
        calls["kernel"] += 1
        return line_kernel(*args)

    def counted_numpy(*args):
        calls["numpy"] += 1
        return order_from_matrix(*args)

    monkeypatch.setattr(mechanics, "line_kernel", counted_kernel)
    monkeypatch.setattr(mechanics, "order_from_matrix", counted_numpy)
    env = regret_search_v0.parallel_env(
        "high_accuracy_low_cost", station=station, ordering=ordering, max_steps=60
    )
    env.reset(seed=seed)
    rewards = []
    while env.agents:
        _, rew, *_ = env.step(dict.fromkeys(env.agents, 1))
        rewards.append([float(x).hex() for x in rew.values()])
    return rewards, list(env.unwrapped.history), calls


needs_kernel = pytest.mark.skipif(not HAVE_LINE_KERNEL, reason="the line kernel needs numba")


@needs_kernel
@pytest.mark.parametrize(
    ("separable", "by_hand"),
    [
        (LinearWeight(), LinearWeightByHand()),
        (yg_like(PessimisticRegret), PessimisticRegretByHand()),
    ],
    ids=["new-class", "regret-subclass"],
)
def test_a_separable_model_takes_the_kernel_with_its_own_terms(separable, by_hand, monkeypatch):
    assert separable.separable_rule() == COMBINE_WEIGHTED
    assert by_hand.separable_rule() is None
    rng = np.random.default_rng(1)
    p, c_h, c_w, c_r = grid(rng)
    assert np.array_equal(
        separable.net_advantage(p, c_h, c_w, c_r), by_hand.net_advantage(p, c_h, c_w, c_r)
    )
    fast, fast_history, fast_calls = play(separable, monkeypatch)
    slow, slow_history, slow_calls = play(by_hand, monkeypatch)
    assert fast_calls["kernel"] > 20 and fast_calls["numpy"] == 0
    assert slow_calls["kernel"] == 0 and slow_calls["numpy"] > 20
    assert fast == slow and fast_history == slow_history  # same floats, same decisions
    assert fast != play(YG, monkeypatch)[0]  # its own terms decided, not the parent's


@needs_kernel
def test_a_subclass_that_overrides_the_net_advantage_takes_the_numpy_path(monkeypatch):
    model = yg_like(ShiftedRegret)
    assert model.separable_rule() is None
    shifted, _, calls = play(model, monkeypatch)
    assert calls["kernel"] == 0 and calls["numpy"] > 20
    plain, _, plain_calls = play(YG, monkeypatch)
    assert plain_calls["kernel"] > 20 and plain_calls["numpy"] == 0
    assert shifted != plain  # its own (shifted) net advantage decided


class InfiniteTail(SeparableModel):
    """Separable, but its terms are -inf beyond the third position (the kernel steps aside)."""

    combine_rule = COMBINE_WEIGHTED

    def weight_unchecked(self, p):
        return 0.5 * p + 0.25

    def terms_unchecked(self, c_h, c_w, c_range):
        qx = np.where(c_h < -4.0, -np.inf, c_h / c_range)
        return qx, (c_h - c_w) / c_range


class InfiniteTailByHand(DecisionModel):
    def _net_advantage(self, p, c_h, c_w, c_range):
        w = 0.5 * p + 0.25
        return w * np.where(c_h < -4.0, -np.inf, c_h / c_range) + (1.0 - w) * (
            (c_h - c_w) / c_range
        )


@needs_kernel
def test_non_finite_terms_are_ordered_in_numpy(monkeypatch):
    model = InfiniteTail()
    assert model.separable_rule() == COMBINE_WEIGHTED
    rewards, history, calls = play(model, monkeypatch)
    assert calls["kernel"] == 0 and calls["numpy"] > 20
    by_hand, by_hand_history, _ = play(InfiniteTailByHand(), monkeypatch)
    assert rewards == by_hand and history == by_hand_history


def test_a_separable_class_must_declare_its_rule():
    class Undeclared(SeparableModel):
        def weight_unchecked(self, p):
            return p

        def terms_unchecked(self, c_h, c_w, c_range):
            return c_h, c_w

    model = Undeclared()
    assert model.separable_rule() is None
    with pytest.raises(TypeError, match=r"Undeclared\.combine_rule = None: expected one of"):
        model.net_advantage(0.5, -1.0, -30.0)

    class SelfDeclared(LinearWeight):
        def __init__(self):
            self.combine_rule = 5  # past the class check: caught when used

    model = SelfDeclared()
    for use in (model.separable_rule, lambda: model.net_advantage(0.5, -1.0, -30.0)):
        with pytest.raises(TypeError, match=r"SelfDeclared\.combine_rule = 5: expected one of"):
            use()
    with pytest.raises(TypeError, match=r"SelfDeclared\.combine_rule = 5"):
        regret_search_v0.parallel_env(station=model)


def test_overriding_combine_gives_up_the_form():
    class OtherCombine(ExpectedValueModel):
        def combine(self, w, qx, qy):
            return qx - (1.0 - w) ** 2 * qy

    model = OtherCombine()
    assert model.separable_rule() is None
    e = model.net_advantage([[0.2], [0.6]], [-1.0, -5.0], -30.0)
    assert np.array_equal(e, np.array([-1.0, -5.0]) + (1.0 - np.array([[0.2], [0.6]])) ** 2 * 30)


@pytest.mark.parametrize("ordering", ["optimal", "sorted"])
def test_numpy_orderings_use_the_form_too(ordering, monkeypatch):
    """Other orderings build the matrix from the terms: the same line as order_line's."""
    for model in (YG, ExpectedValueModel(), LinearWeight()):
        if ordering == "sorted" and isinstance(model, LinearWeight):
            continue  # "sorted" is for the two built-in models only
        _, history, calls = play(model, monkeypatch, ordering=ordering)
        assert calls["kernel"] == 0 and calls["numpy"] > 20
        assert history


@pytest.mark.parametrize("rule", [2, -1, "0", True, 1.0, None])
def test_an_unknown_rule_is_refused_at_class_creation(rule):
    with pytest.raises(TypeError, match=r"Bad\.combine_rule = .*expected one of 0, 1"):

        class Bad(RegretModel):
            combine_rule = rule


def test_the_station_matrix_is_the_form():
    p = np.array([0.05, 0.4, 0.9])
    for model in (YG, ExpectedValueModel(), LinearWeight(), yg_like(PessimisticRegret)):
        e = net_advantage_matrix(p, model, -1.5, -30.0)
        c_h = -1.5 * np.arange(1, 4, dtype=np.float64)
        cw, cr = np.float64(-30.0), np.float64(30.0)
        qx, qy = model.terms_unchecked(c_h[None, :], cw, cr)
        want = combine_terms(model.combine_rule, model.weight_unchecked(p[:, None]), qx, qy)
        assert np.array_equal(e, want)
        assert order_line(p, model, -1.5, -30.0, "optimal").length >= 0
