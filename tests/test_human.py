"""The fatigue model of the human operator."""

import numpy as np
import pytest

from regret_search_env.human import FatigueModel


def test_fatigue_moves_from_fresh_to_tired_costs():
    m = FatigueModel(fresh_slope=-1.5, tired_slope=-10.0, rate=0.1)
    assert m.slope(0.0) == -1.5 and m.slope(1.0) == -10.0
    f = m.start()
    history = []
    for _ in range(200):
        f = m.update(f, busy=1.0)
        history.append(f)
    assert np.all(np.diff(history) >= 0) and history[-1] > 0.99
    for _ in range(200):
        f = m.update(f, busy=0.0)
    assert f < 0.01
    costs = m.costs(0.5, 4)
    assert np.all(np.diff(costs) < 0) and costs[0] == pytest.approx(m.slope(0.5))


def test_fatigue_is_float32_exact():
    m = FatigueModel(rate=0.037)
    f = m.start()
    for busy in np.random.default_rng(0).random(50):
        f = m.update(f, busy)
        assert float(np.float32(f)) == f


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"fresh_slope": 0.0}, "fatigue.fresh_slope"),
        ({"tired_slope": -1.0}, "fatigue.tired_slope"),
        ({"rate": 0.0}, "fatigue.rate"),
        ({"rate": 1.5}, "fatigue.rate"),
        ({"initial": -0.1}, "fatigue.initial"),
    ],
)
def test_invalid_fatigue_parameters(kw, name):
    with pytest.raises(ValueError, match="^" + name.replace(".", r"\.") + " = "):
        FatigueModel(**kw)
