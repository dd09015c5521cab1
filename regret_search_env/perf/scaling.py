"""``regret-search perf scaling``: how the step time grows with robots and region size.

Steps the environment (regret team, ``high_accuracy_low_cost`` mechanics, DP planner with
h = 10) for

* 10, 100 and 1,000 robots on 10 x 10 regions (``K`` = 10 objects per robot), and
* 10 x 10, 20 x 20 and 30 x 30 regions with 10 robots (``K`` = 10% of the cells), and
* 50 x 50, 100 x 100 and 200 x 200 regions with one robot (``K`` = 10% of the cells): the
  memory of large regions, which the planner's distances by cell offset keep ``O(H W)``
  (full ``(H W)^2`` matrices would take 2 GiB at 70 x 70 and 12 GiB at 200 x 200),

each in a fresh process, so that its peak resident memory (``resource.getrusage``) is its
own. Memory is reported three ways: the peak RSS of the process (the interpreter and the
compiled kernels included), the peak of the environment's own allocations (``tracemalloc``
over building it, a reset and a few steps, measured apart from the timed steps) and
:func:`~regret_search_env.env.config.estimate_memory`, the estimate the configuration is
checked against (:data:`~regret_search_env.env.config.MEMORY_LIMIT_BYTES`). It reports the
step time (after the first step, which builds every robot's DP tables and is reported
apart) and robot-steps per second, where the time goes (planner, station, the rest of the
step; and, beside the step, the robots' own decisions), the planner's work, the memory of
the planner's per-robot tables, and the fitted growth exponent (least squares on log step
time against log robots, log cells).

``--json`` prints one machine-readable object instead of the tables.
"""

from __future__ import annotations

import multiprocessing
import resource
import time
import tracemalloc
from typing import Any

import numpy as np
from rich.console import Console

from regret_search_env.perf.env import timed_steps
from regret_search_env.tables import FitTable

ROBOTS = (10, 100, 1000)
REGIONS = ((10, 10), (20, 20), (30, 30))
#: Regions of the one-robot memory configurations.
LARGE_REGIONS = ((50, 50), (100, 100), (200, 200))


def _rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


def _make(n_robots: int, region: tuple[int, int]) -> tuple[Any, Any]:
    from regret_search_env.agents import make_team

    cells = region[0] * region[1]
    return make_team(
        "regret",
        "high_accuracy_low_cost",
        n_robots=n_robots,
        region_shape=region,
        n_objects=max(1, n_robots * cells // 10),
    )


def traced_peak_mib(n_robots: int, region: tuple[int, int], steps: int = 5, seed: int = 0) -> float:
    """Peak MiB that ``tracemalloc`` sees while building the env, resetting and stepping it."""
    tracemalloc.start()
    try:
        env, agent = _make(n_robots, region)
        obs, _ = env.reset(seed=seed)
        agent.reset(seed)
        for _ in range(steps):
            if env.agents:
                obs, *_ = env.step(agent.act(obs))
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def run_config(n_robots: int, region: tuple[int, int], steps: int, seed: int = 0) -> dict[str, Any]:
    """Step one configuration (in the calling process) and measure it."""
    from regret_search_env.env.config import estimate_memory

    rss_before = _rss_mib()
    cells = region[0] * region[1]
    env, agent = _make(n_robots, region)
    # Warm-up: load (or compile) the kernels; then a fresh episode is measured.
    obs, _ = env.reset(seed=seed + 1)
    for _ in range(3):
        if env.agents:
            obs, *_ = env.step(agent.act(obs))
    start = time.perf_counter()
    obs, _ = env.reset(seed=seed)
    reset_seconds = time.perf_counter() - start
    agent.reset(seed)
    memo = env.planner_memo
    if memo is not None:
        memo.counters[:] = 0
    # The first step builds every robot's DP tables (later steps update them): timed apart.
    t0 = time.perf_counter()
    obs, *_ = env.step(agent.act(obs))
    first_step = time.perf_counter() - t0
    base = dict(env.timings)
    stepping, done, acting = timed_steps(env, agent, obs, steps)
    tm = {k: v - base[k] for k, v in env.timings.items()}
    work = memo.work() if memo is not None else {}
    memo_bytes = sum(a.nbytes for a in (memo.values, memo.links, memo.bound)) if memo else 0
    tables = sum(a.nbytes for a in env.planner.scan_tables() if isinstance(a, np.ndarray))
    step_s = stepping / done
    cfg = env.config
    estimate = estimate_memory(n_robots, region, cfg.layout, cfg.horizon, cfg.max_steps)
    index_bytes = 2 if cells < 2**15 else 4
    peak_rss = _rss_mib()  # before the traced run, which builds a second environment
    traced = traced_peak_mib(n_robots, region, seed=seed)
    return {
        "n_robots": n_robots,
        "region": list(region),
        "cells_per_region": cells,
        "steps": done,
        "step_seconds": step_s,
        "robot_steps_per_s": n_robots / step_s,
        "reset_seconds": reset_seconds,
        "first_step_seconds": first_step,
        "agent_seconds_per_step": acting / done,
        "split": {
            "planner": tm["planner"] / tm["total"],
            "station": tm["station"] / tm["total"],
            "bookkeeping": 1.0 - (tm["planner"] + tm["station"]) / tm["total"],
        },
        "planner_calls_per_step": work.get("calls", 0) / done,
        "maxplus_ops_per_step_dense": work.get("dense_ops", 0) / done,
        "maxplus_ops_per_step_evaluated": work.get("ops", 0) / done,
        "planner_tables_mib": memo_bytes / 2**20,
        "scan_tables_mib": tables / 2**20,
        "rss_before_mib": rss_before,
        "peak_rss_mib": peak_rss,
        "traced_peak_mib": traced,
        "estimate_mib": sum(estimate.values()) / 2**20,
        # What full matrices (distances, costs, the kernel's two scan tables) of one
        # region would take: cells^2 * (3 float64 + one index).
        "dense_matrices_mib_before": cells * cells * (24 + index_bytes) / 2**20,
    }


def _isolated(args: tuple[int, tuple[int, int], int]) -> dict[str, Any]:
    return run_config(*args)


def fit_exponent(x: list[float], y: list[float]) -> float:
    """Slope of ``log y`` against ``log x`` (least squares)."""
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def measure(quick: bool = False, isolate: bool = True) -> dict[str, Any]:
    """Run every configuration (each in a fresh process unless ``isolate`` is False)."""
    steps = 20 if quick else 150
    configs = [(r, (10, 10), steps) for r in ROBOTS] + [(10, g, steps) for g in REGIONS[1:]]
    if quick:
        configs = [(r, g, s) for r, g, s in configs if r <= 100 and g[0] <= 20]
    configs += [(1, g, steps) for g in LARGE_REGIONS]  # fast: one robot
    results = []
    for cfg in configs:
        if isolate:
            ctx = multiprocessing.get_context("spawn")
            with ctx.Pool(1) as pool:
                results.append(pool.apply(_isolated, (cfg,)))
        else:
            results.append(run_config(*cfg))
    by_robots = [r for r in results if r["region"] == [10, 10]]
    by_region = [r for r in results if r["n_robots"] == 10]
    return {
        "configs": results,
        "exponent_robots": fit_exponent(
            [r["n_robots"] for r in by_robots], [r["step_seconds"] for r in by_robots]
        ),
        "exponent_cells": fit_exponent(
            [r["cells_per_region"] for r in by_region], [r["step_seconds"] for r in by_region]
        ),
        "exponent_robots_per_robot_step": fit_exponent(
            [r["n_robots"] for r in by_robots],
            [r["step_seconds"] / r["n_robots"] for r in by_robots],
        ),
    }


def report(results: dict[str, Any], console: Console | None = None) -> None:
    """Print the results as a table."""
    console = console or Console()
    t = FitTable("Step time against robots and region size (regret team, DP h = 10)", keys=2)
    for col in (
        "robots",
        "region",
        "µs/step",
        "robot-steps/s",
        "planner",
        "station",
        "rest",
        "agent µs/step",
        "1st step ms",
        "plans/step",
        "dense ops/step",
        "ops done/step",
        "DP tables MiB",
        "traced MiB",
        "estimate MiB",
        "peak RSS MiB",
    ):
        t.add_column(col)
    for r in results["configs"]:
        s = r["split"]
        t.add_row(
            str(r["n_robots"]),
            "x".join(map(str, r["region"])),
            f"{r['step_seconds'] * 1e6:,.0f}",
            f"{r['robot_steps_per_s']:,.0f}",
            f"{s['planner']:.0%}",
            f"{s['station']:.0%}",
            f"{s['bookkeeping']:.0%}",
            f"{r['agent_seconds_per_step'] * 1e6:,.0f}",
            f"{r['first_step_seconds'] * 1e3:,.1f}",
            f"{r['planner_calls_per_step']:,.1f}",
            f"{r['maxplus_ops_per_step_dense']:,.0f}",
            f"{r['maxplus_ops_per_step_evaluated']:,.0f}",
            f"{r['planner_tables_mib'] + r['scan_tables_mib']:,.1f}",
            f"{r['traced_peak_mib']:,.1f}",
            f"{r['estimate_mib']:,.0f}",
            f"{r['peak_rss_mib']:,.0f}",
        )
    console.print(t)
    large = [r for r in results["configs"] if r["n_robots"] == 1]
    if large:
        console.print(
            "one robot, full (H W)^2 matrices would take: "
            + ", ".join(
                "x".join(map(str, r["region"]))
                + f" {r['dense_matrices_mib_before'] / 1024:,.1f} GiB"
                for r in large
            )
            + " (the offset tables fit within the traced MiB above)"
        )
    console.print(
        f"fitted exponents: step time ~ robots^{results['exponent_robots']:.2f} "
        f"(per robot-step: robots^{results['exponent_robots_per_robot_step']:.2f}), "
        f"~ cells^{results['exponent_cells']:.2f}"
    )
