"""``regret-search perf planner``: the compiled DP kernel against the numpy reference.

The DP of docs/model.md section 7 is, per level, a max-plus matrix-vector product on the unvisited
set ``A``: ``(h - 1) |A|^2`` max-plus operations (an addition and a comparison) per planner
call for the straightforward DP on ``A``. This benchmark replays, in one run:

``episode``
    every planner call of whole episodes of ``high_accuracy_low_cost`` (ten robots, 10 x 10
    cells, h = 10) and ``path_planning`` (one robot, 20 x 20 cells, h = 50), recorded from
    the reference environment;
``random``
    random states of a 10 x 10 region (``|A|`` uniform in 10..99, random costs).

and times, on the same states, the numpy reference (:meth:`DPPlanner.reference_next_cell`,
the DP on ``A``; and for the episodes also the full-matrix :meth:`DPPlanner.values`
broadcast), the kernel planning afresh at every call (:meth:`DPPlanner.next_cell`) and the
kernel as the environment runs it (:meth:`DPPlanner.next_cells` for all robots moving in a
step, reusing their tables). Every choice is checked identical. It reports the speed-ups,
the max-plus operations per call and per environment step, and the operations per second
achieved, against a measured single-core peak: a compiled max-plus loop on a matrix that
stays in L1 cache (with ``fastmath``; LLVM does not vectorise its max-reduction here, so
the rate of vectorised additions alone is printed too, as the SIMD ceiling).

``--json`` prints one machine-readable object instead of the tables.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from rich.console import Console

from regret_search_env.agents import make_team, run_episode
from regret_search_env.planning import DPPlanner
from regret_search_env.tables import FitTable


def record_calls(scenario: str, seeds: list[int], max_steps: int | None) -> dict[str, Any]:
    """Every planner call of the env's episodes: ``(step, robot, cur, A, l)``.

    Recorded through the environment's ``plan_hook`` (robots with an empty ``A`` make no
    call and are skipped).
    """
    calls: list[tuple[int, int, int, np.ndarray, np.ndarray]] = []
    planner: DPPlanner | None = None
    for seed in seeds:
        env, agent = make_team("regret", scenario)
        assert isinstance(env.planner, DPPlanner)
        planner = env.planner

        def recorder(robot, cur, unvisited, cost, env=env, seed=seed):
            if unvisited.any():
                calls.append((seed * 100_000 + env.step_count, robot, cur, unvisited, cost))

        env.plan_hook = recorder
        run_episode(env, agent, seed=seed, max_steps=max_steps)
    assert planner is not None
    return {"planner": planner, "calls": calls}


def _seconds(fn: Callable[[], Any], repeat: int) -> float:
    """Best of ``repeat`` runs of ``fn`` (seconds)."""
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return float(best)


def dense_ops(horizon: int, size: int) -> int:
    """Max-plus operations of the straightforward DP on ``A`` for one call."""
    return (horizon - 1) * size * size if size >= 2 else 0


def measure_episodes(
    scenario: str, seeds: list[int], max_steps: int | None, repeat: int, full_matrix: bool
) -> dict[str, Any]:
    """Reference vs kernel on the recorded calls of one scenario."""
    rec = record_calls(scenario, seeds, max_steps)
    planner: DPPlanner = rec["planner"]
    calls = rec["calls"]
    h = planner.horizon
    want = [planner.reference_next_cell(c, a, cost) for _, _, c, a, cost in calls]

    def reference() -> None:
        for _, _, c, a, cost in calls:
            planner.reference_next_cell(c, a, cost)

    def values_broadcast() -> None:
        for *_, a, cost in calls:
            planner.values(a, cost)

    def kernel_fresh() -> list[int | None]:
        return [planner.next_cell(c, a, cost) for _, _, c, a, cost in calls]

    # The environment's use: all robots moving in a step in one call, tables reused.
    n_robots = max(r for _, r, *_ in calls) + 1
    steps: dict[int, list[int]] = {}
    for i, (step, *_) in enumerate(calls):
        steps.setdefault(step, []).append(i)
    groups = list(steps.values())
    cells = np.zeros(n_robots, dtype=np.int64)
    visited = np.zeros((n_robots, planner.n_cells), dtype=bool)
    costs = np.zeros((n_robots, planner.n_cells))
    memo = planner.memo(n_robots)
    episode = [step // 100_000 for step, *_ in calls]
    episode_starts = {i for i in range(len(calls)) if i == 0 or episode[i] != episode[i - 1]}

    def kernel_memo() -> list[int]:
        memo.counters[:] = 0
        out: list[int] = []
        for group in groups:
            if group[0] in episode_starts:
                memo.clear()
            robots = []
            for i in group:
                _, r, c, a, cost = calls[i]
                cells[r], visited[r], costs[r] = c, ~a, cost
                robots.append(r)
            out.extend(planner.next_cells(cells, visited, costs, robots, memo).tolist())
        return out

    got_fresh = kernel_fresh()
    got_memo = [None if x < 0 else x for x in kernel_memo()]
    work = memo.work()
    t_ref = _seconds(reference, repeat)
    t_full = _seconds(values_broadcast, max(1, repeat // 2)) if full_matrix else None
    t_fresh = _seconds(kernel_fresh, repeat)
    t_memo = _seconds(kernel_memo, repeat)
    ops = sum(dense_ops(h, int(a.sum())) for _, _, _, a, _ in calls)
    n_calls, n_steps = len(calls), len(groups)
    return {
        "scenario": scenario,
        "region": list(planner.region_shape),
        "horizon": h,
        "calls": n_calls,
        "env_steps_with_moves": n_steps,
        "identical_fresh": got_fresh == want,
        "identical_env": got_memo == want,
        "seconds_per_call": {
            "reference": t_ref / n_calls,
            "values_full_matrix": None if t_full is None else t_full / n_calls,
            "kernel_fresh": t_fresh / n_calls,
            "kernel_env": t_memo / n_calls,
        },
        "seconds_per_env_step": {
            "reference": t_ref / n_steps,
            "values_full_matrix": None if t_full is None else t_full / n_steps,
            "kernel_fresh": t_fresh / n_steps,
            "kernel_env": t_memo / n_steps,
        },
        "speedup": {"kernel_fresh": t_ref / t_fresh, "kernel_env": t_ref / t_memo},
        "maxplus_ops_per_call": ops / n_calls,
        "maxplus_ops_per_env_step": ops / n_steps,
        "kernel_env_ops_evaluated_per_call": work["ops"] / n_calls,
        "kernel_env_rows_per_call": work["rows"] / n_calls,
        "ops_per_second": {
            "reference": ops / t_ref,
            "kernel_env_dense_equivalent": ops / t_memo,
            "kernel_env_evaluated": work["ops"] / t_memo,
        },
    }


def measure_random(n_states: int, repeat: int, seed: int = 0) -> dict[str, Any]:
    """Reference vs kernel (afresh) on random states of a 10 x 10 region, h = 10."""
    rng = np.random.default_rng(seed)
    planner = DPPlanner((10, 10), 10, -2.0)
    states = []
    for _ in range(n_states):
        size = int(rng.integers(10, 100))
        unvisited = np.zeros(100, dtype=bool)
        unvisited[rng.choice(100, size, replace=False)] = True
        states.append((int(rng.integers(100)), unvisited, -30.0 * rng.random(100)))
    want = [planner.reference_next_cell(*s) for s in states]
    got = [planner.next_cell(*s) for s in states]
    t_ref = _seconds(lambda: [planner.reference_next_cell(*s) for s in states], repeat)
    t_fast = _seconds(lambda: [planner.next_cell(*s) for s in states], repeat)
    ops = sum(dense_ops(10, int(s[1].sum())) for s in states)
    return {
        "states": n_states,
        "identical": got == want,
        "seconds_per_call": {"reference": t_ref / n_states, "kernel_fresh": t_fast / n_states},
        "speedup": t_ref / t_fast,
        "maxplus_ops_per_call": ops / n_states,
        "ops_per_second": {"reference": ops / t_ref, "kernel_fresh_dense_equivalent": ops / t_fast},
    }


def single_core_peak(repeat: int = 5) -> dict[str, float]:
    """Max-plus operations per second of one core: numpy broadcast and a compiled loop."""
    import numba

    @numba.njit(fastmath=True, cache=False)
    def maxplus(matrix, vector, out, reps):
        m = matrix.shape[0]
        for _ in range(reps):
            for i in range(m):
                best = -np.inf
                for j in range(m):
                    best = max(best, matrix[i, j] + vector[j])
                out[i] = best
            vector[0] = out[m - 1] * 0.5  # a dependency between repetitions
        return out

    rng = np.random.default_rng(0)
    m = 64  # 32 KiB: stays in L1
    matrix = -rng.random((m, m))
    vector = -rng.random(m)
    out = np.empty(m)
    maxplus(matrix, vector, out, 1)
    reps = 20_000
    t = _seconds(lambda: maxplus(matrix, vector, out, reps), repeat)
    numba_peak = reps * m * m / t

    @numba.njit(fastmath=True, cache=False)
    def add_sum(values, reps):
        total = 0.0
        for _ in range(reps):
            for i in range(values.shape[0]):
                total += values[i]
        return total

    flat = rng.random(1024)
    add_sum(flat, 1)
    t_add = _seconds(lambda: add_sum(flat, 50_000), repeat)
    big = -rng.random((100, 100))
    v = -rng.random(100)
    reps_np = 2000
    t_np = _seconds(lambda: [np.max(big + v[None, :], axis=1) for _ in range(reps_np)], repeat)
    return {
        "compiled_loop": numba_peak,
        "numpy_broadcast_100x100": reps_np * 100 * 100 / t_np,
        "simd_additions": 50_000 * 1024 / t_add,
    }


def measure(quick: bool = False) -> dict[str, Any]:
    """Run every measurement; return a JSON-serialisable dict."""
    repeat = 2 if quick else 3
    return {
        "episodes": {
            "high_accuracy_low_cost": measure_episodes(
                "high_accuracy_low_cost", [0] if quick else [0, 1], 40 if quick else None, repeat,
                full_matrix=True,
            ),
            "path_planning": measure_episodes(
                "path_planning", [0], 60 if quick else None, repeat, full_matrix=False
            ),
        },
        "random": measure_random(50 if quick else 400, repeat),
        "single_core_peak_ops_per_second": single_core_peak(2 if quick else 5),
    }  # fmt: skip


def report(results: dict[str, Any], console: Console | None = None) -> None:
    """Print the results as tables."""
    console = console or Console()
    peak = results["single_core_peak_ops_per_second"]
    t = FitTable("DP planner: numpy reference vs compiled kernel (same run, same states)")
    for col in (
        "workload",
        "calls",
        "max-plus ops/call",
        "ops/env step",
        "reference µs/call",
        "kernel afresh",
        "kernel (env)",
        "speed-up afresh",
        "speed-up env",
        "identical",
    ):
        t.add_column(col)
    for name, r in results["episodes"].items():
        s = r["seconds_per_call"]
        t.add_row(
            f"{name} (h={r['horizon']})",
            str(r["calls"]),
            f"{r['maxplus_ops_per_call']:,.0f}",
            f"{r['maxplus_ops_per_env_step']:,.0f}",
            f"{s['reference'] * 1e6:,.1f}",
            f"{s['kernel_fresh'] * 1e6:,.1f}",
            f"{s['kernel_env'] * 1e6:,.2f}",
            f"{r['speedup']['kernel_fresh']:,.1f}x",
            f"{r['speedup']['kernel_env']:,.0f}x",
            str(r["identical_fresh"] and r["identical_env"]),
        )
    r = results["random"]
    t.add_row(
        "random 10x10 (h=10)",
        str(r["states"]),
        f"{r['maxplus_ops_per_call']:,.0f}",
        "-",
        f"{r['seconds_per_call']['reference'] * 1e6:,.1f}",
        f"{r['seconds_per_call']['kernel_fresh'] * 1e6:,.1f}",
        "-",
        f"{r['speedup']:,.1f}x",
        "-",
        str(r["identical"]),
    )
    console.print(t)
    t = FitTable("Max-plus operations per second (one core)")
    for col in ("what", "ops/s", "of the compiled peak"):
        t.add_column(col)
    rows = [
        ("peak: compiled max-plus loop, L1-resident", peak["compiled_loop"]),
        ("peak: numpy broadcast 100 x 100", peak["numpy_broadcast_100x100"]),
        ("ceiling: vectorised additions alone (no max)", peak["simd_additions"]),
    ]
    for name, r in results["episodes"].items():
        o = r["ops_per_second"]
        rows += [
            (f"{name}: numpy reference", o["reference"]),
            (f"{name}: kernel, operations evaluated", o["kernel_env_evaluated"]),
            (f"{name}: kernel, dense-equivalent", o["kernel_env_dense_equivalent"]),
        ]
    for what, value in rows:
        t.add_row(what, f"{value:.3g}", f"{value / peak['compiled_loop']:.1%}")
    console.print(t)
    hi = results["episodes"]["high_accuracy_low_cost"]
    console.print(
        "high_accuracy_low_cost: the kernel evaluates "
        f"{hi['kernel_env_ops_evaluated_per_call']:,.0f} of the "
        f"{hi['maxplus_ops_per_call']:,.0f} max-plus operations per call "
        f"({hi['kernel_env_rows_per_call']:,.1f} rows recomputed); full-matrix values() "
        f"broadcast: {hi['seconds_per_env_step']['values_full_matrix'] * 1e6:,.0f} µs per env "
        f"step, reference on A: {hi['seconds_per_env_step']['reference'] * 1e6:,.0f} µs, "
        f"kernel: {hi['seconds_per_env_step']['kernel_env'] * 1e6:,.1f} µs"
    )
