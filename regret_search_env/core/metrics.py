"""Episode metrics, computed from a :class:`~regret_search_env.core.state.SearchState`.

See :func:`episode_metrics` for the list (docs/model.md section 10 uses them).
"""

from __future__ import annotations

import numpy as np

from regret_search_env.core.state import SearchState


def episode_metrics(state: SearchState, service_rate: int) -> dict[str, float]:
    """Episode metrics so far; valid during and after an episode.

    ``objects_found_pct`` (% of the K objects whose cell was declared present),
    ``false_alarms`` (cells declared present without an object), ``misses`` (object cells
    finalised as absent), ``human_services``, ``avg_queue_length`` (mean over steps of the
    line length after ordering), ``duration_steps``, ``human_utilization`` (services / (k x
    steps)), ``incurred_cost`` (the costs charged in the steps: wrong detections, human
    services, travel), ``mission_cost`` (the incurred cost plus the end-of-episode charge
    ``cost_missed``, ``c_w`` per object in a non-finalised cell, which is 0 until the
    episode ends; docs/model.md section 3), ``team_cost`` (an alias of ``incurred_cost``,
    kept for one release), plus ``requests``, ``rejections``, ``declared``,
    ``cells_finalised_pct``, ``cost_wrong``, ``cost_human``, ``cost_travel``;
    with a fatigue model also ``fatigue_final`` (the human's fatigue now) and
    ``fatigue_mean`` (its mean over the steps so far).

    Args:
        state: The episode.
        service_rate: ``k``, services per step (the scale of the utilisation).
    """
    n = state.n_robots
    objects = state.world.objects.reshape(n, state.n_cells)
    declared, final = state.declared, state.final
    k = max(int(np.count_nonzero(objects)), 1)
    found = int(np.count_nonzero(declared & objects))
    t = state.t
    steps = max(t, 1)
    out = {
        "objects_found_pct": 100.0 * found / k,
        "false_alarms": float(np.count_nonzero(declared & ~objects)),
        "misses": float(np.count_nonzero(final & ~declared & objects)),
        "human_services": float(state.services),
        "avg_queue_length": state.queue_sum / steps if t else 0.0,
        "duration_steps": float(t),
        "human_utilization": state.services / (service_rate * steps),
        "team_cost": float(state.team_cost),
        "requests": float(state.requests),
        "rejections": float(state.rejections),
        "declared": float(np.count_nonzero(declared)),
        "cells_finalised_pct": 100.0 * float(final.mean()),
        "cost_wrong": state.cost_wrong,
        "cost_human": state.cost_human,
        "cost_travel": state.cost_travel,
        "incurred_cost": float(state.team_cost),
        "mission_cost": float(state.team_cost + state.cost_missed),
        "cost_missed": float(state.cost_missed),
    }
    if state.fatigue is not None:
        out["fatigue_final"] = float(state.fatigue)
        out["fatigue_mean"] = state.fatigue_sum / steps if t else float(state.fatigue)
    return out


def numpy_sum(values: list[float]) -> float:
    """``float(np.array(values).sum())`` on a list: numpy's pairwise summation, same order.

    numpy sums a float64 vector in blocks of eight partial sums (halving above 128
    entries); repeating that order gives the same float without building the array. A
    test compares the two on many random vectors.
    """
    n = len(values)
    if n > 128:
        half = n // 2
        half -= half % 8
        return numpy_sum(values[:half]) + numpy_sum(values[half:])
    if n < 8:
        res = -0.0
        for x in values:
            res += x
        return 0.0 + res
    r0, r1, r2, r3, r4, r5, r6, r7 = values[:8]
    i = 8
    stop = n - n % 8
    while i < stop:
        r0 += values[i]
        r1 += values[i + 1]
        r2 += values[i + 2]
        r3 += values[i + 3]
        r4 += values[i + 4]
        r5 += values[i + 5]
        r6 += values[i + 6]
        r7 += values[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    for x in values[stop:]:
        res += x
    return 0.0 + res


__all__ = ["episode_metrics", "numpy_sum"]
