"""``regret-search perf station``: how fast and how good are the station's orderings?

Prints, for random lines drawn like the paper's scenarios (posteriors ``p_r`` of robots
whose sensors read the priors ``U[0, 0.2]``):

1. time per call of every method for ``N = 4..8`` (brute force included), and the speed-up
   of ``"optimal"`` over ``"brute_force"`` at ``N = 8`` with the values checked identical;
2. time per call of ``"paper"`` and ``"optimal"`` (and ``"sorted"`` where available) for
   ``N = 10, 100, 1000``;
3. the optimality gap of ``"paper"`` against ``"optimal"`` for both paper scenarios and both
   station models: the share of instances where it is optimal, the mean and worst gap
   relative to the optimal ``G``.

``--json`` prints one machine-readable object instead of the tables.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from rich.console import Console

from regret_search_env.beliefs import posterior_correct
from regret_search_env.decision import DEFAULT_PRESET, ExpectedValueModel, RegretModel
from regret_search_env.station import METHODS, net_advantage_matrix, order_from_matrix, order_line
from regret_search_env.tables import FitTable

#: (sensor a, sensor d, human-cost slope) of the two paper scenarios (docs/model.md section 8).
PAPER_LINES = {
    "high_accuracy_low_cost": (0.7, 0.7, -1.5),
    "low_accuracy_high_cost": (0.5, 0.5, -10.0),
}
C_W = -30.0


def draw_line(rng: np.random.Generator, n: int, a: float, d: float) -> np.ndarray:
    """``p_r`` of ``n`` robots that each observed one cell of a paper-scenario world."""
    q = rng.uniform(0.0, 0.2, n)
    present = rng.random(n) < q
    reads_present = np.where(present, rng.random(n) < d, rng.random(n) >= a)
    return posterior_correct(q, a, d, reads_present)


def time_per_call(
    fn: Callable[[], Any], min_seconds: float = 0.2, max_calls: int = 10_000
) -> float:
    """Median seconds per call over at least ``min_seconds`` of calls (batched, 5 rounds)."""
    fn()  # warm-up
    start = time.perf_counter()
    fn()
    once = max(time.perf_counter() - start, 1e-7)
    batch = int(min(max_calls, max(1, min_seconds / 5 / once)))
    rounds = []
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(batch):
            fn()
        rounds.append((time.perf_counter() - start) / batch)
    return float(np.median(rounds))


def measure(quick: bool = False, seed: int = 0) -> dict[str, Any]:
    """Run every measurement and return the results as a JSON-serialisable dict."""
    rng = np.random.default_rng(seed)
    regret = RegretModel.preset(DEFAULT_PRESET)
    budget = 0.05 if quick else 0.3
    a, d, slope = PAPER_LINES["high_accuracy_low_cost"]
    small: dict[str, dict[str, float]] = {}
    for n in range(4, 9):
        p = draw_line(rng, n, a, d)
        small[str(n)] = {
            m: time_per_call(lambda m=m, p=p: order_line(p, regret, slope, C_W, m), budget)
            for m in METHODS
        }
    # The algorithms alone, from the same precomputed net-advantage matrix (the part that
    # differs between methods; validation and the matrix cost the same for all of them).
    p8 = draw_line(rng, 8, a, d)
    e8 = net_advantage_matrix(p8, regret, slope, C_W)
    algorithm_n8 = {
        m: time_per_call(lambda m=m: order_from_matrix(e8, p8, m), budget)
        for m in ("optimal", "sorted", "brute_force")
        if m in METHODS
    }
    identical = all(
        order_line(pp, model, slope, C_W, "optimal").value
        == order_line(pp, model, slope, C_W, "brute_force").value
        for pp in [p8, *[draw_line(rng, 8, a, d) for _ in range(20)]]
        for model in (regret, ExpectedValueModel())
    )
    large_methods = [m for m in ("paper", "optimal", "sorted") if m in METHODS]
    large: dict[str, dict[str, float]] = {}
    for n in (10, 100, 1000):
        p = draw_line(rng, n, a, d)
        s = slope / n * 10  # keep a long line long: the cost per position shrinks with N
        large[str(n)] = {
            m: time_per_call(lambda m=m, p=p, s=s: order_line(p, regret, s, C_W, m), budget)
            for m in large_methods
        }
    gaps: dict[str, dict[str, float]] = {}
    shares = []
    n_instances = 300 if quick else 2000
    for scen, (a_s, d_s, slope_s) in PAPER_LINES.items():
        for name, model in (("regret", regret), ("ev", ExpectedValueModel())):
            rel = []
            for _ in range(n_instances):
                p = draw_line(rng, int(rng.integers(1, 11)), a_s, d_s)
                opt = order_line(p, model, slope_s, C_W, "optimal").value
                pap = order_line(p, model, slope_s, C_W, "paper").value
                rel.append(0.0 if opt <= 0 else (opt - pap) / opt)
            rel_arr = np.asarray(rel)
            share = float(np.mean(rel_arr <= 1e-9))
            shares.append(share)
            gaps[f"{scen}/{name}"] = {
                "optimal_share": share,
                "mean_gap": float(rel_arr.mean()),
                "worst_gap": float(rel_arr.max()),
                "instances": n_instances,
            }
    return {
        "seconds_per_call_small": small,
        "seconds_per_call_large": large,
        "speedup_vs_brute_force_n8": algorithm_n8["brute_force"] / algorithm_n8["optimal"],
        "speedup_vs_brute_force_n8_full_call": small["8"]["brute_force"] / small["8"]["optimal"],
        "seconds_per_ordering_n8": algorithm_n8,
        "optimal_equals_brute_force_n8": identical,
        "optimal_seconds_n1000": large["1000"]["optimal"],
        "paper_optimal_share": float(np.mean(shares)),
        "paper_gap": gaps,
        "regret_preset": DEFAULT_PRESET,
    }


def report(results: dict[str, Any], console: Console | None = None) -> None:
    """Print the results as tables."""
    console = console or Console()
    t = FitTable("Seconds per call, N = 4..8 (regret station)")
    t.add_column("N", justify="right")
    for m in METHODS:
        t.add_column(m)
    for n, row in results["seconds_per_call_small"].items():
        t.add_row(n, *[f"{row[m]:.2e}" for m in METHODS])
    console.print(t)
    console.print(
        "optimal vs brute force at N = 8, ordering from the same matrix: "
        f"[bold]{results['speedup_vs_brute_force_n8']:.0f}x[/] faster "
        f"({results['seconds_per_ordering_n8']['optimal'] * 1e6:.0f} us vs "
        f"{results['seconds_per_ordering_n8']['brute_force'] * 1e3:.1f} ms); whole "
        f"order_line call: {results['speedup_vs_brute_force_n8_full_call']:.0f}x; "
        f"identical values: {results['optimal_equals_brute_force_n8']}"
    )
    large = results["seconds_per_call_large"]
    t = FitTable("Seconds per call, long lines")
    t.add_column("N", justify="right")
    methods = list(next(iter(large.values())))
    for m in methods:
        t.add_column(m)
    for n, row in large.items():
        t.add_row(n, *[f"{row[m]:.2e}" for m in methods])
    console.print(t)
    t = FitTable("Optimality gap of 'paper' against 'optimal' (lines of 1..10 robots)")
    for col in ("scenario / station", "optimal share", "mean gap", "worst gap", "instances"):
        t.add_column(col)
    for key, g in results["paper_gap"].items():
        t.add_row(
            key,
            f"{g['optimal_share']:.1%}",
            f"{g['mean_gap']:.2e}",
            f"{g['worst_gap']:.2e}",
            str(g["instances"]),
        )
    console.print(t)
