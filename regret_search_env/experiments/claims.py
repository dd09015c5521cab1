"""Summary statistics of bench runs, and the claims of docs/model.md section 9 checked on them.

Intervals are two-sided 95% Student-t intervals over seeds, **clipped to the range the
quantity can take** (:data:`METRIC_RANGES`: percentages in ``[0, 100]``, shares in
``[0, 1]``, counts and lengths ``>= 0``; for a paired difference the difference of the
ranges, e.g. ``[-100, 100]`` for a percentage). Clipping only removes values the quantity
cannot take, so the coverage of the interval is unchanged; the mean is never clipped (it
always lies in the range).

A claim compares the ``regret`` team against the ``ev`` team on the *paired* per-seed
differences (regret minus ev, same world). It has one of three outcomes
(``"outcome"``): ``"holds"`` when the whole 95% interval of the mean difference lies on the
claimed side of zero, ``"reversed"`` when it lies on the other side, and
``"not significant at n = N"`` otherwise (always with fewer than two paired seeds). The
``detail`` string gives the difference and its interval. With fewer than
:data:`MIN_CLAIM_SEEDS` paired seeds a claim also gets a ``warning``: the t interval
assumes near-normal differences, which so few seeds cannot check, so a "holds" or
"reversed" there is indicative only.

Each ``(scenario, team, seed)`` is counted once, whatever the list of runs holds (the first
record of a key is kept): a run recorded twice does not narrow any interval.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.special import stdtrit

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

#: Fewest paired seeds for which a claim is reported without a warning. Below it the t
#: interval rests on the normality of the differences, which a handful of seeds cannot
#: check (and one outlying seed moves the interval a lot).
MIN_CLAIM_SEEDS = 10

#: No bound: ``(-inf, inf)``.
UNBOUNDED: tuple[float, float] = (-math.inf, math.inf)
_COUNT = (0.0, math.inf)

#: The range each bounded metric of a run can take (``env.metrics()`` and the bench's
#: extras); a metric not listed is unbounded. Intervals are clipped to it.
METRIC_RANGES: dict[str, tuple[float, float]] = {
    "objects_found_pct": (0.0, 100.0),
    "cells_finalised_pct": (0.0, 100.0),
    "human_utilization": (0.0, 1.0),  # services / (k x steps), at most k served a step
    "fatigue_final": (0.0, 1.0),
    "fatigue_mean": (0.0, 1.0),
    "false_alarms": _COUNT,
    "misses": _COUNT,
    "human_services": _COUNT,
    "avg_queue_length": _COUNT,
    "duration_steps": _COUNT,
    "requests": _COUNT,
    "rejections": _COUNT,
    "declared": _COUNT,
    "overtakes": _COUNT,
    "path_step_distance": _COUNT,
    "path_random_distance": _COUNT,
}


def metric_range(metric: str) -> tuple[float, float]:
    """The ``(low, high)`` range of ``metric`` (:data:`METRIC_RANGES`, else unbounded)."""
    return METRIC_RANGES.get(metric, UNBOUNDED)


def difference_range(bounds: tuple[float, float]) -> tuple[float, float]:
    """The range of ``x - y`` for ``x`` and ``y`` both in ``bounds``: ``[lo - hi, hi - lo]``."""
    lo, hi = bounds
    return (lo - hi, hi - lo)


@dataclass(frozen=True)
class Interval:
    """Mean of a sample with its 95% Student-t interval (clipped to the quantity's range)."""

    mean: float
    lo: float
    hi: float
    n: int

    @classmethod
    def of(cls, values: Sequence[float], bounds: tuple[float, float] = UNBOUNDED) -> Interval:
        """The interval of ``values`` (degenerate for fewer than two values).

        Args:
            values: The sample (one value per seed).
            bounds: ``(low, high)``, the range the quantity can take; the t interval is
                clipped to it (values outside it are impossible, so coverage is kept).
        """
        x = np.asarray(values, dtype=np.float64)
        mean = float(x.mean()) if x.size else float("nan")
        if x.size < 2:
            return cls(mean, mean, mean, int(x.size))
        # The t quantile: stdtrit is the function scipy.stats.t.ppf evaluates (the same
        # float), without the import of scipy.stats (about 0.3 s at every start).
        half = float(stdtrit(x.size - 1, 0.975) * x.std(ddof=1) / np.sqrt(x.size))
        lo, hi = bounds
        return cls(mean, max(mean - half, lo), min(mean + half, hi), int(x.size))

    def to_dict(self) -> dict[str, Any]:
        """``{"mean", "ci95": [lo, hi]}``."""
        return {"mean": self.mean, "ci95": [self.lo, self.hi]}


def unique_runs(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """``runs`` with each ``(scenario, team, seed)`` once (its first record), in order."""
    seen: dict[tuple[Any, Any, Any], dict[str, Any]] = {}
    for r in runs:
        seen.setdefault((r["scenario"], r["team"], r["seed"]), r)
    return list(seen.values())


def summarise(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (scenario, team): every metric's mean and 95% interval over seeds.

    Each seed counts once (:func:`unique_runs`). Every run of a row must carry the same
    metrics (a ``ValueError`` names the row otherwise): a mean over a subset of the seeds
    would be silently different from the others.
    """
    runs = unique_runs(runs)
    rows = []
    keys = list(dict.fromkeys((r["scenario"], r["team"]) for r in runs))
    for scenario, team in keys:
        sub = [r for r in runs if r["scenario"] == scenario and r["team"] == team]
        names = list(sub[0]["metrics"])
        for r in sub:
            if set(r["metrics"]) != set(names):
                raise ValueError(
                    f"runs of scenario {scenario!r}, team {team!r} carry different metrics "
                    f"(seed {sub[0]['seed']}: {sorted(names)}; seed {r['seed']}: "
                    f"{sorted(r['metrics'])}): they cannot come from one configuration"
                )
        rows.append(
            {
                "scenario": scenario,
                "team": team,
                "n_seeds": len(sub),
                "metrics": {
                    m: Interval.of([r["metrics"][m] for r in sub], metric_range(m)).to_dict()
                    for m in names
                },
            }
        )
    return rows


def paired_difference(
    runs: Sequence[dict[str, Any]], scenario: str, metric: str, a: str = "regret", b: str = "ev"
) -> Interval | None:
    """Interval of ``metric(a) - metric(b)`` over the seeds both teams ran; None if none.

    Each seed counts once (its first record); the interval is clipped to the range of a
    difference of the metric (:func:`difference_range`).
    """
    by: dict[tuple[str, int], float] = {}
    for r in runs:
        if r["scenario"] == scenario:
            by.setdefault((r["team"], r["seed"]), r["metrics"][metric])
    seeds = sorted({s for t, s in by if t == a} & {s for t, s in by if t == b})
    if not seeds:
        return None
    diffs = [by[(a, s)] - by[(b, s)] for s in seeds]
    return Interval.of(diffs, difference_range(metric_range(metric)))


def outcome(diff: Interval, sign: int) -> str:
    """``"holds"``, ``"reversed"`` or ``"not significant at n = N"`` for a claimed sign.

    ``sign`` is +1 if the claim is that the difference is positive, -1 if negative. With
    fewer than two values there is no interval, so nothing is significant.
    """
    if diff.n >= 2:
        if (diff.lo > 0) if sign > 0 else (diff.hi < 0):
            return "holds"
        if (diff.hi < 0) if sign > 0 else (diff.lo > 0):
            return "reversed"
    return f"not significant at n = {diff.n}"


def small_sample_warning(n: int) -> str | None:
    """The warning of a claim tested on ``n`` paired seeds, or None if ``n`` is enough."""
    if n >= MIN_CLAIM_SEEDS:
        return None
    return (
        f"only n = {n} paired seeds (fewer than {MIN_CLAIM_SEEDS}): the interval assumes "
        "near-normal differences, which so few seeds cannot check; indicative only"
    )


def check_claims(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Check every claim of docs/model.md section 9 that the runs can speak to.

    Returns ``[{"scenario", "claim", "holds", "outcome", "n", "warning", "detail"}]``
    (``holds`` is ``outcome == "holds"``; ``warning`` is None or
    :func:`small_sample_warning`'s text); a claim whose scenario or teams are missing from
    ``runs`` is left out. Each ``(scenario, team, seed)`` counts once.
    """
    runs = unique_runs(runs)
    claims: list[dict[str, Any]] = []
    scenarios = list(dict.fromkeys(r["scenario"] for r in runs))
    for scenario in scenarios:
        for metric, sign, wording in PAPER_CLAIMS.get(scenario, []):
            diff = paired_difference(runs, scenario, metric)
            if diff is None:
                continue
            claims.append(_claim(scenario, wording, sign, f"{metric}: regret - ev", diff))
    regret_runs = [r for r in runs if r["team"] == "regret" and "overtakes" in r["metrics"]]
    multi = [r for r in regret_runs if r["scenario"] != "path_planning"]
    if multi:
        total = sum(r["metrics"]["overtakes"] for r in multi)
        with_overtake = sum(r["metrics"]["overtakes"] > 0 for r in multi)
        # An existence claim: one overtake shows it, none in n episodes does not refute it.
        shown = bool(total > 0)
        claims.append(
            {
                "scenario": "all",
                "claim": "dynamic line: new requests can be placed ahead of robots already waiting",
                "holds": shown,
                "outcome": "holds" if shown else f"not significant at n = {len(multi)}",
                "n": len(multi),
                "warning": None,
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
                +1,
                "random-cell distance - move distance",
                near,
            )
        )
        claims.append(
            _claim(
                "path_planning",
                "the path visits low-expected-cost cells first (first half cheaper than the "
                "second)",
                +1,
                "expected local cost, first half - second half",
                cheap,
            )
        )
    return claims


def claim_warnings(claims: Sequence[dict[str, Any]]) -> list[str]:
    """One line per scenario whose claims were tested on too few seeds (see the claims)."""
    out: dict[str, str] = {}
    for c in claims:
        if c.get("warning"):
            out.setdefault(c["scenario"], f"{c['scenario']}: {c['warning']}")
    return list(out.values())


def _claim(scenario: str, claim: str, sign: int, what: str, diff: Interval) -> dict[str, Any]:
    result = outcome(diff, sign)
    return {
        "scenario": scenario,
        "claim": claim,
        "holds": result == "holds",
        "outcome": result,
        "n": diff.n,
        "warning": small_sample_warning(diff.n),
        "detail": f"{what} = {diff.mean:+.3f} [{diff.lo:+.3f}, {diff.hi:+.3f}] (n = {diff.n})",
    }
