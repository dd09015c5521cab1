"""Maximum-likelihood fits of the decision models to choices (regret_search_env.decision.fit)."""

import json
import math
import re
import warnings

import numpy as np
import pytest
from scipy.optimize import approx_fprime
from scipy.special import expit, log_expit

from regret_search_env.decision import (
    PRESETS,
    ExpectedValueModel,
    FitResult,
    RegretModel,
    fit,
)
from regret_search_env.decision.likelihood import BOUNDS, FitProblem

C_RANGE = 100.0
STAKES = np.array([-200.0, -100.0, -50.0, -25.0])


def design(n, rng):
    """Random questions: several stakes, any accuracy, any sure cost up to the stake."""
    c_w = rng.choice(STAKES, size=n)
    p = rng.uniform(0.02, 0.99, size=n)
    c_h = -rng.uniform(0.0, 1.0, size=n) * np.abs(c_w)
    return p, c_h, c_w


def simulate(model, tau, n, seed):
    rng = np.random.default_rng(seed)
    p, c_h, c_w = design(n, rng)
    y = rng.random(n) < expit(model.net_advantage(p, c_h, c_w, C_RANGE) / tau)
    return p, c_h, c_w, y


def identified(model, tau):
    """What choices reveal of (model, tau): the normalised parameters (alpha1 = 1)."""
    ratio = model.alpha3 / model.alpha1
    t = tau / model.alpha1
    sh = math.sinh(model.alpha2)
    return {
        "alpha2": model.alpha2,
        "alpha3": ratio,
        "beta1": model.beta1,
        "beta2": model.beta2,
        "gamma0": model.gamma0,
        "gamma1": model.gamma1,
        "tau": t,
        "sinh_share": sh / (sh + ratio),
        "sensitivity": (sh + ratio) / t,
    }


#: True models of the recovery tests: every preset, an inverse-S Prelec subject in the
#: literature's ranges and an almost linear Q with an affine weight; (model, tau, weight).
CASES = {
    **{
        f"preset-{name}": (
            RegretModel.preset(name),
            0.3,
            "prelec" if (kw.get("gamma0", 0.0), kw.get("gamma1", 1.0)) == (0.0, 1.0) else "affine",
        )
        for name, kw in PRESETS.items()
    },
    "prelec-inverse-S": (RegretModel(0.8, 1.5, 0.3, 1.0, 0.6), 0.1, "prelec"),
    "near-linear-affine": (RegretModel(0.2, 0.5, 1.0, 0.8, 0.5, 0.05, 0.9), 0.05, "affine"),
}
COVERAGE: dict[str, float] = {}


# -- the likelihood ----------------------------------------------------------------------
@pytest.mark.parametrize("kind,weight", [("regret", "affine"), ("regret", "prelec"), ("ev", "")])
def test_analytic_gradient_matches_finite_differences(kind, weight):
    rng = np.random.default_rng(0)
    n = 150
    p, c_h, c_w = design(n, rng)
    p[:3] = [0.0, 1.0, 0.5]  # w(0) = 0 and w(1) = 1 have no parameter dependence
    c_h[3] = -5000.0  # a huge stake: the sinh argument saturates
    y = rng.random(n) < 0.5
    problem = FitProblem(kind, weight or "affine", p, c_h, c_w, np.full(n, C_RANGE), y)
    for x in problem.starts(4, rng):
        value, grad = problem.value_and_grad(x)
        numeric = approx_fprime(x, lambda v: problem.value_and_grad(v)[0], 1e-7)
        assert math.isfinite(value)
        np.testing.assert_allclose(grad, numeric, atol=2e-5, rtol=1e-4)


def test_normalisation_keeps_every_choice_probability():
    """(a1, a2, a3, ...) with tau chooses exactly like (1, a2, a3/a1, ...) with tau/a1."""
    rng = np.random.default_rng(1)
    p, c_h, c_w = design(500, rng)
    for model, tau in [
        (RegretModel.preset("yg"), 0.4),
        (RegretModel(3.0, 0.7, 2.0, 1.2, 0.5), 2.0),
    ]:
        scaled = RegretModel(
            1.0,
            model.alpha2,
            model.alpha3 / model.alpha1,
            model.beta1,
            model.beta2,
            model.gamma0,
            model.gamma1,
        )
        original = expit(model.net_advantage(p, c_h, c_w, C_RANGE) / tau)
        normalised = expit(scaled.net_advantage(p, c_h, c_w, C_RANGE) / (tau / model.alpha1))
        np.testing.assert_allclose(original, normalised, rtol=1e-10, atol=1e-12)


def test_reported_parameters_reproduce_the_likelihood():
    model, tau = RegretModel.preset("yg"), 0.3
    p, c_h, c_w, y = simulate(model, tau, 300, seed=3)
    result = fit(p, c_h, c_w, y, c_range=C_RANGE, interval="none")
    prob = result.choice_probability(p, c_h, c_w, C_RANGE)
    z = result.model.net_advantage(p, c_h, c_w, C_RANGE) / result.tau
    ll = float(np.sum(log_expit(np.where(y, z, -z))))
    assert ll == pytest.approx(result.log_likelihood, rel=1e-9, abs=1e-9)
    assert np.all((prob >= 0) & (prob <= 1))
    # the maximum is at least as high as the truth's likelihood
    z_true = model.net_advantage(p, c_h, c_w, C_RANGE) / tau
    assert result.log_likelihood >= float(np.sum(log_expit(np.where(y, z_true, -z_true)))) - 1e-6
    assert result.aic == pytest.approx(2 * 7 - 2 * result.log_likelihood)
    assert result.bic == pytest.approx(7 * math.log(300) - 2 * result.log_likelihood)
    assert (result.k, result.n, result.converged) == (7, 300, True)


# -- recovery ----------------------------------------------------------------------------
@pytest.mark.parametrize("case", list(CASES))
def test_recovers_a_known_model(case):
    model, tau, weight = CASES[case]
    p, c_h, c_w, y = simulate(model, tau, 400, seed=1)
    result = fit(p, c_h, c_w, y, c_range=C_RANGE, weight=weight, seed=0)
    assert result.converged
    assert result.params["alpha1"] == 1.0
    assert isinstance(result.model, RegretModel)
    truth = identified(model, tau)
    inside = {k: lo <= truth[k] <= hi for k, (lo, hi) in result.intervals.items()}
    COVERAGE[case] = sum(inside.values()) / len(inside)
    assert sum(inside.values()) >= len(inside) - 2, inside
    # the choices the fitted model predicts are the person's, on fresh questions
    rng = np.random.default_rng(99)
    q = design(3000, rng)
    fitted_p = result.choice_probability(*q, C_RANGE)
    true_p = expit(model.net_advantage(*q, C_RANGE) / tau)
    assert np.mean(np.abs(fitted_p - true_p)) < 0.05
    agree = (result.model.net_advantage(*q, C_RANGE) > 0) == (model.net_advantage(*q, C_RANGE) > 0)
    assert agree.mean() > 0.95


def test_intervals_cover_the_truth_overall():
    if len(COVERAGE) < len(CASES):
        for case in CASES:
            if case not in COVERAGE:
                test_recovers_a_known_model(case)
    assert np.mean(list(COVERAGE.values())) >= 0.8, COVERAGE


def test_profile_intervals():
    model, tau, weight = CASES["prelec-inverse-S"]
    p, c_h, c_w, y = simulate(model, tau, 400, seed=1)
    result = fit(p, c_h, c_w, y, c_range=C_RANGE, weight=weight, interval="profile")
    assert result.interval_method == "profile" and result.n_boot == 0
    truth = identified(model, tau)
    for name, (lo, hi) in result.intervals.items():
        assert lo <= truth[name] <= hi, name
    # one parameter, no nuisance: the interval ends where the log-likelihood has dropped
    # by chi2_1(0.95) / 2 = 1.92
    p, c_h, c_w, y = simulate(ExpectedValueModel(), 5.0, 300, seed=3)
    ev = fit(p, c_h, c_w, y, model="ev", c_range=C_RANGE, interval="profile")
    e = ExpectedValueModel().net_advantage(p, c_h, c_w)
    for end in ev.intervals["tau"]:
        z = e / end
        ll = float(np.sum(log_expit(np.where(y, z, -z))))
        assert ev.log_likelihood - ll == pytest.approx(1.92, abs=0.02)


def test_expected_value_fit_recovers_tau():
    p, c_h, c_w, y = simulate(ExpectedValueModel(), 5.0, 400, seed=2)
    result = fit(p, c_h, c_w, y, model="ev", c_range=C_RANGE, seed=0)
    assert isinstance(result.model, ExpectedValueModel)
    assert result.params == {} and result.free == ("tau",) and result.k == 1
    lo, hi = result.intervals["tau"]
    assert lo <= 5.0 <= hi and hi / lo < 2.0
    assert result.tau == pytest.approx(5.0, rel=0.3)


@pytest.mark.parametrize("seed", [1, 2])
def test_prefers_the_right_model(seed):
    kw = {"c_range": C_RANGE, "interval": "none"}
    # an expected-value person: expected value wins although it is nested in the regret model
    p, c_h, c_w, y = simulate(ExpectedValueModel(), 5.0, 400, seed=seed)
    ev = fit(p, c_h, c_w, y, model="ev", **kw)
    for weight in ("affine", "prelec"):
        regret = fit(p, c_h, c_w, y, weight=weight, **kw)
        assert regret.log_likelihood >= ev.log_likelihood - 1e-6  # nested: never worse
        assert ev.bic < regret.bic
    assert ev.aic < fit(p, c_h, c_w, y, **kw).aic
    # a regret person (the yg preset and an inverse-S subject): the regret model wins
    for model, tau in [
        (RegretModel.preset("yg"), 0.3),
        (RegretModel(0.8, 1.5, 0.3, 1.0, 0.6), 0.1),
    ]:
        p, c_h, c_w, y = simulate(model, tau, 400, seed=seed)
        regret = fit(p, c_h, c_w, y, **kw)
        ev = fit(p, c_h, c_w, y, model="ev", **kw)
        assert regret.aic < ev.aic - 10 and regret.bic < ev.bic


# -- behaviour ---------------------------------------------------------------------------
def test_deterministic_and_serialisable(tmp_path):
    p, c_h, c_w, y = simulate(RegretModel.preset("yg"), 0.3, 200, seed=4)
    a = fit(p, c_h, c_w, y, c_range=C_RANGE, n_boot=5, seed=7)
    b = fit(p, c_h, c_w, y, c_range=C_RANGE, n_boot=5, seed=7)
    assert a.to_dict() == b.to_dict()
    assert isinstance(a, FitResult)
    with pytest.raises(AttributeError):
        a.tau = 1.0  # frozen
    data = json.loads(json.dumps(a.to_dict()))
    assert data["model"] == "regret" and data["weight"] == "affine"
    assert set(data["intervals"]) == {
        "alpha2",
        "alpha3",
        "beta1",
        "beta2",
        "gamma0",
        "gamma1",
        "tau",
        "sinh_share",
        "sensitivity",
    }
    assert RegretModel(**data["params"]) == a.model
    path = tmp_path / "fit.json"
    path.write_text(json.dumps(data))
    assert RegretModel.from_json(path) == a.model
    assert RegretModel.from_profile(path) == a.model
    for name, (lo, hi) in a.intervals.items():
        value = a.tau if name == "tau" else a.params.get(name, a.identified.get(name))
        assert lo <= value <= hi


def test_prelec_form_fixes_the_gammas():
    p, c_h, c_w, y = simulate(RegretModel(0.8, 1.5, 0.3, 1.0, 0.6), 0.1, 200, seed=5)
    result = fit(p, c_h, c_w, y, c_range=C_RANGE, weight="prelec", interval="parametric", n_boot=5)
    assert (result.params["gamma0"], result.params["gamma1"]) == (0.0, 1.0)
    assert "gamma0" not in result.intervals and result.k == 5
    assert result.interval_method == "parametric" and result.n_boot == 5


def test_separable_and_one_sided_choices_fit_without_warnings():
    model = RegretModel.preset("yg")
    rng = np.random.default_rng(6)
    p, c_h, c_w = design(120, rng)
    p[:4] = [0.0, 1.0, 0.0, 1.0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        exact = fit(
            p, c_h, c_w, model.prefers_human(p, c_h, c_w, C_RANGE), c_range=C_RANGE, n_boot=4
        )
        # perfectly separable choices: the sensitivity runs off towards its bound
        assert exact.identified["sensitivity"] > 100 or "sensitivity" in exact.at_bound
        assert exact.log_likelihood > -1.0
        agree = exact.model.prefers_human(p, c_h, c_w, C_RANGE) == model.prefers_human(
            p, c_h, c_w, C_RANGE
        )
        assert agree.mean() > 0.97
        for y in (np.ones(120, bool), np.zeros(120, int)):
            for kind in ("regret", "ev"):
                result = fit(p, c_h, c_w, y, model=kind, c_range=C_RANGE, n_boot=3)
                assert math.isfinite(result.log_likelihood) and result.log_likelihood <= 0
                assert math.isfinite(result.aic) and result.tau > 0


def test_defaults_and_scalars():
    p, c_h, _, y = simulate(RegretModel.preset("yg"), 0.3, 100, seed=8)
    # c_range defaults to |c_w|; scalar columns broadcast
    a = fit(p, c_h, -100.0, y.astype(float), interval="none")
    b = fit(p, c_h, np.full(100, -100.0), list(y), c_range=100.0, interval="none")
    assert a.log_likelihood == pytest.approx(b.log_likelihood)
    for method in ("L-BFGS-B", "TNC"):
        c = fit(p, c_h, -100.0, y, interval="none", method=method, n_restarts=2)
        assert c.log_likelihood == pytest.approx(a.log_likelihood, abs=0.5)
    assert BOUNDS["sinh_share"][1] < 1.0


GOOD = {"p": [0.5, 0.9], "c_h": [-10.0, -20.0], "c_w": [-30.0, -30.0], "chose_human": [1, 0]}


@pytest.mark.parametrize(
    "change,name",
    [
        ({"p": [0.5]}, "p (shape)"),
        ({"p": [0.5, 1.2]}, "p"),
        ({"p": [0.5, float("nan")]}, "p"),
        ({"p": ["a", "b"]}, "p"),
        ({"c_h": [-10.0, 5.0]}, "c_h"),
        ({"c_h": [-10.0, float("inf")]}, "c_h"),
        ({"c_w": [-30.0, 0.0]}, "c_w"),
        ({"c_w": [[-30.0, -30.0]]}, "c_w (shape)"),
        ({"chose_human": [1, 2]}, "chose_human"),
        ({"chose_human": ["H", "R"]}, "chose_human"),
        ({"chose_human": []}, "chose_human"),
        ({"chose_human": 1}, "chose_human"),
        ({"model": "prospect"}, "model"),
        ({"weight": "linear"}, "weight"),
        ({"interval": "jackknife"}, "interval"),
        ({"n_boot": 1}, "n_boot"),
        ({"n_restarts": 0}, "n_restarts"),
        ({"level": 1.0}, "level"),
        ({"seed": -1}, "seed"),
        ({"c_range": 0.0}, "c_range"),
        ({"method": "Nelder-Mead"}, "method"),
    ],
)
def test_bad_arguments_name_themselves(change, name):
    kwargs = {**GOOD, **change}
    with pytest.raises(ValueError, match="^" + re.escape(name) + " = "):
        fit(**kwargs)


@pytest.mark.parametrize(
    "content,match",
    [
        (None, "readable file"),
        ("not json", "JSON file"),
        ('{"model": "ev", "params": {}}', "model = 'ev'"),
        ('{"model": "regret", "params": {"alpha1": 1}}', "params"),
        (
            '{"model": "regret", "params": {"alpha1": 1, "alpha2": 1, "alpha3": 1, '
            '"beta1": 1, "beta2": -1}}',
            "beta2",
        ),
        ("[1, 2]", "'params' object"),
    ],
)
def test_from_profile_refuses_bad_files(tmp_path, content, match):
    path = tmp_path / "profile.json"
    if content is not None:
        path.write_text(content)
    with pytest.raises(ValueError, match=match):
        RegretModel.from_profile(path)
