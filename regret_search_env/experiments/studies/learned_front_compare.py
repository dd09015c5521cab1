"""The ``learned-front`` study's comparisons: the learned front and the verdicts against it.

:func:`learned_front` (the upper concave envelope of the policies' points) and
:func:`front_comparisons` (every baseline, regret preset and point of EV's front against it;
each policy against EV's front; the mission cost against the best analytic team) for
:mod:`regret_search_env.experiments.studies.learned_front`, which re-exports every name here
and describes the comparisons. The front's vertices and the best policy by mission cost are
chosen on the selection worlds, the verdicts measured on the evaluation seeds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from regret_search_env._validation import fail

__all__ = ["ANALYTIC_TEAMS", "PRESETS", "best_analytic", "front_comparisons", "learned_front"]

#: The analytic teams every policy is compared with (the best by mission cost is the goal).
ANALYTIC_TEAMS = ("regret", "ev", "never", "always", "random")
#: The regret presets drawn as points (the first, the default preset, is the ``regret`` team
#: of the main bench).
PRESETS = ("calibrated", "yg")
X_METRIC, Y_METRIC, COST = "human_services", "objects_found_pct", "mission_cost"


def best_analytic(runs: Sequence[dict[str, Any]], scenario: str) -> str:
    """The analytic team (:data:`ANALYTIC_TEAMS`) of the highest mean mission cost."""
    means: dict[str, float] = {}
    for t in ANALYTIC_TEAMS:
        values = [
            float(r["metrics"][COST]) for r in runs if r["scenario"] == scenario and r["team"] == t
        ]
        if values:
            means[t] = sum(values) / len(values)
    if not means:
        raise fail("runs", scenario, "runs of the analytic teams " + ", ".join(ANALYTIC_TEAMS))
    return max(means, key=lambda t: means[t])


def learned_front(
    runs: Sequence[dict[str, Any]], scenario: str, learned: Sequence[tuple[float, str]]
) -> list[tuple[float, str]]:
    """The policies on the upper concave envelope of (mean services, mean found %).

    Args:
        runs: Runs of the policies.
        scenario: The scenario.
        learned: ``(lambda, team)`` of every policy.

    Returns:
        ``(lambda, team)`` of the envelope's vertices in increasing mean services (see the
        module docstring): of policies on the same point, or at the same services, the one
        that finds more (then the smaller ``lambda``) is kept; one between two vertices on
        the segment joining them is left out. Means are taken over the seeds every policy
        ran.
    """

    def by_seed(team: str, metric: str) -> dict[int, float]:
        return {
            r["seed"]: float(r["metrics"][metric])
            for r in runs
            if r["scenario"] == scenario and r["team"] == team
        }

    xs = {t: by_seed(t, X_METRIC) for _, t in learned}
    ys = {t: by_seed(t, Y_METRIC) for _, t in learned}
    seeds = sorted(set.intersection(*(set(x) for x in xs.values()))) if xs else []
    if not seeds:
        raise fail("runs", scenario, "common seeds of the learned policies")
    points = sorted(
        (
            sum(xs[t][s] for s in seeds) / len(seeds),
            -sum(ys[t][s] for s in seeds) / len(seeds),
            w,
            t,
        )
        for w, t in learned
    )
    hull: list[tuple[float, float, float, str]] = []
    for x, neg_y, w, t in points:
        y = -neg_y
        if hull and x == hull[-1][0]:
            continue  # the same services as a vertex that finds at least as much
        while len(hull) >= 2:
            (x0, y0, _, _), (x1, y1, _, _) = hull[-2], hull[-1]
            if (x1 - x0) * (y - y0) - (y1 - y0) * (x - x0) >= 0:
                hull.pop()  # the last vertex is on or below the segment to this point
            else:
                break
        hull.append((x, y, w, t))
    return [(w, t) for _, _, w, t in hull]


def front_comparisons(
    runs: Sequence[dict[str, Any]],
    preset_runs: Mapping[str, Sequence[dict[str, Any]]],
    scenario: str,
    learned: Sequence[tuple[float, str]],
    ev_curve: Sequence[tuple[float, str]],
    selection: Sequence[dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """The study's comparisons in ``scenario`` (see the module docstring).

    The choices (which policies are the front's vertices, which policy has the best mission
    cost) are made on ``selection``, the policies' episodes on the selection worlds; the
    verdicts are measured on ``runs``, the evaluation seeds, which took no part in them.
    Choosing the best of many noisy policies on the seeds that then judge them would bias
    the verdicts in their favour (the winner's curse), so the envelope of the evaluation
    points (``in_sample``) is returned only as a secondary result.

    Args:
        runs: The main bench's runs: the learned teams, the analytic teams, EV's front.
        preset_runs: ``{preset: runs of its regret team}`` for presets in other benches.
        scenario: The scenario.
        learned: ``(lambda, team)`` of every policy, in the order of ``lambda``.
        ev_curve: ``(F, team)`` of EV's front, in the order of ``F`` (empty: none).
        selection: The policies' runs on the selection worlds
            (:func:`~regret_search_env.experiments.studies.learned_front_training.selection_runs`;
            ``None``: the choices are made on ``runs``, in sample).

    Returns:
        ``{"front": (lambda, team) of the learned front (:func:`learned_front` of
        ``selection``), "points": {name: comparison with the learned front}, "policies":
        {team: comparison with EV's front}, "best_analytic": team, "cost_vs_best": {team:
        paired mission-cost difference policy - best}, "best_cost": {"team",
        "workload_weight", "chosen_mean" (its mean mission cost in ``selection``),
        "difference" (its paired difference to the best analytic team on ``runs``)},
        "dominates": {baseline: bool}, "in_sample": the same front, baselines' points,
        dominates and best cost chosen on ``runs``}``.
    """
    from regret_search_env.experiments.studies.front import BASELINES, compare_with_curve

    chosen_on = runs if selection is None else selection
    front = learned_front(chosen_on, scenario, learned)
    in_sample = learned_front(runs, scenario, learned)
    points: dict[str, Any] = {}
    for b in BASELINES:
        points[b] = compare_with_curve(runs, runs, scenario, front, b)
    points[f"regret ({PRESETS[0]})"] = compare_with_curve(runs, runs, scenario, front, "regret")
    for p, prs in preset_runs.items():
        points[f"regret ({p})"] = compare_with_curve(runs, prs, scenario, front, "regret")
    for f, t in ev_curve:
        points[f"ev F={f:g}"] = compare_with_curve(runs, runs, scenario, front, t)
    policies = {}
    if ev_curve:
        for _, t in learned:
            policies[t] = compare_with_curve(runs, runs, scenario, ev_curve, t)
    best = best_analytic(runs, scenario)
    cost = {t: _paired_difference(runs, scenario, t, best) for _, t in learned}
    in_points = {b: compare_with_curve(runs, runs, scenario, in_sample, b) for b in BASELINES}
    return {
        "front": front,
        "points": points,
        "policies": policies,
        "best_analytic": best,
        "cost_vs_best": cost,
        "best_cost": _best_cost(chosen_on, scenario, learned, cost),
        "dominates": {b: points[b]["verdict"] == "dominated" for b in BASELINES},
        "in_sample": {
            "front": in_sample,
            "points": in_points,
            "dominates": {b: in_points[b]["verdict"] == "dominated" for b in BASELINES},
            "best_cost": _best_cost(runs, scenario, learned, cost),
        },
    }


def _best_cost(
    chosen_on: Sequence[dict[str, Any]],
    scenario: str,
    learned: Sequence[tuple[float, str]],
    cost: Mapping[str, Any],
) -> dict[str, Any]:
    """The policy of the highest mean mission cost in ``chosen_on`` (ties: the first).

    ``{"team", "workload_weight", "chosen_mean": its mean there, "difference": cost[team]}``
    (``cost``: each policy's paired difference to the best analytic team, measured on the
    evaluation seeds).
    """
    means = []
    for i, (w, t) in enumerate(learned):
        values = [
            float(r["metrics"][COST])
            for r in chosen_on
            if r["scenario"] == scenario and r["team"] == t
        ]
        if values:
            means.append((sum(values) / len(values), -i, w, t))
    if not means:
        raise fail("runs", scenario, "runs of the learned policies")
    mean, _, w, t = max(means)
    return {"team": t, "workload_weight": w, "chosen_mean": mean, "difference": cost[t]}


def _paired_difference(
    runs: Sequence[dict[str, Any]], scenario: str, team: str, base: str
) -> dict[str, Any] | None:
    """Mission cost ``team - base`` paired by seed (``{"mean", "ci95", "n", "significant"}``)."""
    from regret_search_env.experiments.studies.common import paired_contrast

    return paired_contrast(runs, scenario, COST, {team: 1.0, base: -1.0})
