"""Pins on behaviour that the rest of the suite does not see on its own.

* A decision at an *exact* tie (net advantage exactly 0.0) is option R: in the models, in
  the analytic agents acting from observations, and at the station (docs/model.md
  sections 4 and 5). Other tests use near-ties whose value is a rounding error away from
  0, which a ``>=`` in place of ``>`` would still pass.
* The paper ordering's step-3 tie rule against answers derived by hand, on the numpy path
  (``order_line`` / ``order_from_matrix``) and on the compiled kernel the environment uses
  (``station.line_kernel``) separately, so that one tie-rule bug written into both cannot
  pass by agreement (docs/model.md section 5).
* The 95% intervals of ``regret_search_env.experiments.claims`` (``Interval.of``,
  ``paired_difference``):
  exact bounds computed by hand, and pairing by seed that an unpaired comparison would
  miss (docs/model.md section 10).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from regret_search_env import regret_search_v0
from regret_search_env.agents.analytic import ExpectedValueAgent, RegretAgent
from regret_search_env.decision import ExpectedValueModel, RegretModel
from regret_search_env.env.config import ScenarioConfig
from regret_search_env.env.observation import INDEX
from regret_search_env.env.regret_search import RegretSearchEnv
from regret_search_env.experiments.claims import Interval, paired_difference
from regret_search_env.station import (
    HAVE_LINE_KERNEL,
    METHODS,
    line_kernel,
    net_advantage_matrix,
    order_from_matrix,
    order_line,
)
from regret_search_env.station.orderings import order_paper
from regret_search_env.world import World

EV = ExpectedValueModel()
C_W = -30.0

# A regret model whose weight is exactly 1/2 at tiny p: (-ln p) ** 5 overflows the exponent,
# exp(-inf) = 0, so w = gamma0 = 0.5 and e = (Q(-0.5) + Q(0.5)) / 2 = 0 at c_H = -15,
# c_w = -30 (Q is odd). A tie in exact arithmetic and in floating point alike.
HALF_WEIGHT = RegretModel(
    alpha1=1.2, alpha2=2.7, alpha3=0.56, beta1=1.0, beta2=5.0, gamma0=0.5, gamma1=0.5
)
TINY_P = float(np.float32(1e-30))  # float32-exact, as an observation carries it


# -- exact ties are R ---------------------------------------------------------------------------
EXACT_TIES = [
    # (model, p, c_H): e = 0.0 exactly.
    pytest.param(EV, 0.5, -15.0, id="ev-p0.5-cH-15"),  # -15 - 0.5 * (-30) = 0
    pytest.param(EV, 1.0, 0.0, id="ev-p1-cH0"),
    pytest.param(HALF_WEIGHT, TINY_P, -15.0, id="regret-w0.5-cH-15"),
    pytest.param(RegretModel.preset("calibrated"), 1.0, 0.0, id="calibrated-p1-cH0"),  # w(1) Q(0)
    pytest.param(RegretModel.preset("yg"), 1.0, 0.0, id="yg-p1-cH0"),
]


@pytest.mark.parametrize(("model", "p", "c_h"), EXACT_TIES)
def test_models_choose_r_at_an_exact_tie(model, p, c_h):
    e = model.net_advantage(p, c_h, C_W)
    assert e == 0.0  # the premise: an exact tie, not a near one
    assert not model.prefers_human(p, c_h, C_W)
    assert not model.prefers_human(np.array([p, p]), c_h, C_W).any()  # vectorised too


def _observation(env, p):
    """A pending robot's observation with ``p_correct = p`` and an empty line (L = 0)."""
    env = env.unwrapped
    obs = np.zeros(env.layout.size, dtype=np.float32)
    obs[INDEX["p_correct"]] = p
    obs[INDEX["pending"]] = 1.0
    obs[INDEX["c_wrong"]] = env.config.c_wrong / env.layout.c_scale
    obs[INDEX["next_human_cost"]] = env.layout.next_human_cost(0) / env.layout.c_scale
    return obs


def _act(agent, env, p):
    return agent.act({"robot_0": _observation(env, p)})["robot_0"]


@pytest.mark.parametrize(
    ("make_agent", "human_cost", "p_tie", "p_asks"),
    [
        # EV: c_H(1) = -15, p = 0.5 is the tie; p = 0.49 asks (e = +0.3).
        pytest.param(lambda env: ExpectedValueAgent.for_env(env), -15.0, 0.5, 0.49, id="ev"),
        # Regret at c_H(1) = 0: p = 1 is the tie (w(1) Q(0) = 0); p = 0.999 asks.
        pytest.param(
            lambda env: RegretAgent.for_env(env, regret_preset="calibrated"),
            [0.0, *(-1.0 * n for n in range(1, 10))],
            1.0,
            0.999,
            id="regret-calibrated",
        ),
    ],
)
def test_analytic_agents_choose_r_at_an_exact_tie(make_agent, human_cost, p_tie, p_asks):
    env = regret_search_v0.parallel_env(
        "high_accuracy_low_cost", station="ev", c_wrong=C_W, human_cost=human_cost
    )
    agent = make_agent(env)
    c_h = float(env.unwrapped.layout.human_cost_at(_observation(env, p_tie)[None])[0])
    p32 = float(np.float32(p_tie))
    assert agent.model.net_advantage(p32, c_h, C_W) == 0.0  # the premise
    assert _act(agent, env, p_tie) == 0
    assert _act(agent, env, p_asks) == 1  # the agent does ask where e > 0


def test_regret_agent_at_a_half_weight_tie():
    """w(p) = 1/2 exactly at c_H(1) = -15: the tie is R; one unit cheaper it asks."""
    tie_env = regret_search_v0.parallel_env("high_accuracy_low_cost", human_cost=-15.0)
    cheap_env = regret_search_v0.parallel_env("high_accuracy_low_cost", human_cost=-14.0)
    for env, want in ((tie_env, 0), (cheap_env, 1)):
        agent = RegretAgent.for_env(env, model=HALF_WEIGHT)
        e = HALF_WEIGHT.net_advantage(TINY_P, env.unwrapped.layout.next_human_cost(0), C_W)
        assert (e == 0.0) if want == 0 else (e > 0.0)
        assert _act(agent, env, TINY_P) == want


@pytest.mark.parametrize("method", METHODS)
def test_station_rejects_a_robot_at_an_exact_tie(method):
    """One robot with e(1) = 0 exactly: not willing, so every ordering turns it away."""
    res = order_line([0.5], EV, -15.0, C_W, method)
    assert res.line.tolist() == [] and res.rejected.tolist() == [0] and res.value == 0.0
    # The same robot beside one that gains: only the gaining one is served.
    res = order_line([0.5, 0.2], EV, -15.0, C_W, method)
    assert res.line.tolist() == [1] and res.rejected.tolist() == [0]


# -- the paper ordering's step-3 tie rule -------------------------------------------------------
# Under expected value e(n) = c_H(n) - (1 - p) c_w, so e(n + 1) - e(n) = c_H(n + 1) - c_H(n)
# is the same for every robot at every n < M (in exact arithmetic; rounding differs per p),
# while at n = M the reference e(M + 1) := 0 gives -e(M) = -c_H(M) + (1 - p) c_w, largest for
# the highest p. Step 3 therefore puts the highest p at position M (no tie), and then fills
# positions M - 1, ..., 1 from the back with the remaining robots by the tie rule "lower p,
# then lower index": the lowest p stands at M - 1, the highest of the rest at position 1.
def paper_ev_answer(p):
    """The line docs/model.md section 5 prescribes when every robot is kept (EV)."""
    keys = sorted(range(len(p)), key=lambda r: (p[r], r))
    last = max(range(len(p)), key=lambda r: (p[r], -r))  # -e(M) largest; ties: lower index
    rest = [r for r in keys if r != last]  # filled from position M - 1 backwards
    return [*reversed(rest), last]


PAPER_CASES = [
    # (p, slope of c_H, expected line) - every robot willing at every position: M = N.
    pytest.param([0.37, 0.13, 0.89, 0.61, 0.25], -0.5, [3, 0, 4, 1, 2], id="five-distinct"),
    pytest.param([0.4, 0.1, 0.3], -1.0, [2, 1, 0], id="three-distinct"),
    pytest.param([0.3, 0.1, 0.3], -1.0, [2, 1, 0], id="equal-p-lower-index-last"),
    pytest.param([0.2, 0.2, 0.2, 0.2], -0.5, [3, 2, 1, 0], id="all-equal"),
    pytest.param([0.7, 0.51, 0.93, 0.05, 0.33, 0.18], -0.2, [0, 1, 4, 5, 3, 2], id="six"),
    # Differences e(n + 1) - e(n) equal in exact arithmetic but not in floating point: the
    # tie tolerance must still see a tie (an exact comparison gives [1, 0, 4, 3, 2] and
    # [4, 1, 2, 3, 0, 5]).
    pytest.param([0.47, 0.37, 0.55, 0.03, 0.32], -0.45, [0, 1, 4, 3, 2], id="rounding-noise-5"),
    pytest.param(
        [0.48, 0.12, 0.06, 0.51, 0.52, 0.53], -0.1, [4, 3, 0, 1, 2, 5], id="rounding-noise-6"
    ),
]


@pytest.mark.parametrize(("p", "slope", "want"), PAPER_CASES)
def test_paper_step_three_on_the_numpy_path(p, slope, want):
    assert paper_ev_answer(p) == want  # the hand-written answers follow the rule above
    e = net_advantage_matrix(p, EV, slope, C_W)
    assert (e > 0.0).all()  # everyone is willing everywhere: M = N, step 3 decides alone
    res = order_line(p, EV, slope, C_W, "paper")
    assert res.line.tolist() == want and res.rejected.tolist() == []
    res = order_from_matrix(e, np.asarray(p, dtype=np.float64), "paper")
    assert res.line.tolist() == want  # the compiled matrix kernel, where numba is there
    assert order_paper(e, np.asarray(p, dtype=np.float64)) == want  # the numpy reference


@pytest.mark.skipif(not HAVE_LINE_KERNEL, reason="the compiled line kernel needs numba")
@pytest.mark.parametrize(("p", "slope", "want"), PAPER_CASES)
@pytest.mark.parametrize("monotone", [False, True])
def test_paper_step_three_on_the_compiled_kernel(p, slope, want, monotone):
    """The environment's kernel, called as the fast step calls it (expected value: kind 1)."""
    m = len(p)
    probs = np.asarray(p, dtype=np.float64)
    costs = slope * np.arange(1, m + 1, dtype=np.float64)
    out = np.full(m, -1, dtype=np.int64)
    size = line_kernel(
        1, 0, np.arange(m, dtype=np.int64), np.zeros(m, dtype=np.int64),
        probs[:, None], probs[:, None], costs, np.full(m, C_W), monotone, out,
    )  # fmt: skip
    assert size == m and out.tolist() == want


@pytest.mark.skipif(not HAVE_LINE_KERNEL, reason="the compiled line kernel needs numba")
def test_kernel_paper_tie_rule_through_the_environment_cells():
    """Candidates in another order and on other cells: indices into ``cand`` come back."""
    p = [0.37, 0.13, 0.89, 0.61, 0.25]
    # Robot r stands on cell 2; its p sits in column 2 of a (R, 3) map; candidates reversed.
    cand = np.array([4, 3, 2, 1, 0], dtype=np.int64)
    p_map = np.zeros((5, 3))
    p_map[:, 2] = p
    costs = -0.5 * np.arange(1, 6, dtype=np.float64)
    out = np.full(5, -1, dtype=np.int64)
    size = line_kernel(
        1, 0, cand, np.full(5, 2, dtype=np.int64), p_map, p_map, costs, np.full(5, C_W), True, out
    )
    robots = [int(cand[i]) for i in out[:size]]
    # Robot ids as in the five-distinct case; the tie rule's "lower index" is the
    # candidate's index, which only matters for equal p (none here).
    assert robots == [3, 0, 4, 1, 2]


def test_paper_tie_rule_in_the_environment():
    """Five robots ask at once (EV station): the first line is the hand-derived one."""
    # Every start cell reads "present" with a different prior, so p_r = d q / (d q + (1 - a)
    # (1 - q)) differs per robot; no cell holds an object (K = 0).
    priors = np.array([0.12, 0.05, 0.2, 0.15, 0.08]).reshape(5, 1, 1) * np.ones((5, 1, 2))
    world = World.from_arrays(priors, np.zeros((5, 1, 2), bool), np.ones((5, 1, 2), bool))
    cfg = ScenarioConfig.from_scenario(
        "high_accuracy_low_cost", n_robots=5, region_shape=(1, 2), n_objects=0, human_cost=-0.5
    )
    env = RegretSearchEnv(cfg, station="ev", world=world)
    env.reset(seed=0)
    p = [env.pending_p(r) for r in range(5)]
    assert len(set(p)) == 5 and (net_advantage_matrix(p, EV, -0.5, C_W) > 0.0).all()
    env.step({a: 1 for a in env.agents})
    assert env.history[0].requests == [0, 1, 2, 3, 4] and env.history[0].rejections == []
    # Highest p (the highest prior, robot 2) last; the others from the back by ascending p.
    assert env.history[0].line == paper_ev_answer(p) == [3, 0, 4, 1, 2]


def test_paper_keeps_then_orders_by_the_tie_rule():
    """M < N: step 2 drops the lowest e(M) (highest p), then step 3 as above."""
    p = [0.37, 0.13, 0.89, 0.61]
    # c_H(n) = -n: e(4) = 26.1 - 30 p - 4 < 0 only for p = 0.89 -> M = 3 (all willing at 3).
    res = order_line(p, EV, -1.0, C_W, "paper")
    assert res.rejected.tolist() == [2]
    assert res.line.tolist() == [0, 1, 3]  # 0.61 last, then 0.13 at 2, 0.37 at 1


# -- the intervals of regret_search_env.experiments.claims -------------------------------------
T975 = {n: float(stats.t.ppf(0.975, n - 1)) for n in range(2, 12)}


def test_interval_of_exact_bounds():
    # x = 1, 2, 1, 3: mean 7/4, squared deviations 9/16 + 1/16 + 9/16 + 25/16 = 11/4,
    # sample variance (n - 1 = 3) 11/12.
    iv = Interval.of([1.0, 2.0, 1.0, 3.0])
    half = T975[4] * math.sqrt(11.0 / 12.0) / math.sqrt(4.0)
    assert iv.n == 4 and iv.mean == 1.75
    assert iv.lo == pytest.approx(1.75 - half, rel=1e-12)
    assert iv.hi == pytest.approx(1.75 + half, rel=1e-12)
    assert iv.lo == pytest.approx(0.226520, abs=1e-6)  # 3.182446 * 0.957427 / 2 = 1.523480
    assert iv.hi == pytest.approx(3.273480, abs=1e-6)
    # Two values: t(0.975, 1) = 12.706; -2 and 2: mean 0, sd sqrt(8), half 12.706 * 2.
    iv = Interval.of([-2.0, 2.0])
    assert iv.mean == 0.0 and iv.hi == pytest.approx(2.0 * T975[2], rel=1e-12) == -iv.lo
    assert iv.hi == pytest.approx(25.4124, abs=1e-4)


def test_interval_of_degenerate_samples():
    iv = Interval.of([4.5])
    assert (iv.mean, iv.lo, iv.hi, iv.n) == (4.5, 4.5, 4.5, 1)
    iv = Interval.of([3.0, 3.0, 3.0])  # no spread: a point interval
    assert (iv.mean, iv.lo, iv.hi, iv.n) == (3.0, 3.0, 3.0, 3)
    iv = Interval.of([])
    assert iv.n == 0 and math.isnan(iv.mean)


def _runs(metric, a_values, b_values, a_seeds=None, b_seeds=None, scenario="s"):
    runs = []
    for team, values, seeds in (("regret", a_values, a_seeds), ("ev", b_values, b_seeds)):
        for seed, v in zip(seeds or range(len(values)), values, strict=True):
            runs.append({"scenario": scenario, "team": team, "seed": seed, "metrics": {metric: v}})
    return runs


def test_paired_difference_exact_bounds_and_pairing_by_seed():
    # Per seed 3, 5, 7, 9: regret - ev = -11 + 10, -14 + 12, -16 + 15, -11 + 8 = -1, -2, -1, -3:
    # mean -7/4 and, as in test_interval_of_exact_bounds, sample variance 11/12.
    regret = {3: -11.0, 5: -14.0, 7: -16.0, 9: -11.0, 11: -100.0}  # seed 11: regret only
    ev = {9: -8.0, 7: -15.0, 5: -12.0, 3: -10.0, 1: -50.0}  # seed 1: ev only; other order
    metric = "team_cost"  # a metric with no natural bounds
    runs = _runs(metric, list(regret.values()), list(ev.values()), list(regret), list(ev))
    runs += _runs(metric, [1e6], [-1e6], [3], [3], scenario="other")  # another scenario
    diff = paired_difference(runs, "s", metric)
    half = T975[4] * math.sqrt(11.0 / 12.0) / 2.0
    assert diff.n == 4 and diff.mean == -1.75  # (-1 - 2 - 1 - 3) / 4
    assert diff.lo == pytest.approx(-1.75 - half, rel=1e-12)
    assert diff.hi == pytest.approx(-1.75 + half, rel=1e-12)
    # b - a is the mirror image.
    back = paired_difference(runs, "s", metric, a="ev", b="regret")
    assert back.mean == 1.75 and back.lo == pytest.approx(-diff.hi, rel=1e-12)
    assert paired_difference(runs, "s", metric, a="regret", b="never") is None


def test_paired_interval_excludes_zero_where_unpaired_would_not():
    """Worlds vary a lot, the teams differ a little but on every seed: pairing sees it."""
    world = [-4000.0, -3500.0, -5200.0, -4400.0, -3900.0, -4800.0, -4100.0, -3600.0]
    gap = [12.0, 9.0, 11.0, 14.0, 10.0, 13.0, 8.0, 11.0]  # regret costs more on every seed
    regret = [w - g for w, g in zip(world, gap, strict=True)]
    runs = _runs("team_cost", regret, world)
    diff = paired_difference(runs, "s", "team_cost")
    n = len(world)
    mean_gap = sum(gap) / n  # 11.0
    var_gap = sum((g - mean_gap) ** 2 for g in gap) / (n - 1)  # 28 / 7 = 4
    half = T975[n] * math.sqrt(var_gap / n)
    assert diff.mean == pytest.approx(-mean_gap, rel=1e-12)
    assert diff.lo == pytest.approx(-mean_gap - half, rel=1e-12)
    assert diff.hi == pytest.approx(-mean_gap + half, rel=1e-12)
    assert diff.hi < 0.0  # paired: regret's cost is more negative beyond doubt (-11 +- 1.7)
    # Unpaired (Welch) on the same numbers: the world-to-world spread swamps the gap.
    welch = stats.ttest_ind(regret, world, equal_var=False).confidence_interval(0.95)
    assert welch.low < 0.0 < welch.high
    # And the two teams' own intervals overlap (what a table of means would show).
    ia, ib = Interval.of(regret), Interval.of(world)
    assert ia.hi > ib.lo and ib.hi > ia.lo
