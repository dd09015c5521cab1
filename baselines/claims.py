"""Summary statistics of bench runs, and the claims of SPEC section 9 checked on them.

Intervals are two-sided 95% Student-t intervals over seeds. A claim compares the ``regret``
team against the ``ev`` team on the *paired* per-seed differences (regret minus ev, same
world): it holds when the whole 95% interval of the mean difference lies on the claimed
side of zero (with at least two paired seeds). The ``detail`` string gives that difference
and its interval.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

#: Scenario -> list of (metric, direction, wording): direction +1 means regret > ev.
PAPER_CLAIMS: dict[str, list[tuple[str, int, str]]] = {
    "high_accuracy_low_cost": [
        ("avg_queue_length", +1, "risk-averse: longer average line"),
        ("human_services", +1, "risk-averse: more human services"),
        ("objects_found_pct", +1, "risk-averse: more objects found"),
        ("duration_steps", +1, "risk-averse: longer task"),
    ],
    "low_accuracy_high_cost": [
        ("avg_queue_length", -1, "risk-seeking: shorter average line"),
        ("human_services", -1, "risk-seeking: fewer human services"),
        ("duration_steps", -1, "risk-seeking: shorter task"),
        ("objects_found_pct", -1, "risk-seeking: somewhat fewer objects found"),
    ],
}


@dataclass(frozen=True)
class Interval:
    """Mean of a sample with its 95% Student-t interval."""

    mean: float
    lo: float
    hi: float
    n: int

    @classmethod
    def of(cls, values: Sequence[float]) -> Interval:
        """The interval of ``values`` (degenerate for fewer than two values)."""
        x = np.asarray(values, dtype=np.float64)
        mean = float(x.mean()) if x.size else float("nan")
        if x.size < 2:
            return cls(mean, mean, mean, int(x.size))
        half = float(stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size))
        return cls(mean, mean - half, mean + half, int(x.size))

    def to_dict(self) -> dict[str, Any]:
        """``{"mean", "ci95": [lo, hi]}``."""
        return {"mean": self.mean, "ci95": [self.lo, self.hi]}


def summarise(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (scenario, team): every metric's mean and 95% interval over seeds."""
    rows = []
    keys = list(dict.fromkeys((r["scenario"], r["team"]) for r in runs))
    for scenario, team in keys:
        sub = [r for r in runs if r["scenario"] == scenario and r["team"] == team]
        names = list(sub[0]["metrics"])
        rows.append(
            {
                "scenario": scenario,
                "team": team,
                "n_seeds": len(sub),
                "metrics": {
                    m: Interval.of([r["metrics"][m] for r in sub]).to_dict() for m in names
                },
            }
        )
    return rows


def paired_difference(
    runs: Sequence[dict[str, Any]], scenario: str, metric: str, a: str = "regret", b: str = "ev"
) -> Interval | None:
    """Interval of ``metric(a) - metric(b)`` over the seeds both teams ran; None if none."""
    by = {(r["team"], r["seed"]): r["metrics"][metric] for r in runs if r["scenario"] == scenario}
    seeds = sorted({s for t, s in by if t == a} & {s for t, s in by if t == b})
    if not seeds:
        return None
    return Interval.of([by[(a, s)] - by[(b, s)] for s in seeds])


def check_claims(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Check every claim of SPEC section 9 that the runs can speak to.

    Returns ``[{"scenario", "claim", "holds", "detail"}]``; a claim whose scenario or teams
    are missing from ``runs`` is left out.
    """
    claims: list[dict[str, Any]] = []
    scenarios = list(dict.fromkeys(r["scenario"] for r in runs))
    for scenario in scenarios:
        for metric, sign, wording in PAPER_CLAIMS.get(scenario, []):
            diff = paired_difference(runs, scenario, metric)
            if diff is None:
                continue
            holds = diff.n >= 2 and (diff.lo > 0 if sign > 0 else diff.hi < 0)
            claims.append(_claim(scenario, wording, holds, f"{metric}: regret - ev", diff))
    regret_runs = [r for r in runs if r["team"] == "regret" and "overtakes" in r["metrics"]]
    multi = [r for r in regret_runs if r["scenario"] != "path_planning"]
    if multi:
        total = sum(r["metrics"]["overtakes"] for r in multi)
        with_overtake = sum(r["metrics"]["overtakes"] > 0 for r in multi)
        claims.append(
            {
                "scenario": "all",
                "claim": "dynamic line: new requests can be placed ahead of robots already waiting",
                "holds": bool(total > 0),
                "detail": f"{total:.0f} waiting robots overtaken by newcomers, in "
                f"{with_overtake} of {len(multi)} regret-team episodes",
            }
        )
    path_runs = [r for r in regret_runs if "path_step_distance" in r["metrics"]]
    if path_runs:
        near = Interval.of(
            [
                r["metrics"]["path_random_distance"] - r["metrics"]["path_step_distance"]
                for r in path_runs
            ]
        )
        cheap = Interval.of([r["metrics"]["path_early_cost_gain"] for r in path_runs])
        claims.append(
            _claim(
                "path_planning",
                "the path visits cells in the robot's vicinity (moves shorter than to a "
                "random unvisited cell)",
                near.n >= 2 and near.lo > 0,
                "random-cell distance - move distance",
                near,
            )
        )
        claims.append(
            _claim(
                "path_planning",
                "the path visits low-expected-cost cells first (first half cheaper than the "
                "second)",
                cheap.n >= 2 and cheap.lo > 0,
                "expected local cost, first half - second half",
                cheap,
            )
        )
    return claims


def _claim(scenario: str, claim: str, holds: bool, what: str, diff: Interval) -> dict[str, Any]:
    return {
        "scenario": scenario,
        "claim": claim,
        "holds": bool(holds),
        "detail": f"{what} = {diff.mean:+.3f} [{diff.lo:+.3f}, {diff.hi:+.3f}] (n = {diff.n})",
    }
