"""The ``learned-front`` study's ``table.md``: the policies, the analytic teams, the comparisons.

:func:`learned_front_table` formats the summary of
:func:`~regret_search_env.experiments.studies.learned_front.run_learned_front`: per scenario
the policies (whether each is on the learned front, its services, found % and mission cost
with 95% intervals, its training cost), the analytic teams and EV's front, then every point's
verdict against the learned front.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

__all__ = ["learned_front_table"]

X_METRIC, Y_METRIC, COST = "human_services", "objects_found_pct", "mission_cost"


def _hyper_text(hyper: Mapping[str, Any]) -> str:
    """``gamma=0.999, n_steps=1024`` (or ``the trainer's defaults``)."""
    if not hyper:
        return "the trainer's defaults"
    return ", ".join(f"{k}={v}" for k, v in sorted(hyper.items())) + " over the trainer's defaults"


def _cell(stat: Mapping[str, Any], digits: int = 1) -> str:
    lo, hi = stat["ci95"] if stat.get("ci95") is not None else (math.nan, math.nan)
    if math.isnan(lo):
        return f"{stat['mean']:.{digits}f}"
    return f"{stat['mean']:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def _verdict(p: Mapping[str, Any], sep: str = " | ") -> str:
    from regret_search_env.experiments.studies.common import format_interval

    if p["difference"] is None:
        return f"{p['verdict']}{sep}-"
    lo, hi = p["difference"]["ci95"]
    diff = format_interval({**p["difference"], "significant": lo > 0 or hi < 0})
    return f"{p['verdict']}{sep}{diff}"


def _marks(p: Mapping[str, Any]) -> str:
    """``front`` (a vertex chosen on the selection worlds), ``in-sample``, both or ``-``.

    ``in-sample``: a vertex of the envelope of the evaluation points.
    """
    marks = [
        m
        for m, on in (("front", p.get("on_front")), ("in-sample", p.get("on_in_sample_front")))
        if on
    ]
    return ", ".join(marks) or "-"


def _selection(m: Mapping[str, Any] | None) -> str:
    """``162.5 / 24.6 / -7862``: mean services, found % and mission cost on the selection worlds."""
    if not m:
        return "-"
    return f"{m[X_METRIC]:.1f} / {m[Y_METRIC]:.1f} / {m[COST]:.0f}"


def _best_line(b: Mapping[str, Any], best: str, where: str) -> str:
    """The policy of the best mission cost ``where`` and its evaluation difference to ``best``."""
    from regret_search_env.experiments.studies.common import format_interval

    seed = f", training seed {b['train_seed']}" if b.get("train_seed") is not None else ""
    return (
        f"Best mission cost {where}: lambda {b['workload_weight']:g}{seed} "
        f"({b['chosen_mean']:.0f} there); on the evaluation seeds it - {best}: "
        f"{format_interval(b['difference'])}."
    )


def _in_sample_line(c: Mapping[str, Any], best: str) -> str:
    """The secondary line: the verdicts of the envelope chosen on the evaluation seeds."""
    verdicts = ", ".join(f"{name} {_verdict(p, ' ')}" for name, p in c["points"].items())
    return (
        "In sample (secondary; vertices and best policy picked on the evaluation seeds that "
        f"judge them, so biased upward): {verdicts}. "
        + _best_line(c["best_cost"], best, "on the evaluation seeds")
    )


def learned_front_table(summary: dict[str, Any]) -> str:
    """The study's ``table.md``: the policies, the analytic teams, the comparisons."""
    from regret_search_env.experiments.studies.common import format_interval, seeds_line

    tr = summary["training"]
    if tr.get("recipe") == "conditioned":
        ranges = ", ".join(
            f"{s} [{lo:g}, {hi:g}]" for s, (lo, hi) in (tr.get("weight_ranges") or {}).items()
        )
        policies = (
            "One SB3 PPO policy per scenario conditioned on lambda (an observation entry; "
            f"lambda drawn per episode in {ranges}), evaluated at each lambda below (the "
            "weight folded into its first layer; one training per scenario, so the training "
            f"columns repeat), {tr['timesteps']:,} robot-steps requested"
        )
    else:
        policies = (
            f"One SB3 PPO policy per scenario and lambda, {tr['timesteps']:,} robot-steps requested"
        )
    sel = summary.get("selection")
    selection = (
        f"Selection worlds: {sel['count']} episodes from training seed {sel['first']:,} on, "
        f"the same for every policy (means there in the 'selection' column: services / found "
        f"/ mission cost), where {sel['chosen']} are chosen. "
        if sel
        else ""
    )
    parts = [
        "# The learned front: PPO trained on found - lambda x services",
        "",
        f"{seeds_line(summary['seeds'])}; means [95% CI]. {selection}{policies} (whole rollouts of "
        f"{tr['n_envs']} copies), training seeds "
        f"{', '.join(str(x) for x in tr.get('seeds') or [tr.get('seed')])}, station "
        f"{tr.get('station', 'regret')}, the team's mean reward as each robot's signal, PPO's "
        f"hyper-parameters {_hyper_text(tr.get('hyper') or {})}. "
        "Mission cost: negative, higher is better. The learned front: the policies on the "
        "upper concave envelope of (services, found) on the selection worlds, marked 'front' "
        "(a policy under it is beaten by playing its two neighbours at random), judged at "
        "their evaluation points; 'in-sample' marks the envelope of the evaluation points "
        "themselves, a secondary result biased upward (the best of many noisy policies picked "
        "on the seeds that judge them). Comparisons with a front "
        "interpolate it linearly at the point's mean services; the difference front - point "
        "in found (%) is paired per seed (dominated = the front finds more there).",
        "",
    ]
    for s in summary["scenarios"]:
        r = summary["results"][s]
        best = r["best_analytic"]
        parts += [
            f"## {s}",
            "",
            f"| lambda | training seed | front | selection | services | found (%) | mission cost "
            f"| - {best} (best analytic) | robot-steps | wall s | CPU s | robot-steps/s "
            "| vs EV's front |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for p in r["policies"]:
            t = p["training"]
            ev = "-" if p["vs_ev_front"] is None else _verdict(p["vs_ev_front"], ": ")
            parts.append(
                f"| {p['workload_weight']:g} | {p.get('train_seed', tr.get('seed'))} | "
                f"{_marks(p)} | {_selection(p.get('selection'))} | "
                f"{_cell(p[X_METRIC])} | {_cell(p[Y_METRIC])} | "
                f"{_cell(p[COST], 0)} | {format_interval(p['cost_vs_best'])} | "
                f"{t['robot_steps']:,} | {t['wall_seconds']:.1f} | {t['cpu_seconds']:.1f} | "
                f"{t['robot_steps_per_second']:,.0f} | {ev} |"
            )
        parts += ["", "| team | services | found (%) | mission cost |", "|---|---|---|---|"]
        teams = {**r["analytic"], **r["presets"]}
        for name, m in teams.items():
            label = f"regret ({m['preset']})" if "preset" in m else name
            parts.append(
                f"| {label} | {_cell(m[X_METRIC])} | {_cell(m[Y_METRIC])} | {_cell(m[COST], 0)} |"
            )
        for c in r["ev_front"]:
            parts.append(
                f"| ev F={c['factor']:g} | {_cell(c[X_METRIC])} | {_cell(c[Y_METRIC])} | "
                f"{_cell(c[COST], 0)} |"
            )
        parts += [
            "",
            "Against the learned front: "
            + ", ".join(
                f"{b} {'dominated' if d else 'not dominated'}" for b, d in r["dominates"].items()
            )
            + ".",
            "",
            "| point | services | found (%) | verdict | learned front - point (found %) |",
            "|---|---|---|---|---|",
        ]
        for name, p in r["points"].items():
            parts.append(f"| {name} | {p['services']:.1f} | {p['found']:.1f} | {_verdict(p)} |")
        if r.get("best_cost"):
            parts += ["", _best_line(r["best_cost"], best, "on the selection worlds")]
        if r.get("in_sample"):
            parts += ["", _in_sample_line(r["in_sample"], best)]
        if r.get("by_train_seed"):
            parts += [
                "",
                "Each training seed's policies alone (their own front, chosen on the selection "
                "worlds; the in-sample verdict beside it):",
                "",
                "| training seed | baseline | verdict | its front - baseline (found %) | in-sample "
                "verdict | in-sample front - baseline |",
                "|---|---|---|---|---|---|",
            ]
            for seed, c in r["by_train_seed"].items():
                inside = (c.get("in_sample") or {}).get("points", {})
                for name, p in c["points"].items():
                    other = _verdict(inside[name]) if name in inside else "- | -"
                    parts.append(f"| {seed} | {name} | {_verdict(p)} | {other} |")
            for seed, c in r["by_train_seed"].items():
                if c.get("best_cost"):
                    parts += [
                        "",
                        f"Training seed {seed}: "
                        + _best_line(c["best_cost"], best, "on the selection worlds")
                        + (
                            " In sample: "
                            + _best_line(
                                c["in_sample"]["best_cost"], best, "on the evaluation seeds"
                            )
                            if c.get("in_sample")
                            else ""
                        ),
                    ]
        parts.append("")
    return "\n".join(parts)
