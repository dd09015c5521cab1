"""The ``robustness`` study: for how much of the parameter space does each paper claim hold?

The ``calibrated`` preset was chosen, by ``regret-search calibrate``, as the regret parameters
under which the paper's claims hold best (docs/model.md section 4); a claim that holds only
near it was selected, not found. The study samples the calibration's own search box
(:data:`~regret_search_env.experiments.calibrate.BOUNDS`: ``alpha1, alpha2, alpha3, beta1,
beta2``; ``gamma0 = 0``, ``gamma1 = 1``) with a fixed Latin hypercube
(``scipy.stats.qmc.LatinHypercube``, seed :data:`LHS_SEED`), plays the regret team of every
parameter set on the evaluation seeds of both paper scenarios, and the expected-value team
once per seed (it has no regret parameters), and tests every claim of
:data:`~regret_search_env.experiments.claims.PAPER_CLAIMS` for every set (paired regret - ev,
95% interval): ``holds``, ``reversed`` or ``not significant``
(:func:`~regret_search_env.experiments.claims.outcome`). It reports the share of sets per
outcome and claim (:func:`outcome_shares`), and the outcomes of the ``calibrated`` and ``yg``
presets beside them.

Output (``regret-search study robustness --out DIR``)::

    DIR/ev/                  the expected-value team's bench (resumable)
    DIR/set-NNN/             the regret team with the parameter set NNN (resumable)
    DIR/preset-<name>/       the regret team with a preset
    DIR/summary.json         the sets, every set's outcomes, the shares, the presets
    DIR/table.md             the shares per claim, the presets' outcomes
    DIR/robustness.png       the shares as stacked bars, the presets marked
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from regret_search_env._validation import check_int
from regret_search_env.experiments.options import RunOptions
from regret_search_env.experiments.seeds import EVALUATION_SEEDS

__all__ = [
    "LHS_SEED",
    "OUTCOMES",
    "ROBUSTNESS_PRESETS",
    "ROBUSTNESS_SCENARIOS",
    "claim_outcomes",
    "outcome_shares",
    "parameter_sets",
    "robustness_table",
    "run_robustness",
]

#: The seed of the Latin hypercube (fixed: every run of the study samples the same sets).
LHS_SEED = 20_261_215
#: The outcomes a claim can have, in the order of the figure.
OUTCOMES = ("holds", "not significant", "reversed")
#: The presets marked beside the sampled sets.
ROBUSTNESS_PRESETS = ("calibrated", "yg")
#: The paper scenarios (the claims are theirs).
ROBUSTNESS_SCENARIOS = ("high_accuracy_low_cost", "low_accuracy_high_cost")


def parameter_sets(n: int, seed: int = LHS_SEED) -> list[dict[str, float]]:
    """``n`` regret parameter sets, a Latin hypercube over the calibration's search box.

    Each set has the five parameters of
    :data:`~regret_search_env.experiments.calibrate.BOUNDS` (every one within its bounds,
    every one of its ``n`` equal strata sampled once) and ``gamma0 = 0``, ``gamma1 = 1``.
    """
    from scipy.stats import qmc

    from regret_search_env.experiments.calibrate import BOUNDS

    check_int("sets", n, low=1)
    points = qmc.LatinHypercube(d=len(BOUNDS), seed=seed).random(n)
    lows = [lo for lo, _ in BOUNDS.values()]
    highs = [hi for _, hi in BOUNDS.values()]
    scaled = qmc.scale(points, lows, highs)
    return [
        {**{k: float(v) for k, v in zip(BOUNDS, row, strict=True)}, "gamma0": 0.0, "gamma1": 1.0}
        for row in scaled
    ]


def _short(outcome: str) -> str:
    """``"not significant at n = N"`` as ``"not significant"``; the others unchanged."""
    return "not significant" if outcome.startswith("not significant") else outcome


def claim_outcomes(
    regret: Sequence[dict[str, Any]], ev: Sequence[dict[str, Any]], scenarios: Sequence[str]
) -> dict[str, str]:
    """``{"scenario/metric": outcome}`` of every paper claim, regret runs against ev runs.

    The outcome is one of :data:`OUTCOMES` (paired per seed, 95% interval; a claim without
    a common seed is left out).
    """
    from regret_search_env.experiments.claims import PAPER_CLAIMS, outcome, paired_difference

    runs = [*regret, *ev]
    out: dict[str, str] = {}
    for s in scenarios:
        for metric, sign, _ in PAPER_CLAIMS.get(s, []):
            diff = paired_difference(runs, s, metric)
            if diff is not None:
                out[f"{s}/{metric}"] = _short(outcome(diff, sign))
    return out


def outcome_shares(outcomes: Sequence[Mapping[str, str]]) -> dict[str, dict[str, Any]]:
    """Per claim, how many sets (and what share) have each outcome of :data:`OUTCOMES`.

    ``outcomes`` is one :func:`claim_outcomes` per parameter set. Returns ``{claim:
    {"sets": N, "counts": {outcome: n}, "shares": {outcome: n / N}}}``; ``"all_hold"`` (a
    claim of its own) counts the sets for which every claim holds.
    """
    claims = list(dict.fromkeys(c for o in outcomes for c in o))
    out: dict[str, dict[str, Any]] = {}
    for claim in claims:
        values = [o[claim] for o in outcomes if claim in o]
        counts = {k: sum(v == k for v in values) for k in OUTCOMES}
        out[claim] = {
            "sets": len(values),
            "counts": counts,
            "shares": {k: counts[k] / len(values) for k in OUTCOMES},
        }
    every = [all(o[c] == "holds" for c in claims if c in o) for o in outcomes]
    if outcomes:
        out["all_hold"] = {
            "sets": len(every),
            "count": sum(every),
            "share": sum(every) / len(every),
        }
    return out


def run_robustness(
    out: str | Path,
    n_seeds: int = 30,
    first_seed: int = EVALUATION_SEEDS.start,
    n_sets: int = 64,
    scenarios: Sequence[str] = ROBUSTNESS_SCENARIOS,
    options: RunOptions | None = None,
) -> dict[str, Any]:
    """Run (or resume) the study into ``out``; write and return its summary.

    The summary returned also has ``run`` (this call's work, :class:`~.common.RunStats`).

    Args:
        out: The output directory (the benches inside it).
        n_seeds: Paired seeds (>= 1).
        first_seed: The first evaluation seed.
        n_sets: Parameter sets of the Latin hypercube (>= 1; 64 by default).
        scenarios: The scenarios (default: both paper scenarios).
        options: How the benches run (:class:`~regret_search_env.experiments.options.RunOptions`:
            workers, backend, console, progress bars; ``None``: its defaults).

    Raises:
        ValueError: Naming the argument, for a bad number of sets or seeds, or a scenario.
    """
    from regret_search_env.experiments.bench import BenchSpec
    from regret_search_env.experiments.studies.common import RunStats, run_variants, write_study

    sets = parameter_sets(n_sets)

    def spec(team: str, **kw: Any) -> BenchSpec:
        return BenchSpec(
            scenarios=tuple(scenarios), teams=(team,), n_seeds=n_seeds, first_seed=first_seed, **kw
        )

    variants = {"ev": spec("ev")}
    variants.update({f"preset-{p}": spec("regret", regret_preset=p) for p in ROBUSTNESS_PRESETS})
    variants.update({f"set-{i:03d}": spec("regret", regret_params=p) for i, p in enumerate(sets)})
    stats = RunStats()
    runs = run_variants(out, variants, options, stats=stats, per_variant=True)
    per_set = [claim_outcomes(runs[f"set-{i:03d}"], runs["ev"], scenarios) for i in range(n_sets)]
    presets = {
        p: claim_outcomes(runs[f"preset-{p}"], runs["ev"], scenarios) for p in ROBUSTNESS_PRESETS
    }
    from regret_search_env.experiments.calibrate import BOUNDS
    from regret_search_env.experiments.claims import PAPER_CLAIMS

    summary = {
        "study": "robustness",
        "seeds": {"first": first_seed, "count": n_seeds, **EVALUATION_SEEDS.to_dict()},
        "scenarios": list(scenarios),
        "bounds": {k: list(v) for k, v in BOUNDS.items()},
        "lhs_seed": LHS_SEED,
        "claims": [
            {"claim": f"{s}/{m}", "scenario": s, "metric": m, "sign": sign, "wording": w}
            for s in scenarios
            for m, sign, w in PAPER_CLAIMS.get(s, [])
        ],
        "sets": [{"params": p, "outcomes": o} for p, o in zip(sets, per_set, strict=True)],
        "shares": outcome_shares(per_set),
        "presets": presets,
    }
    write_study(out, summary, robustness_table(summary), "robustness")
    return {**summary, "run": stats.to_dict()}


def robustness_table(summary: dict[str, Any]) -> str:
    """The study's ``table.md``: per claim the sets per outcome, and the presets' outcomes."""
    seeds, shares = summary["seeds"], summary["shares"]
    n = len(summary["sets"])
    box = ", ".join(f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in summary["bounds"].items())
    parts = [
        "# How much of the parameter space makes each claim",
        "",
        f"{n} regret parameter sets, a Latin hypercube (seed {summary['lhs_seed']}) over the "
        f"calibration's search box ({box}; gamma0 = 0, gamma1 = 1), each against the "
        f"expected-value team on evaluation seeds {seeds['first']}.."
        f"{seeds['first'] + seeds['count'] - 1} ({seeds['count']} paired seeds, 95% "
        "intervals).",
        "",
        "| scenario | claim | holds | not significant | reversed | "
        + " | ".join(summary["presets"])
        + " |",
        "|---|---|---|---|---|" + "---|" * len(summary["presets"]),
    ]
    for c in summary["claims"]:
        share = shares.get(c["claim"])
        if share is None:
            continue
        cells = [f"{share['counts'][k]} / {share['sets']}" for k in OUTCOMES]
        marks = [summary["presets"][p].get(c["claim"], "-") for p in summary["presets"]]
        parts.append(f"| {c['scenario']} | {c['wording']} | " + " | ".join(cells + marks) + " |")
    if "all_hold" in shares:
        every = shares["all_hold"]
        held = [
            "yes" if all(v == "holds" for v in o.values()) else "no"
            for o in summary["presets"].values()
        ]
        parts.append(
            f"| all | every claim holds | {every['count']} / {every['sets']} | | | "
            + " | ".join(held)
            + " |"
        )
    parts.append("")
    return "\n".join(parts)
