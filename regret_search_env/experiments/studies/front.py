"""The ``front`` study: is the regret team better, or only a different trade-off?

A regret team asks the human more (or less) than the expected-value team. So would an
expected-value team that weighs a wrong detection more (or less): EV with the decision cost
``F c_w`` (:class:`~regret_search_env.decision.decision_cost.DecisionCostEVModel`, the
``ev_cw<F>`` teams of :mod:`~regret_search_env.agents.teams`; the environment still charges
``c_w``) traces, as ``F`` sweeps :data:`~regret_search_env.agents.teams.DECISION_COST_FACTORS`
(and ``F = 1``, the ``ev`` team itself), a curve in the plane (human services, objects
found %). The regret presets (``calibrated``, ``yg``) and the baselines ``never``,
``always`` and ``random`` are points in that plane, and the ``calibrated`` preset with its
risk attitude swept (``alpha2``, :data:`FRONT_ALPHA2`) a second curve. A point below the
curve is *dominated*: an expected-value team with another cost finds more objects for the
same workload.

**How a point is compared with the curve** (:func:`compare_with_curve`). The curve's points
are taken in the order of ``F`` (mean services and mean found over the seeds). For a point
with mean services ``S``, the first pair of neighbouring factors ``F_i, F_{i+1}`` whose
mean services bracket ``S`` is found and the weight ``lam`` with ``(1 - lam) S_i +
lam S_{i+1} = S`` (linear interpolation on the means). On every seed the curve's found at
that workload is ``(1 - lam) found_i + lam found_{i+1}`` (the same seed's runs: paired) and
the difference curve - point is formed; its mean and 95% interval over the seeds give the
verdict: ``"dominated"`` (the curve passes above: the interval lies above 0),
``"beyond the curve"`` (below 0) or ``"on the curve"`` (the interval contains 0). ``lam``
is held fixed at its value from the means, so the interval is conditional on it (it leaves
out the uncertainty of where on the curve the point's workload falls). A point whose ``S``
is outside the curve's range of services is ``"outside the curve"``, with no interval.

Output (``regret-search study front --out DIR``)::

    DIR/ev/                the expected-value teams and the baselines (resumable; one
                           bench, so a curve of other factors needs a new DIR)
    DIR/regret-<preset>/   the regret team with each preset (resumable)
    DIR/regret-alpha2=X/   the calibrated regret team with alpha2 = X
    DIR/summary.json       the curve, the points, each point's comparison
    DIR/table.md           the same as tables
    DIR/front.png          the curve and the points, one panel per scenario
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from regret_search_env._validation import check_choice, fail
from regret_search_env.experiments.options import RunOptions
from regret_search_env.experiments.seeds import EVALUATION_SEEDS

__all__ = [
    "BASELINES",
    "FRONT_ALPHA2",
    "FRONT_PRESETS",
    "FRONT_SCENARIOS",
    "compare_with_curve",
    "curve_teams",
    "front_table",
    "run_front",
]

#: The curvature ``alpha2`` of the regret function Q swept for the ``calibrated`` preset (the
#: calibration's range, docs/model.md section 4): the larger, the more a large regret looms,
#: the stronger the risk attitude (the ``calibrated`` preset has 2.68).
FRONT_ALPHA2: tuple[float, ...] = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
#: The regret presets drawn as points.
FRONT_PRESETS = ("calibrated", "yg")
#: The baselines drawn as points.
BASELINES = ("never", "always", "random")
#: The paper scenarios.
FRONT_SCENARIOS = ("high_accuracy_low_cost", "low_accuracy_high_cost")
#: The plane: (x, y) metrics.
X_METRIC, Y_METRIC = "human_services", "objects_found_pct"


def curve_teams() -> list[tuple[float, str]]:
    """``(factor, team)`` of the expected-value curve in the order of the factor (``ev``: 1)."""
    from regret_search_env.agents.teams import DECISION_COST_FACTORS

    return sorted([(1.0, "ev"), *((f, f"ev_cw{f:g}") for f in DECISION_COST_FACTORS)])


def _by_seed(runs: Sequence[dict[str, Any]], scenario: str, team: str, metric: str):
    return {
        r["seed"]: float(r["metrics"][metric])
        for r in runs
        if r["scenario"] == scenario and r["team"] == team
    }


def compare_with_curve(
    curve_runs: Sequence[dict[str, Any]],
    point_runs: Sequence[dict[str, Any]],
    scenario: str,
    curve: Sequence[tuple[float, str]],
    point: str,
) -> dict[str, Any]:
    """Whether the curve passes above the point ``point`` (see the module docstring).

    Args:
        curve_runs: Runs of the curve's teams.
        point_runs: Runs of the point's team (``point``).
        scenario: The scenario.
        curve: ``(factor, team)`` in the curve's order.
        point: The point's team.

    Returns:
        ``{"services", "found", "verdict", "between", "lam", "curve_found", "difference"}``:
        the point's means, the verdict, the two neighbouring teams and ``lam`` (``None``
        when outside), the curve's mean found at that workload and the paired difference
        curve - point (``{"mean", "ci95", "n"}``; ``None`` when outside).
    """
    from regret_search_env.experiments.claims import Interval

    px = _by_seed(point_runs, scenario, point, X_METRIC)
    py = _by_seed(point_runs, scenario, point, Y_METRIC)
    xs = [_by_seed(curve_runs, scenario, t, X_METRIC) for _, t in curve]
    ys = [_by_seed(curve_runs, scenario, t, Y_METRIC) for _, t in curve]
    seeds = sorted(set(px).intersection(*(set(x) for x in xs)))
    if not seeds:
        raise fail("runs", scenario, f"common seeds of the curve and the point {point!r}")

    def mean(d: dict[int, float]) -> float:
        return sum(d[s] for s in seeds) / len(seeds)

    services, found = mean(px), mean(py)
    out: dict[str, Any] = {
        "services": services,
        "found": found,
        "n": len(seeds),
        "verdict": "outside the curve",
        "between": None,
        "lam": None,
        "curve_found": None,
        "difference": None,
    }
    means = [mean(x) for x in xs]
    for i in range(len(curve) - 1):
        a, b = means[i], means[i + 1]
        if min(a, b) <= services <= max(a, b):
            lam = 0.0 if a == b else (services - a) / (b - a)
            diffs = [(1 - lam) * ys[i][s] + lam * ys[i + 1][s] - py[s] for s in seeds]
            d = Interval.of(diffs, (-100.0, 100.0))
            if d.n >= 2 and d.lo > 0:
                verdict = "dominated"
            elif d.n >= 2 and d.hi < 0:
                verdict = "beyond the curve"
            else:
                verdict = "on the curve"
            out.update(
                verdict=verdict,
                between=[curve[i][1], curve[i + 1][1]],
                lam=lam,
                curve_found=found + d.mean,
                difference={**d.to_dict(), "n": d.n},
            )
            break
    return out


def run_front(
    out: str | Path,
    n_seeds: int = 100,
    first_seed: int = EVALUATION_SEEDS.start,
    scenarios: Sequence[str] = FRONT_SCENARIOS,
    presets: Sequence[str] = FRONT_PRESETS,
    alpha2: Sequence[float] = FRONT_ALPHA2,
    options: RunOptions | None = None,
) -> dict[str, Any]:
    """Run (or resume) the study into ``out``; write and return its summary.

    The summary returned also has ``run`` (this call's work, :class:`~.common.RunStats`).

    Args:
        out: The output directory (the benches inside it).
        n_seeds: Paired seeds (>= 1; intervals need 2).
        first_seed: The first evaluation seed.
        scenarios: The scenarios (default: both paper scenarios).
        presets: The regret presets drawn as points (default: :data:`FRONT_PRESETS`).
        alpha2: The values of ``alpha2`` of the ``calibrated`` preset's risk-attitude sweep,
            a second curve (default: :data:`FRONT_ALPHA2`; empty: none; each in
            ``(0, 1e100]``, distinct).
        options: How the benches run (:class:`~regret_search_env.experiments.options.RunOptions`:
            workers, backend, console, progress bars; ``None``: its defaults).

    Raises:
        ValueError: Naming the argument, for an unknown preset or scenario, or a bad seed.
    """
    from regret_search_env.decision import PRESETS, RegretModel
    from regret_search_env.experiments.bench import BenchSpec
    from regret_search_env.experiments.claims import summarise
    from regret_search_env.experiments.studies.common import RunStats, run_variants, write_study

    presets = tuple(presets)
    if not presets:
        raise fail("presets", presets, "at least one of " + ", ".join(PRESETS))
    for p in presets:
        check_choice("preset", p, tuple(PRESETS))
    alpha2 = tuple(alpha2)
    if len(set(alpha2)) != len(alpha2):
        raise fail("alpha2", alpha2, "distinct numbers in (0, 1e100]")
    calibrated = RegretModel.preset("calibrated").params()
    sweep = {f"regret-alpha2={a:g}": {**calibrated, "alpha2": a} for a in sorted(alpha2)}
    curve = curve_teams()
    kw = {"scenarios": tuple(scenarios), "n_seeds": n_seeds, "first_seed": first_seed}
    variants = {"ev": BenchSpec(teams=tuple(t for _, t in curve) + BASELINES, **kw)}
    variants.update(
        {f"regret-{p}": BenchSpec(teams=("regret",), regret_preset=p, **kw) for p in presets}
    )
    variants.update(
        {v: BenchSpec(teams=("regret",), regret_params=q, **kw) for v, q in sweep.items()}
    )
    stats = RunStats()
    runs = run_variants(out, variants, options, stats=stats)
    rows = {(r["scenario"], r["team"]): r["metrics"] for r in summarise(runs["ev"])}
    points: dict[str, dict[str, Any]] = {}
    for s in scenarios:
        points[s] = {}
        for p in presets:
            points[s][f"regret ({p})"] = compare_with_curve(
                runs["ev"], runs[f"regret-{p}"], s, curve, "regret"
            )
        for b in BASELINES:
            points[s][b] = compare_with_curve(runs["ev"], runs["ev"], s, curve, b)
    curves = {
        s: [
            {
                "factor": f,
                "team": t,
                "services": rows[(s, t)][X_METRIC],
                "found": rows[(s, t)][Y_METRIC],
            }
            for f, t in curve
        ]
        for s in scenarios
    }
    regret_rows = {
        (r["scenario"], f"regret ({p})"): r["metrics"]
        for p in presets
        for r in summarise(runs[f"regret-{p}"])
    }
    for s in scenarios:
        for name, pt in points[s].items():
            m = regret_rows.get((s, name)) or rows[(s, name)]
            pt["services_ci95"] = m[X_METRIC]["ci95"]
            pt["found_ci95"] = m[Y_METRIC]["ci95"]
    attitude_curve = {
        s: [
            {
                "alpha2": q["alpha2"],
                **compare_with_curve(runs["ev"], runs[v], s, curve, "regret"),
            }
            for v, q in sweep.items()
        ]
        for s in scenarios
    }
    summary = {
        "study": "front",
        "seeds": {"first": first_seed, "count": n_seeds, **EVALUATION_SEEDS.to_dict()},
        "scenarios": list(scenarios),
        "x": X_METRIC,
        "y": Y_METRIC,
        "curve": curves,
        "points": points,
        "attitude_sweep": {"preset": "calibrated", "parameter": "alpha2", "curve": attitude_curve},
    }
    write_study(out, summary, front_table(summary), "front")
    return {**summary, "run": stats.to_dict()}


def front_table(summary: dict[str, Any]) -> str:
    """The study's ``table.md``: the curve, then each point against it."""
    from regret_search_env.experiments.studies.common import format_interval

    seeds = summary["seeds"]
    parts = [
        "# Regret against the expected-value front (human services, objects found %)",
        "",
        f"Evaluation seeds {seeds['first']}..{seeds['first'] + seeds['count'] - 1} "
        f"({seeds['count']} seeds). The curve: expected value deciding with F x c_w "
        "(charged: c_w). A point is compared with the curve at its own mean services, "
        "interpolated linearly between the neighbouring factors; the difference curve - point "
        "in found (%) is paired per seed (95% interval, the interpolation weight fixed from "
        "the means): dominated = the curve passes above the point.",
        "",
    ]
    for s in summary["scenarios"]:
        parts += [
            f"## {s}",
            "",
            "| F (decision c_w / c_w) | team | services | found (%) |",
            "|---|---|---|---|",
        ]
        for c in summary["curve"][s]:
            parts.append(
                f"| {c['factor']:g} | `{c['team']}` | {c['services']['mean']:.1f} | "
                f"{c['found']['mean']:.1f} |"
            )
        parts += [
            "",
            "| point | services | found (%) | between | curve's found there | curve - point | "
            "verdict |",
            "|---|---|---|---|---|---|---|",
        ]
        for name, p in summary["points"][s].items():
            if p["difference"] is None:
                between = curve_found = diff = "-"
            else:
                between = f"`{p['between'][0]}`, `{p['between'][1]}` (lam {p['lam']:.2f})"
                curve_found = f"{p['curve_found']:.1f}"
                lo, hi = p["difference"]["ci95"]
                diff = format_interval({**p["difference"], "significant": lo > 0 or hi < 0})
            parts.append(
                f"| {name} | {p['services']:.1f} | {p['found']:.1f} | {between} | "
                f"{curve_found} | {diff} | {p['verdict']} |"
            )
        sweep = summary["attitude_sweep"]["curve"][s]
        if sweep:
            parts += [
                "",
                "The calibrated regret team with its risk attitude swept (alpha2, the curvature "
                "of Q):",
                "",
                "| alpha2 | services | found (%) | curve - point | verdict |",
                "|---|---|---|---|---|",
            ]
            for p in sweep:
                diff = "-"
                if p["difference"] is not None:
                    lo, hi = p["difference"]["ci95"]
                    diff = format_interval({**p["difference"], "significant": lo > 0 or hi < 0})
                parts.append(
                    f"| {p['alpha2']:g} | {p['services']:.1f} | {p['found']:.1f} | {diff} | "
                    f"{p['verdict']} |"
                )
        parts.append("")
    return "\n".join(parts)
