"""The compiled step of a batch of episodes (numba), twin of the core's mechanics.

One step of ``B`` independent episodes is three calls: :func:`station_phase` (decide, order,
serve, tire, for every episode), the planner's batch DP kernel on every robot that moves
(:func:`~regret_search_env.planning.kernels.dp_batch`, one call for the whole batch) and
:func:`move_phase` (move, end, observe). Together they are the compiled twin of
:meth:`Mechanics.step <regret_search_env.core.mechanics.Mechanics.step>`, which is their
readable reference: every phase performs the same float64 operations in the same order
(rewards in phase order per robot, the step's team cost in numpy's pairwise order), so each
episode of a batch is bit-identical to the environment on the same seed
(``tests/test_vector.py`` steps both side by side). The station's ordering is the very
compiled function the environment calls (:func:`~regret_search_env.station.line_kernel`),
and the observations are written by the environment's own compiled filling
(:func:`~regret_search_env.env.observation.fill_observations`).

Arrays have the episode on their leading axis
(:class:`~regret_search_env.vector.state.BatchState`); per-robot arrays are ``(B, R)`` and
per-cell arrays ``(B, R, H W)``. Only
episodes with ``active[b]`` are stepped.
"""

from __future__ import annotations

import numpy as np

from regret_search_env.core.state import RobotStatus
from regret_search_env.env.observation import fill_observations
from regret_search_env.station import line_kernel

try:
    import numba as _numba
except ImportError:  # pragma: no cover - numba is a core dependency
    _numba = None

__all__ = ["HAVE_BATCH_KERNEL", "move_phase", "numpy_sum_row", "observe", "station_phase"]

HAVE_BATCH_KERNEL = _numba is not None and line_kernel is not None

_PENDING = int(RobotStatus.PENDING)
_WAITING = int(RobotStatus.WAITING)
_EXCHANGE = int(RobotStatus.EXCHANGE)
_FINISHED = int(RobotStatus.FINISHED)


def numpy_sum_row(values, n):
    """``values[:n]`` summed as numpy's ``sum`` sums them (``n <= 128``).

    The compiled twin of :func:`regret_search_env.core.metrics.numpy_sum`: below eight terms
    in turn from ``-0.0``; up to 128 in eight running sums combined as a tree, then the rest
    in turn; the result added to ``0.0``.
    """
    if n < 8:
        res = -0.0
        for i in range(n):
            res += values[i]
        return 0.0 + res
    r0 = values[0]
    r1 = values[1]
    r2 = values[2]
    r3 = values[3]
    r4 = values[4]
    r5 = values[5]
    r6 = values[6]
    r7 = values[7]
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
    while i < n:
        res += values[i]
        i += 1
    return 0.0 + res


def _finalise(b, r, c, by_human, observed, human, objects, final, declared, final_count,
              n_final, n_declared, cost_wrong, c_wrong, found):  # fmt: skip
    """:meth:`Mechanics.finalise` for robot ``r`` of episode ``b`` at cell ``c``; its cost.

    ``found[b, r]`` counts the robot's cells rightly declared "present".
    """
    if by_human:
        said = human[b, r, c]
    else:
        said = observed[b, r, c]
    final[b, r, c] = True
    final_count[b, r] += 1
    n_final[b] += 1
    if said:
        declared[b, r, c] = True
        n_declared[b] += 1
    if said == objects[b, r, c]:
        if said:
            found[b, r] += 1
        return 0.0
    cost_wrong[b] += c_wrong
    return c_wrong


def station_phase(
    active, actions, status, cell, p_correct, w_map, observed, human, objects, final,
    declared, final_count, n_final, n_declared, line, line_len, admitted, human_costs,
    line_x, line_y, monotone, fatigue, fatigue_sum, t, requests, rejections, services,
    queue_sum, overtakes, cost_wrong, cost_human, rewards, moving, rule, method,
    service_rate, c_wrong, at_service, same_step, tires, fatigue_rate, fresh_slope,
    tired_slope, cand, order_out, is_request, mover_flat, mover_cell, found, served,
):  # fmt: skip
    """Phases 1-4 of every active episode: decide, order, serve, tire.

    ``actions[b, r]`` is 0 (R) or 1 (H), read for pending robots only. Fills
    ``rewards`` (zeroed first) and ``moving`` (the robots that move in phase 5, in index
    order); lists the movers as flat robot indices ``b R + r`` in ``mover_flat`` with
    their cells before the move in ``mover_cell``, and returns how many there are. With a
    fatigue model (``tires``) the fatigue moves and ``human_costs`` is recomputed where it
    changed: the caller recomputes those episodes' line terms (``changed`` is ``fatigue``
    differing from before, which it can see from ``human_costs``). ``cand``, ``order_out``
    and ``is_request`` are work space of ``R`` entries. ``found[b, r]`` and ``served[b, r]``
    count each robot's objects found and services received in the episode.
    """
    n_batch, n_robots = status.shape
    n_movers = 0
    for b in range(n_batch):
        if not active[b]:
            continue
        t[b] += 1
        n_req = 0
        for r in range(n_robots):
            rewards[b, r] = 0.0
            moving[b, r] = False
            is_request[r] = False
        # Phase 1: decide.
        for r in range(n_robots):
            x = status[b, r]
            if x == _PENDING:
                if actions[b, r] == 1:
                    cand[line_len[b] + n_req] = r
                    is_request[r] = True
                    n_req += 1
                else:
                    rewards[b, r] += _finalise(
                        b, r, cell[b, r], False, observed, human, objects, final, declared,
                        final_count, n_final, n_declared, cost_wrong, c_wrong, found,
                    )  # fmt: skip
                    moving[b, r] = True
            elif x == _EXCHANGE:
                moving[b, r] = True
        requests[b] += n_req
        # Phase 2: order (earlier waiters first among the candidates), reject, admit.
        n_line = line_len[b]
        for i in range(n_line):
            cand[i] = line[b, i]
        m = n_line + n_req
        size = 0
        if m > 0:
            size = line_kernel(
                rule, method, cand[:m], cell[b], w_map[b], p_correct[b], line_x[b],
                line_y[b], monotone[b], order_out[:m],
            )  # fmt: skip
            for q in range(size, m):  # the rejected, ascending
                r = cand[order_out[q]]
                rewards[b, r] += _finalise(
                    b, r, cell[b, r], False, observed, human, objects, final, declared,
                    final_count, n_final, n_declared, cost_wrong, c_wrong, found,
                )  # fmt: skip
                status[b, r] = _EXCHANGE
                if same_step:
                    moving[b, r] = True
            rejections[b] += m - size
            admitted_any = False
            for q in range(size):
                r = cand[order_out[q]]
                line[b, q] = r
                if is_request[r]:
                    admitted_any = True
                    cost = human_costs[b, q]
                    if at_service:
                        admitted[b, r] = cost
                    else:
                        rewards[b, r] += cost
                        cost_human[b] += cost
                    status[b, r] = _WAITING
                elif admitted_any:  # a waiting robot behind a newcomer
                    overtakes[b] += 1
        queue_sum[b] += size
        # Phase 3: serve the first k of the line.
        n_served = min(service_rate, size)
        for q in range(n_served):
            r = line[b, q]
            rewards[b, r] += _finalise(
                b, r, cell[b, r], True, observed, human, objects, final, declared,
                final_count, n_final, n_declared, cost_wrong, c_wrong, found,
            )  # fmt: skip
            if at_service:
                cost = admitted[b, r]
                rewards[b, r] += cost
                cost_human[b] += cost
            served[b, r] += 1
            status[b, r] = _EXCHANGE
            if same_step:
                moving[b, r] = True
        for q in range(n_served, size):
            line[b, q - n_served] = line[b, q]
        line_len[b] = size - n_served
        services[b] += n_served
        # Phase 4: tire (FatigueModel.update and FatigueModel.costs, in their floats).
        if tires:
            busy = min(max(n_served / service_rate, 0.0), 1.0)
            value = (1.0 - fatigue_rate) * fatigue[b] + fatigue_rate * busy
            f = np.float64(np.float32(min(max(value, 0.0), 1.0)))
            if f != fatigue[b]:
                fatigue[b] = f
                slope = fresh_slope + f * (tired_slope - fresh_slope)
                for q in range(n_robots):
                    human_costs[b, q] = slope * np.float64(q + 1)
            fatigue_sum[b] += f
        # The movers of phase 5, in index order.
        for r in range(n_robots):
            if moving[b, r]:
                mover_flat[n_movers] = b * n_robots + r
                mover_cell[n_movers] = cell[b, r]
                n_movers += 1
    return n_movers


def move_phase(
    active, status, cell, visited, final, objects, final_count, n_final, n_declared, line,
    line_len, human_costs, fatigue, t, cost_travel, team_cost, cost_missed, end_charges,
    returns, rewards, terminated, truncated, path, path_len, mover_flat, mover_cell,
    next_cell, n_movers, cost_table, width, stop_declared, k_target, max_steps, c_wrong,
    mission_reward, obs, template, p_correct, observed, priors, line_pos, c_scale,
    n_cells_obs,
):  # fmt: skip
    """Phases 5-6 of every active episode, then its observations.

    ``next_cell[q]`` is the planner's next cell of mover ``q`` (``-1``: its region is
    done), the robot already moved there by the DP kernel; this charges the travel, records
    the path, ends the episode (termination, truncation, the end charges and, with the
    mission reward, their addition to the final rewards), adds the returns and fills
    ``obs[b]`` as :class:`~regret_search_env.env.observation.ObservationBuilder` does.
    """
    n_batch, n_robots = status.shape
    n_total = n_robots * visited.shape[2]
    for q in range(n_movers):
        flat = mover_flat[q]
        b = flat // n_robots
        r = flat - b * n_robots
        nxt = next_cell[q]
        if nxt < 0:
            status[b, r] = _FINISHED
            continue
        cur = mover_cell[q]
        cost = cost_table[abs(cur // width - nxt // width), abs(cur % width - nxt % width)]
        path[b, r, path_len[b, r]] = nxt
        path_len[b, r] += 1
        status[b, r] = _PENDING
        cost_travel[b] += cost
        rewards[b, r] += cost
    for b in range(n_batch):
        if not active[b]:
            continue
        k = k_target[b]
        done_all = n_final[b] == n_total
        terminated[b] = (stop_declared and k >= 1 and n_declared[b] >= k) or done_all
        truncated[b] = (not terminated[b]) and t[b] >= max_steps
        team_cost[b] += numpy_sum_row(rewards[b], n_robots)
        if terminated[b] or truncated[b]:
            for r in range(n_robots):
                unfound = 0
                for c in range(visited.shape[2]):
                    if objects[b, r, c] and not final[b, r, c]:
                        unfound += 1
                end_charges[b, r] = c_wrong * unfound if unfound else 0.0
            cost_missed[b] = numpy_sum_row(end_charges[b], n_robots)
            if mission_reward:
                for r in range(n_robots):
                    rewards[b, r] += end_charges[b, r]
        for r in range(n_robots):
            returns[b, r] += rewards[b, r]
        fill_observations(
            obs[b], template, p_correct[b], observed[b], priors[b], cell[b], status[b],
            line[b], line_len[b], line_pos, final_count[b], n_cells_obs,
            human_costs[b, min(line_len[b], n_robots - 1)], c_scale, n_declared[b], k,
            t[b], max_steps, fatigue[b],
        )  # fmt: skip


def observe(episodes, obs, template, p_correct, observed, priors, cell, status, line,
            line_len, line_pos, final_count, n_cells_obs, human_costs, c_scale, n_declared,
            k_target, t, max_steps, fatigue):  # fmt: skip
    """The observations of ``episodes`` (those just reset), as :func:`move_phase` fills them."""
    n_robots = status.shape[1]
    for q in range(episodes.shape[0]):
        b = episodes[q]
        fill_observations(
            obs[b], template, p_correct[b], observed[b], priors[b], cell[b], status[b],
            line[b], line_len[b], line_pos, final_count[b], n_cells_obs,
            human_costs[b, min(line_len[b], n_robots - 1)], c_scale, n_declared[b],
            k_target[b], t[b], max_steps, fatigue[b],
        )  # fmt: skip


if _numba is not None:
    _finalise = _numba.njit(cache=True, nogil=True, inline="always")(_finalise)
    numpy_sum_row = _numba.njit(cache=True, nogil=True)(numpy_sum_row)
    station_phase = _numba.njit(cache=True, nogil=True)(station_phase)
    move_phase = _numba.njit(cache=True, nogil=True)(move_phase)
    observe = _numba.njit(cache=True, nogil=True)(observe)
