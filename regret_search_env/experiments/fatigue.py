"""Does a tiring human turn the regret team from risk-averse to risk-seeking within an episode?

The paper's two scenarios stand for a fresh operator (``c_H(n) = -1.5 n``: the regret team
asks for help more than expected value does, risk-averse) and a tired one (``-10 n``: it
asks less, risk-seeking). With a fatigue model (:class:`~regret_search_env.human.FatigueModel`,
scenario ``fatigue``) one episode moves from the first toward the second. This module
records, at every step of a bench episode,

* ``decisions`` (robots that had to choose), ``requests`` (those that asked the human),
  ``line`` (the line's length after the station's ordering) and ``fatigue`` (the fatigue
  that priced the step);
* the risk attitude of the situation: for every deciding robot the choice of the regret
  model and of expected value at the very ``p_r`` and ``c_H(L + 1)`` it faced (read from its
  observation, exactly), counted as ``averse`` (regret asks, expected value would not) and
  ``seeking`` (expected value asks, regret would not). For the ``regret`` team these are its
  own departures from expected value;

and summarises them over seeds: per time bin (mean and 95% interval over the seeds still
running) and per episode quarter (the first against the last, paired by seed), which is
what :func:`regret_search_env.figures.fatigue.plot_fatigue_trend` draws.

Intervals are those of :class:`regret_search_env.experiments.claims.Interval` clipped to the
range of each measure (:data:`MEASURE_RANGES`: shares and the fatigue in ``[0, 1]``, line
lengths and requests per step ``>= 0``; a difference to the difference of the ranges), so no
band shows a negative line or a share above one. Each ``(scenario, team, seed)`` counts once.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from regret_search_env.agents.base import Agent
from regret_search_env.decision import ExpectedValueModel, RegretModel
from regret_search_env.env.config import ScenarioConfig
from regret_search_env.env.observation import INDEX, ObservationLayout
from regret_search_env.env.regret_search import RegretSearchEnv
from regret_search_env.experiments.claims import Interval, difference_range, unique_runs

#: The per-step series kept for each run (all lists of the same length, one per step).
SERIES = ("decisions", "requests", "line", "fatigue", "averse", "seeking")
#: Steps per bin of the time-resolved summary.
BIN_STEPS = 10

_P = INDEX["p_correct"]
_PENDING = INDEX["pending"]


def play_recording(
    env: RegretSearchEnv, agent: Agent, seed: int, regret: RegretModel
) -> tuple[dict[str, float], dict[str, list[Any]]]:
    """Play one episode from ``reset(seed)`` and record the :data:`SERIES` of every step.

    ``regret`` is the regret model whose choices are compared with expected value's (the
    bench's regret team's model). Returns the episode's metrics and the series; the episode
    itself is exactly :func:`~regret_search_env.agents.run_episode`'s.
    """
    observations, _ = env.reset(seed=seed)
    agent.reset(seed)
    series = empty_series()
    names = env.possible_agents
    while env.agents:
        fatigue = env.fatigue
        actions = agent.act(observations)
        obs = np.stack([observations[a] for a in names])
        chosen = np.array([actions[a] for a in names])
        observations, *_ = env.step(actions)
        record_step(
            series, obs, chosen, fatigue, len(env.history[-1].line), env.layout, env.config,
            regret,
        )  # fmt: skip
    return env.metrics(), series


def empty_series() -> dict[str, list[Any]]:
    """The :data:`SERIES` of a run before its first step."""
    return {name: [] for name in SERIES}


def record_step(
    series: dict[str, list[Any]],
    obs: NDArray[np.float32],
    actions: NDArray[np.integer],
    fatigue: float | None,
    line_length: int,
    layout: ObservationLayout,
    cfg: ScenarioConfig,
    regret: RegretModel,
) -> None:
    """Append one step to ``series``.

    From the ``(R, D)`` observations the robots decided on, their ``(R,)`` actions, the
    fatigue that priced the step and the line's length after the station's ordering. The
    environment's runs (:func:`play_recording`) and the batched simulator's
    (:mod:`regret_search_env.experiments.batch`) both record through this function.
    """
    pending = obs[:, _PENDING] > 0.5
    p = np.clip(obs[pending, _P].astype(np.float64), 0.0, 1.0)
    c_h = layout.human_cost_at(obs[pending])
    by_regret = regret.prefers_human(p, c_h, cfg.c_wrong, cfg.cost_range)
    by_ev = _EV.prefers_human(p, c_h, cfg.c_wrong, cfg.cost_range)
    series["decisions"].append(int(pending.sum()))
    series["requests"].append(int(np.asarray(actions)[pending].sum()))
    series["line"].append(int(line_length))
    series["fatigue"].append(None if fatigue is None else float(fatigue))
    series["averse"].append(int(np.count_nonzero(by_regret & ~by_ev)))
    series["seeking"].append(int(np.count_nonzero(by_ev & ~by_regret)))


_EV = ExpectedValueModel()


def _ratio(num: Sequence[float], den: Sequence[float]) -> float | None:
    total = float(np.sum(den))
    return float(np.sum(num)) / total if total > 0 else None


def window_measures(series: dict[str, list[Any]], start: int, stop: int) -> dict[str, Any]:
    """The measures of steps ``start .. stop - 1`` of one run (``None`` where undefined).

    ``request_share`` (requests / decisions), ``requests_per_step``, ``line`` (mean length),
    ``fatigue`` (mean), ``averse_share`` and ``seeking_share`` (of the decisions).
    """
    part = {name: series[name][start:stop] for name in SERIES}
    steps = len(part["line"])
    fatigue = [f for f in part["fatigue"] if f is not None]
    return {
        "request_share": _ratio(part["requests"], part["decisions"]),
        "requests_per_step": float(np.sum(part["requests"])) / steps if steps else None,
        "line": float(np.mean(part["line"])) if steps else None,
        "fatigue": float(np.mean(fatigue)) if fatigue else None,
        "averse_share": _ratio(part["averse"], part["decisions"]),
        "seeking_share": _ratio(part["seeking"], part["decisions"]),
    }


MEASURES = (
    "request_share",
    "requests_per_step",
    "line",
    "fatigue",
    "averse_share",
    "seeking_share",
)

#: The range of each measure of :func:`window_measures`; intervals are clipped to it.
MEASURE_RANGES: dict[str, tuple[float, float]] = {
    "request_share": (0.0, 1.0),
    "requests_per_step": (0.0, float("inf")),
    "line": (0.0, float("inf")),
    "fatigue": (0.0, 1.0),
    "averse_share": (0.0, 1.0),
    "seeking_share": (0.0, 1.0),
}


def _interval(
    values: Sequence[float | None], measure: str, difference: bool = False
) -> dict[str, Any] | None:
    kept = [v for v in values if v is not None]
    if not kept:
        return None
    bounds = MEASURE_RANGES[measure]
    if difference:
        bounds = difference_range(bounds)
    return Interval.of(kept, bounds).to_dict() | {"n": len(kept)}


def summarise_fatigue(runs: Sequence[dict[str, Any]], bin_steps: int = BIN_STEPS) -> dict[str, Any]:
    """Time-resolved and early-versus-late summaries of the runs that carry a ``series``.

    Returns ``{scenario: {"bin_steps", "teams": {team: {"bins": [{"start", "seeds",
    MEASURE: {"mean", "ci95", "n"} | None}], "early", "late", "late_minus_early"}},
    "regret_minus_ev": {"early", "late"}, "regret_minus_ev_bins": [...]}}``. ``early`` and
    ``late`` are the first and the last quarter of each run's steps (so "late" is late in
    *that* episode), with intervals over seeds; differences are paired by seed. A bin's
    measures are over the seeds still running in it (for ``regret_minus_ev_bins``: where
    both teams still run).
    """
    runs = unique_runs(runs)
    out: dict[str, Any] = {}
    scenarios = dict.fromkeys(r["scenario"] for r in runs if r.get("series"))
    for scenario in scenarios:
        sub = [r for r in runs if r["scenario"] == scenario and r.get("series")]
        teams: dict[str, Any] = {}
        quarters: dict[tuple[str, int], tuple[dict[str, Any], dict[str, Any]]] = {}
        for team in dict.fromkeys(r["team"] for r in sub):
            mine = [r for r in sub if r["team"] == team]
            longest = max(len(r["series"]["line"]) for r in mine)
            bins = []
            for start in range(0, longest, bin_steps):
                alive = [r for r in mine if len(r["series"]["line"]) > start]
                per_seed = [window_measures(r["series"], start, start + bin_steps) for r in alive]
                bins.append(
                    {"start": start + 1, "seeds": len(alive)}
                    | {m: _interval([x[m] for x in per_seed], m) for m in MEASURES}
                )
            for r in mine:
                steps = len(r["series"]["line"])
                q = max(steps // 4, 1)
                quarters[(team, r["seed"])] = (
                    window_measures(r["series"], 0, q),
                    window_measures(r["series"], steps - q, steps),
                )
            early = [quarters[(team, r["seed"])][0] for r in mine]
            late = [quarters[(team, r["seed"])][1] for r in mine]
            teams[team] = {
                "bins": bins,
                "early": {m: _interval([x[m] for x in early], m) for m in MEASURES},
                "late": {m: _interval([x[m] for x in late], m) for m in MEASURES},
                "late_minus_early": {
                    m: _interval(
                        [_minus(b[m], a[m]) for a, b in zip(early, late, strict=True)], m, True
                    )
                    for m in MEASURES
                },
            }
        paired = sorted(
            {s for t, s in quarters if t == "regret"} & {s for t, s in quarters if t == "ev"}
        )
        versus = {}
        for i, when in enumerate(("early", "late")):
            pairs = [(quarters[("regret", s)][i], quarters[("ev", s)][i]) for s in paired]
            versus[when] = {
                m: _interval([_minus(a[m], b[m]) for a, b in pairs], m, True) for m in MEASURES
            }
        out[scenario] = {
            "bin_steps": bin_steps,
            "teams": teams,
            "regret_minus_ev": versus,
            "regret_minus_ev_bins": _paired_bins(sub, bin_steps),
        }
    return out


def _paired_bins(runs: Sequence[dict[str, Any]], bin_steps: int) -> list[dict[str, Any]]:
    """Per time bin, regret minus ev over the seeds where both teams still run."""
    series = {(r["team"], r["seed"]): r["series"] for r in runs}
    seeds = sorted({s for t, s in series if t == "regret"} & {s for t, s in series if t == "ev"})
    if not seeds:
        return []
    longest = max(len(series[(t, s)]["line"]) for s in seeds for t in ("regret", "ev"))
    bins = []
    for start in range(0, longest, bin_steps):
        both = [
            s for s in seeds if min(len(series[(t, s)]["line"]) for t in ("regret", "ev")) > start
        ]
        if not both:
            break
        pairs = [
            (
                window_measures(series[("regret", s)], start, start + bin_steps),
                window_measures(series[("ev", s)], start, start + bin_steps),
            )
            for s in both
        ]
        bins.append(
            {"start": start + 1, "seeds": len(both)}
            | {m: _interval([_minus(a[m], b[m]) for a, b in pairs], m, True) for m in MEASURES}
        )
    return bins


def _minus(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None else a - b
