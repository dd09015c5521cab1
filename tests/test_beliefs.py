"""Tests of regret_search_env.beliefs: Bayes' rule, its limits and argument validation."""

from __future__ import annotations

import itertools
import warnings
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from regret_search_env.beliefs import detection_accuracy, posterior_correct, posterior_present

PROBABILITY = st.floats(min_value=0.0, max_value=1.0, allow_nan=False)
#: Values at and around the edges of [0, 1], including subnormal and tiny numbers.
EDGES = (0.0, 5e-324, 1e-300, 1e-12, 0.5, 1.0 - 1e-12, 1.0 - 2.0**-53, 1.0)


def joint(q: float, a: float, d: float) -> dict[tuple[str, str], Fraction]:
    """Exact joint distribution of (state, observation) for one cell."""
    fq, fa, fd = Fraction(q), Fraction(a), Fraction(d)
    return {
        ("p", "p"): fq * fd,
        ("p", "a"): fq * (1 - fd),
        ("a", "p"): (1 - fq) * (1 - fa),
        ("a", "a"): (1 - fq) * fa,
    }


def exact_posterior_present(q: float, a: float, d: float, observed_present: bool) -> Fraction:
    """P(s_p | o) from the joint; the prior q where P(o) = 0 (the module's convention)."""
    o = "p" if observed_present else "a"
    j = joint(q, a, d)
    p_o = j[("p", o)] + j[("a", o)]
    return Fraction(q) if p_o == 0 else j[("p", o)] / p_o


def exact_posterior_correct(q: float, a: float, d: float, observed_present: bool) -> Fraction:
    """P(detected state | o) from the joint distribution."""
    present = exact_posterior_present(q, a, d, observed_present)
    return present if observed_present else 1 - present


@settings(deadline=None)
@given(q=PROBABILITY, a=PROBABILITY, d=PROBABILITY, observed_present=st.booleans())
def test_posteriors_match_the_joint_distribution(q, a, d, observed_present):
    """posterior_correct/posterior_present equal Bayes' rule computed exactly."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got_correct = posterior_correct(q, a, d, observed_present)
        got_present = posterior_present(q, a, d, observed_present)
    want_correct = float(exact_posterior_correct(q, a, d, observed_present))
    want_present = float(exact_posterior_present(q, a, d, observed_present))
    assert got_correct == pytest.approx(want_correct, rel=1e-12, abs=1e-300)
    assert got_present == pytest.approx(want_present, rel=1e-12, abs=1e-300)


@settings(deadline=None)
@given(q=PROBABILITY, a=PROBABILITY, d=PROBABILITY)
def test_detection_accuracy_is_the_probability_of_a_correct_detection(q, a, d):
    """Pbar = P(s_p, o_p) + P(s_a, o_a) from the joint distribution."""
    j = joint(q, a, d)
    want = float(j[("p", "p")] + j[("a", "a")])
    assert detection_accuracy(q, a, d) == pytest.approx(want, rel=1e-12, abs=1e-300)


@settings(deadline=None)
@given(q=PROBABILITY, a=PROBABILITY, d=PROBABILITY)
def test_posterior_averages_back_to_the_prior(q, a, d):
    """Law of total probability: sum over o of P(o) P(s_p | o) = q."""
    j = joint(q, a, d)
    p_op = float(j[("p", "p")] + j[("a", "p")])
    total = p_op * posterior_present(q, a, d, True) + (1 - p_op) * posterior_present(q, a, d, False)
    assert total == pytest.approx(q, abs=1e-12)


@settings(deadline=None)
@given(q=PROBABILITY, a=PROBABILITY, d=PROBABILITY)
def test_posterior_present_is_p_r_or_its_complement(q, a, d):
    """P(s_p | o_p) = p_r and P(s_p | o_a) = 1 - p_r."""
    assert posterior_present(q, a, d, True) == pytest.approx(posterior_correct(q, a, d, True))
    assert posterior_present(q, a, d, False) == pytest.approx(
        1.0 - posterior_correct(q, a, d, False), abs=1e-12
    )


def test_edge_values_match_the_joint_distribution():
    """At and near 0 and 1 (subnormals included) the posteriors keep Bayes' exact value."""
    cases = list(itertools.product(EDGES, EDGES, EDGES, (True, False)))
    q, a, d = (np.array([c[i] for c in cases]) for i in range(3))
    obs = np.array([c[3] for c in cases])
    got_correct = posterior_correct(q, a, d, obs)
    got_present = posterior_present(q, a, d, obs)
    for i, case in enumerate(cases):
        want_correct = float(exact_posterior_correct(*case))
        want_present = float(exact_posterior_present(*case))
        assert got_correct[i] == pytest.approx(want_correct, rel=1e-12, abs=1e-300), case
        assert got_present[i] == pytest.approx(want_present, rel=1e-12, abs=1e-300), case


def test_limits_never_give_nan_nor_a_warning():
    """Every combination of edge values, vectorised, is finite, in [0, 1] and silent."""
    grid = np.array(list(itertools.product(EDGES, EDGES, EDGES, (True, False))), dtype=object)
    q, a, d = (grid[:, i].astype(np.float64) for i in range(3))
    obs = grid[:, 3].astype(bool)
    with warnings.catch_warnings(), np.errstate(all="raise"):
        warnings.simplefilter("error")
        outputs = (
            detection_accuracy(q, a, d),
            posterior_correct(q, a, d, obs),
            posterior_present(q, a, d, obs),
        )
    for out in outputs:
        assert out.shape == q.shape
        assert np.isfinite(out).all()
        assert ((out >= 0.0) & (out <= 1.0)).all()


@pytest.mark.parametrize(
    ("q", "a", "d", "observed_present", "want_correct"),
    [
        (0.0, 1.0, 0.0, False, 1.0),  # no object possible: "absent" is certainly right
        (0.0, 0.7, 0.9, True, 0.0),  # no object possible: "present" is certainly wrong
        (1.0, 0.7, 0.0, False, 0.0),  # object certain: "absent" is certainly wrong
        (1.0, 0.0, 0.9, True, 1.0),  # object certain: "present" is certainly right
        (0.3, 0.0, 1.0, True, 0.3),  # the sensor always says present: no information
        (0.3, 1.0, 0.0, False, 0.7),  # the sensor always says absent: no information
    ],
)
def test_certain_limits(q, a, d, observed_present, want_correct):
    """Hand-checked limits where the observation is possible (positive denominator)."""
    assert float(posterior_correct(q, a, d, observed_present)) == pytest.approx(
        want_correct, abs=1e-15
    )


@pytest.mark.parametrize(
    ("q", "a", "d", "observed_present", "want_correct"),
    [
        # P(o_p) = d q + (1 - a)(1 - q) = 0: a "present" reading is impossible
        (0.0, 1.0, 0.6, True, 0.0),  # q = 0, a = 1: prior q
        (0.3, 1.0, 0.0, True, 0.3),  # a = 1, d = 0: prior q
        (1.0, 0.2, 0.0, True, 1.0),  # q = 1, d = 0: prior q
        # P(o_a) = a (1 - q) + (1 - d) q = 0: an "absent" reading is impossible
        (1.0, 0.4, 1.0, False, 0.0),  # q = 1, d = 1: prior 1 - q
        (0.3, 0.0, 1.0, False, 0.7),  # a = 0, d = 1: prior 1 - q
        (0.0, 0.0, 0.5, False, 1.0),  # q = 0, a = 0: prior 1 - q
    ],
)
def test_zero_probability_observation_keeps_the_prior(q, a, d, observed_present, want_correct):
    """Pin the convention: an impossible observation carries no information."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = posterior_correct(q, a, d, observed_present)
        present = posterior_present(q, a, d, observed_present)
    assert float(got) == want_correct
    assert float(present) == q  # the belief in an object stays at the prior either way


def test_known_values():
    """A hand-computed case: q = 0.1, a = d = 0.7."""
    assert float(detection_accuracy(0.1, 0.7, 0.7)) == pytest.approx(0.7)
    assert float(posterior_correct(0.1, 0.7, 0.7, True)) == pytest.approx(0.07 / 0.34)
    assert float(posterior_correct(0.1, 0.7, 0.7, False)) == pytest.approx(0.63 / 0.66)
    assert float(posterior_present(0.1, 0.7, 0.7, False)) == pytest.approx(0.03 / 0.66)


def test_broadcasting_matches_elementwise_calls():
    """Arguments broadcast like numpy arrays; each entry equals the scalar call."""
    rng = np.random.default_rng(7)
    q = rng.uniform(size=(3, 1))
    a = rng.uniform(size=(1, 4))
    d = 0.8
    obs = rng.uniform(size=(2, 1, 4)) < 0.5
    out = posterior_correct(q, a, d, obs)
    assert out.shape == (2, 3, 4)
    assert out.dtype == np.float64
    for i, k, m in itertools.product(range(2), range(3), range(4)):
        assert out[i, k, m] == float(posterior_correct(q[k, 0], a[0, m], d, bool(obs[i, 0, m])))
    acc = detection_accuracy(q, a, d)
    assert acc.shape == (3, 4)
    assert np.allclose(acc, a * (1 - q) + d * q)
    assert posterior_present(q, a, d, obs).shape == (2, 3, 4)


def test_integer_observations_are_accepted():
    """0/1 integers work as observations and mean the same as bools."""
    assert np.array_equal(
        posterior_correct(0.2, 0.7, 0.8, np.array([1, 0])),
        posterior_correct(0.2, 0.7, 0.8, np.array([True, False])),
    )


@pytest.mark.parametrize("func", [posterior_correct, posterior_present])
@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"q": -0.1}, "q"),
        ({"q": 1.5}, "q"),
        ({"q": np.nan}, "q"),
        ({"q": "0.5"}, "q"),
        ({"q": None}, "q"),
        ({"a": 1.0001}, "a"),
        ({"a": [0.5, -1e-9]}, "a"),
        ({"d": np.inf}, "d"),
        ({"observed_present": 0.5}, "observed_present"),
        ({"observed_present": 2}, "observed_present"),
        ({"observed_present": "yes"}, "observed_present"),
        ({"q": np.zeros(3), "a": np.full(4, 0.5)}, "shapes"),
        ({"q": np.zeros(3), "observed_present": np.ones(2, bool)}, "shapes"),
    ],
)
def test_invalid_arguments_raise_a_named_value_error(func, kwargs, name):
    """Every bad argument raises ValueError naming the argument."""
    args = {"q": 0.2, "a": 0.7, "d": 0.7, "observed_present": True} | kwargs
    with pytest.raises(ValueError, match=name):
        func(**args)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"q": 2.0}, "q"), ({"a": -0.5}, "a"), ({"d": np.nan}, "d"), ({"d": np.ones(2)}, "shapes")],
)
def test_detection_accuracy_validation(kwargs, name):
    """detection_accuracy refuses bad probabilities and shapes by name."""
    args = {"q": np.zeros(3), "a": 0.7, "d": 0.7} | kwargs
    with pytest.raises(ValueError, match=name):
        detection_accuracy(**args)
