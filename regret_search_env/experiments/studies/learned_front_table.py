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
    parts = [
        "# The learned front: PPO trained on found - lambda x services",
        "",
        f"{seeds_line(summary['seeds'])}; means [95% CI]. {policies} (whole rollouts of "
        f"{tr['n_envs']} copies), training seeds "
        f"{', '.join(str(x) for x in tr.get('seeds') or [tr.get('seed')])}, station "
        f"{tr.get('station', 'regret')}, the team's mean reward as each robot's signal, PPO's "
        f"hyper-parameters {_hyper_text(tr.get('hyper') or {})}. "
        "Mission cost: negative, higher is better. The learned front: the policies on the "
        "upper concave envelope of (services, found), marked 'front' (a policy under it is "
        "beaten by playing its two neighbours at random). Comparisons with a front "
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
            f"| lambda | training seed | front | services | found (%) | mission cost | - {best} "
            "(best analytic) | robot-steps | wall s | CPU s | robot-steps/s | vs EV's front |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for p in r["policies"]:
            t = p["training"]
            ev = "-" if p["vs_ev_front"] is None else _verdict(p["vs_ev_front"], ": ")
            parts.append(
                f"| {p['workload_weight']:g} | {p.get('train_seed', tr.get('seed'))} | "
                f"{'front' if p.get('on_front') else '-'} | "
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
        if r.get("by_train_seed"):
            parts += [
                "",
                "Each training seed's policies alone (their own front):",
                "",
                "| training seed | baseline | verdict | its front - baseline (found %) |",
                "|---|---|---|---|",
            ]
            for seed, c in r["by_train_seed"].items():
                for name, p in c["points"].items():
                    parts.append(f"| {seed} | {name} | {_verdict(p)} |")
        parts.append("")
    return "\n".join(parts)
