"""Tests of regret_search_env.world: the random world of docs/model.md section 1, validated."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from regret_search_env.world import World, _draw_objects, smallest_keys

DEFAULTS = {
    "n_robots": 3,
    "region_shape": (4, 5),
    "n_objects": 12,
    "prior_range": (0.0, 0.2),
    "sensors": np.array([[0.7, 0.7], [0.5, 0.9], [0.9, 0.5]]),
}
ARRAYS = ("priors", "objects", "observations", "human_observations")


def make(seed: int = 0, **overrides) -> World:
    """Generate a world from a seed with the test defaults, overridden by keyword."""
    return World.generate(np.random.default_rng(seed), **(DEFAULTS | overrides))


# --- reproducibility and common random numbers ------------------------------------------


def test_same_seed_gives_a_bit_identical_world():
    """Two draws from the same seed agree bit for bit, dtypes and shapes included."""
    w1, w2 = make(123), make(123)
    for name in ARRAYS:
        a1, a2 = getattr(w1, name), getattr(w2, name)
        assert a1.dtype == a2.dtype
        assert a1.shape == a2.shape == (3, 4, 5)
        assert a1.tobytes() == a2.tobytes()
    assert w1 == w2


def test_different_seeds_give_different_worlds():
    """The seed matters (priors and objects change)."""
    w1, w2 = make(1), make(2)
    assert not np.array_equal(w1.priors, w2.priors)
    assert not np.array_equal(w1.objects, w2.objects)
    assert w1 != w2


def test_generate_pins_the_draw_order():
    """The world is a fixed function of the generator stream (regression pin of the order)."""
    rng = np.random.default_rng(99)
    shape = (3, 4, 5)
    priors = rng.uniform(0.0, 0.2, size=shape)
    keys = rng.standard_exponential(size=priors.size) / priors.ravel()
    objects = np.zeros(priors.size, bool)
    objects[np.argsort(keys, kind="stable")[:12]] = True
    objects = objects.reshape(shape)
    u = rng.random(size=shape)
    a, d = DEFAULTS["sensors"][:, 0, None, None], DEFAULTS["sensors"][:, 1, None, None]
    correct = np.where(objects, u < d, u < a)
    w = make(99)
    assert np.array_equal(w.priors, priors)
    assert np.array_equal(w.objects, objects)
    assert np.array_equal(w.observations, np.where(correct, objects, ~objects))
    assert np.array_equal(w.human_observations, w.objects)


def test_human_accuracy_changes_only_the_human_observations():
    """Worlds with human accuracy 1 and 0.9 share priors, objects and robot readings."""
    perfect, noisy = make(5, human_accuracy=1.0), make(5, human_accuracy=0.9)
    for name in ("priors", "objects", "observations"):
        assert np.array_equal(getattr(perfect, name), getattr(noisy, name))
    assert np.array_equal(perfect.human_observations, perfect.objects)
    assert not np.array_equal(noisy.human_observations, noisy.objects)


def test_generate_consumes_the_same_draws_whatever_the_parameters():
    """The human's uniforms are drawn even at accuracy 1: the generator ends in one state."""
    states = []
    for overrides in (
        {},
        {"human_accuracy": 0.9},
        {"n_objects": 0},
        {"sensors": np.ones((3, 2))},
        {"prior_range": (0.3, 0.3)},
    ):
        rng = np.random.default_rng(31)
        World.generate(rng, **(DEFAULTS | overrides))
        states.append(rng.random())
    assert len(set(states)) == 1


def test_sensor_model_changes_only_the_robot_observations():
    """Changing (a, d) keeps the rest; a better sensor is right wherever a worse one is."""
    worse = make(8, sensors=np.full((3, 2), 0.6))
    better = make(8, sensors=np.full((3, 2), 0.8))
    for name in ("priors", "objects", "human_observations"):
        assert np.array_equal(getattr(worse, name), getattr(better, name))
    right_worse = worse.observations == worse.objects
    right_better = better.observations == better.objects
    assert (right_better | ~right_worse).all()  # right_worse implies right_better
    assert right_better.sum() > right_worse.sum()


def test_more_objects_keep_the_earlier_ones():
    """Same seed, larger K: the priors are the same and the object set only grows."""
    small, large = make(3, n_objects=5), make(3, n_objects=15)
    assert np.array_equal(small.priors, large.priors)
    assert (large.objects | ~small.objects).all()
    assert (small.n_objects, large.n_objects) == (5, 15)


# --- the distribution of docs/model.md section 1 ---------------------------------------


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("k", [0, 1, 30, 60])
def test_exactly_k_objects_in_cells_with_a_positive_prior(seed, k):
    """The world holds exactly K objects, all in cells with q > 0; properties are right."""
    w = make(seed, n_objects=k)
    assert w.n_objects == k == int(w.objects.sum())
    assert (w.priors[w.objects] > 0.0).all()
    assert (w.n_robots, w.region_shape) == (3, (4, 5))
    assert ((w.priors >= 0.0) & (w.priors <= 0.2)).all()
    assert w.priors.dtype == np.float64
    for name in ("objects", "observations", "human_observations"):
        assert getattr(w, name).dtype == np.bool_


def test_priors_are_uniform_on_the_range():
    """Priors fill [low, high] uniformly (mean, spread and bounds on a large world)."""
    w = make(
        11,
        n_robots=1,
        region_shape=(200, 200),
        sensors=np.full((1, 2), 0.7),
        prior_range=(0.1, 0.3),
        n_objects=0,
    )
    q = w.priors.ravel()
    assert q.min() >= 0.1
    assert q.max() <= 0.3
    assert q.mean() == pytest.approx(0.2, abs=0.002)
    assert q.std() == pytest.approx(0.2 / np.sqrt(12), rel=0.02)
    assert np.histogram(q, bins=4, range=(0.1, 0.3))[0].min() > 0.24 * q.size


def test_equal_prior_bounds_give_constant_priors():
    """prior_range = (p, p) sets every prior to p."""
    w = make(0, prior_range=(0.25, 0.25))
    assert (w.priors == 0.25).all()


def test_objects_are_drawn_proportionally_to_the_prior():
    """With q ~ U[0, 1] and few objects, an object cell's prior averages E[q^2]/E[q] = 2/3."""
    w = make(
        4,
        n_robots=1,
        region_shape=(300, 300),
        n_objects=1000,
        prior_range=(0.0, 1.0),
        sensors=np.full((1, 2), 0.7),
    )
    assert w.priors[w.objects].mean() == pytest.approx(2.0 / 3.0, abs=0.03)


def successive_sampling_inclusion(q: np.ndarray, k: int) -> np.ndarray:
    """Exact inclusion probabilities of drawing k of len(q) items one at a time ~ q."""
    incl = np.zeros(len(q))
    for seq in itertools.permutations(range(len(q)), k):
        prob, left = 1.0, q.sum()
        for i in seq:
            prob *= q[i] / left
            left -= q[i]
        incl[list(seq)] += prob
    return incl


@pytest.mark.parametrize("k", [1, 2, 3])
def test_draw_objects_is_successive_sampling(k):
    """Inclusion frequencies match sampling without replacement proportional to q."""
    q = np.array([0.05, 0.1, 0.0, 0.25, 0.6])
    rng = np.random.default_rng(2024)
    n = 20000
    counts = np.zeros(q.size)
    for _ in range(n):
        counts += _draw_objects(rng, q, k)
    want = successive_sampling_inclusion(q, k)
    assert counts[2] == 0  # a zero prior never holds an object
    assert counts.sum() == k * n
    sigma = np.sqrt(want * (1 - want) / n)
    assert np.all(np.abs(counts / n - want) <= 5 * sigma + 1e-12)


def test_draw_objects_fills_every_positive_cell_when_k_is_the_maximum():
    """K equal to the number of cells with q > 0 puts an object in each of them."""
    q = np.array([[0.0, 0.3], [0.0, 0.01]])
    got = _draw_objects(np.random.default_rng(0), q, 2)
    assert np.array_equal(got, q > 0)


def test_sensor_rates_match_the_model():
    """On a large world each robot reads 'present' on objects at rate d and 'absent' at a."""
    sensors = np.array([[0.7, 0.9], [0.3, 0.55], [1.0, 0.0]])
    w = make(
        21,
        n_robots=3,
        region_shape=(150, 150),
        n_objects=30000,
        prior_range=(0.0, 1.0),
        sensors=sensors,
    )
    for r, (a, d) in enumerate(sensors):
        obj, obs = w.objects[r], w.observations[r]
        assert obj.sum() > 5000
        assert (~obj).sum() > 5000
        assert obs[obj].mean() == pytest.approx(d, abs=0.02)
        assert (~obs[~obj]).mean() == pytest.approx(a, abs=0.02)


def test_human_accuracy_rate():
    """A human of accuracy 0.8 reads the truth in about 80 % of the cells; 0 always errs."""
    w = make(
        6, n_robots=1, region_shape=(200, 100), sensors=np.full((1, 2), 0.7), human_accuracy=0.8
    )
    assert (w.human_observations == w.objects).mean() == pytest.approx(0.8, abs=0.01)
    w0 = make(6, human_accuracy=0.0)
    assert np.array_equal(w0.human_observations, ~w0.objects)


def test_perfect_and_inverted_sensors():
    """A perfect sensor (a = d = 1) reads the truth; a = d = 0 reads its negation."""
    w1 = make(9, sensors=np.ones((3, 2)))
    assert np.array_equal(w1.observations, w1.objects)
    w0 = make(9, sensors=np.zeros((3, 2)))
    assert np.array_equal(w0.observations, ~w0.objects)


def test_zero_objects_with_zero_priors():
    """prior_range = (0, 0) is allowed with K = 0 (no cell can hold an object)."""
    w = make(0, prior_range=(0.0, 0.0), n_objects=0)
    assert w.n_objects == 0
    assert (w.priors == 0.0).all()


# --- immutability and hand-built worlds --------------------------------------------------


def test_world_is_immutable():
    """Fields cannot be reassigned and arrays cannot be written."""
    w = make(0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        w.priors = np.zeros((3, 4, 5))  # type: ignore[misc]
    for name in ARRAYS:
        with pytest.raises(ValueError, match="read-only"):
            getattr(w, name)[0, 0, 0] = 0


def test_from_arrays_builds_and_copies():
    """from_arrays copies its inputs, defaults the human to perfect and accepts 0/1 ints."""
    priors = np.full((2, 1, 3), 0.5)
    objects = np.array([[[1, 0, 0]], [[0, 0, 1]]])
    observations = np.array([[[True, True, False]], [[False, False, False]]])
    w = World.from_arrays(priors, objects, observations)
    assert w.objects.dtype == np.bool_
    assert np.array_equal(w.human_observations, objects.astype(bool))
    assert (w.n_robots, w.region_shape, w.n_objects) == (2, (1, 3), 2)
    priors[0, 0, 0] = 0.9
    observations[0, 0, 0] = False
    assert w.priors[0, 0, 0] == 0.5
    assert bool(w.observations[0, 0, 0])
    human = ~objects.astype(bool)
    w2 = World.from_arrays(np.full((2, 1, 3), 0.5), objects, observations, human)
    assert np.array_equal(w2.human_observations, human)


def bad_world_arrays():
    """Invalid from_arrays inputs and the argument name the error must contain."""
    good = {
        "priors": np.full((1, 2, 2), 0.1),
        "objects": np.array([[[True, False], [False, False]]]),
        "observations": np.zeros((1, 2, 2), bool),
    }
    yield good | {"priors": np.full((2, 2), 0.1)}, "priors"
    yield good | {"priors": np.full((0, 2, 2), 0.1)}, "priors"
    yield good | {"priors": np.full((1, 2, 2), 1.2)}, "priors"
    yield good | {"priors": np.full((1, 2, 2), np.nan)}, "priors"
    yield good | {"priors": "high"}, "priors"
    yield good | {"priors": np.array([[[0.0, 0.1], [0.1, 0.1]]])}, "objects"
    yield good | {"objects": np.zeros((1, 2, 3), bool)}, "objects"
    yield good | {"objects": np.full((1, 2, 2), 0.5)}, "objects"
    yield good | {"objects": np.full((1, 2, 2), 2)}, "objects"
    yield good | {"observations": np.zeros((1, 4), bool)}, "observations"
    yield good | {"observations": None}, "observations"
    yield good | {"human_observations": np.zeros((2, 2, 2), bool)}, "human_observations"


@pytest.mark.parametrize(("kwargs", "name"), list(bad_world_arrays()))
def test_from_arrays_validation(kwargs, name):
    """Bad hand-built worlds raise ValueError naming the offending array."""
    with pytest.raises(ValueError, match=name):
        World.from_arrays(**kwargs)


# --- validation of generate ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "name"),
    [
        ({"n_robots": 0}, "n_robots"),
        ({"n_robots": -2}, "n_robots"),
        ({"n_robots": 1.5}, "n_robots"),
        ({"n_robots": True}, "n_robots"),
        ({"region_shape": (0, 5)}, "region_shape"),
        ({"region_shape": (4, -1)}, "region_shape"),
        ({"region_shape": (4,)}, "region_shape"),
        ({"region_shape": (4, 5, 6)}, "region_shape"),
        ({"region_shape": (4.0, 5)}, "region_shape"),
        ({"region_shape": "45"}, "region_shape"),
        ({"region_shape": 4}, "region_shape"),
        ({"n_objects": -1}, "n_objects"),
        ({"n_objects": 61}, "n_objects"),
        ({"n_objects": 2.0}, "n_objects"),
        ({"n_objects": 1, "prior_range": (0.0, 0.0)}, "n_objects"),
        ({"prior_range": (-0.1, 0.2)}, "prior_range"),
        ({"prior_range": (0.0, 1.2)}, "prior_range"),
        ({"prior_range": (0.3, 0.2)}, "prior_range"),
        ({"prior_range": (0.0, np.nan)}, "prior_range"),
        ({"prior_range": (0.2,)}, "prior_range"),
        ({"prior_range": 0.2}, "prior_range"),
        ({"sensors": np.full((3, 3), 0.7)}, "sensors"),
        ({"sensors": np.full((2, 2), 0.7)}, "sensors"),
        ({"sensors": np.full(2, 0.7)}, "sensors"),
        ({"sensors": np.array([[0.7, 0.7], [0.7, 1.2], [0.7, 0.7]])}, "sensors"),
        ({"sensors": np.array([[0.7, 0.7], [-0.1, 0.5], [0.7, 0.7]])}, "sensors"),
        ({"sensors": np.array([[0.7, np.nan], [0.7, 0.7], [0.7, 0.7]])}, "sensors"),
        ({"sensors": "good"}, "sensors"),
        ({"human_accuracy": 1.1}, "human_accuracy"),
        ({"human_accuracy": -0.1}, "human_accuracy"),
        ({"human_accuracy": np.nan}, "human_accuracy"),
        ({"human_accuracy": "1"}, "human_accuracy"),
    ],
)
def test_generate_validation(overrides, name):
    """Every invalid argument of generate raises ValueError naming it."""
    with pytest.raises(ValueError, match=name):
        make(0, **overrides)


def test_generate_requires_a_generator():
    """A bare seed or the legacy RandomState is refused (the rng is named)."""
    for rng in (42, np.random.RandomState(0), None):
        with pytest.raises(ValueError, match="rng"):
            World.generate(rng, **DEFAULTS)  # type: ignore[arg-type]


def test_generate_accepts_the_maximum_k():
    """K equal to the number of cells is allowed when every prior is positive."""
    w = make(0, n_objects=60, prior_range=(0.05, 0.2))
    assert w.objects.all()


# --- the drawing's pieces ------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(40))
def test_smallest_keys_is_the_stable_argsort(seed):
    """The k smallest keys, ties by the lowest index: those of a stable argsort's first k."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 60))
    # Few distinct values, so ties at the k-th value are common; some +inf (q = 0 cells).
    keys = rng.integers(0, 6, size=n).astype(np.float64)
    keys[rng.random(n) < 0.2] = np.inf
    for k in range(n + 1):
        expected = np.zeros(n, dtype=bool)
        expected[np.argsort(keys, kind="stable")[:k]] = True
        got = smallest_keys(keys, k)
        assert got.dtype == np.bool_ and got.sum() == k
        np.testing.assert_array_equal(got, expected, err_msg=f"k={k} keys={keys}")


def test_a_drawn_world_passes_the_checks_of_a_hand_built_one():
    """generate() skips the checks of __post_init__: its arrays must pass them anyway."""
    for seed in range(5):
        w = make(seed)
        rebuilt = World.from_arrays(w.priors, w.objects, w.observations, w.human_observations)
        assert rebuilt == w
