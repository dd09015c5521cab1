"""The ``choices`` study: each modelling choice switched to its alternative, and its effect.

The model has choices the paper leaves open or that a reader could make otherwise
(docs/model.md sections 2, 3, 6 and 7). Each is a configuration option
(:class:`~regret_search_env.env.config.ScenarioConfig`), so its effect is measured, not
argued: for every choice of :data:`CHOICES` the study runs the teams with that one option
switched to its alternative, on the same evaluation seeds as the defaults, and reports the
paired difference (alternative - default) of every headline figure
(:data:`~regret_search_env.experiments.studies.common.STUDY_METRICS`) with its 95% interval,
for each team in each scenario.

Output (``regret-search study choices --out DIR``)::

    DIR/default/                 the bench at the defaults (resumable)
    DIR/<field>=<alternative>/   one bench per choice switched (resumable)
    DIR/summary.json             the choices, the seeds, every effect
    DIR/table.md                 the choices table and the effects, one table per scenario
    DIR/choices.png              the effects, one panel per scenario and headline figure
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from regret_search_env._validation import check_choice, fail
from regret_search_env.experiments.options import RunOptions
from regret_search_env.experiments.seeds import EVALUATION_SEEDS

if TYPE_CHECKING:
    from regret_search_env.experiments.bench import BenchSpec

__all__ = [
    "CHOICES",
    "CHOICES_SCENARIOS",
    "CHOICES_TEAMS",
    "Choice",
    "choices_table",
    "format_effect",
    "run_choices",
]


@dataclass(frozen=True)
class Choice:
    """One modelling choice: the option, our value, the alternative and what the paper says."""

    #: The :class:`~regret_search_env.env.config.ScenarioConfig` field.
    field: str
    #: Our value (the default).
    ours: Any
    #: The alternative the study switches to.
    alternative: Any
    #: What the paper says (in our words), and so why there is a choice at all.
    paper: str
    #: Where docs/model.md describes it.
    where: str

    @property
    def variant(self) -> str:
        """The name of the alternative's bench directory: ``field=alternative``."""
        return f"{self.field}={self.alternative}"


#: The choices, in the order of the model's description.
CHOICES: tuple[Choice, ...] = (
    Choice(
        "decision_p",
        "posterior",
        "prior_predictive",
        "decides on the probability that the robot's detection is correct, without saying "
        "whether before the reading (the prior-predictive p-bar) or after it (the posterior)",
        "section 2",
    ),
    Choice(
        "stop_rule",
        "declared",
        "all_cells",
        "the search ends once the team has declared K objects (false alarms among the "
        "declarations); a team that declares fast ends the task early",
        "section 6",
    ),
    Choice(
        "human_cost_at",
        "service",
        "admission",
        "a robot at position n of the line costs c_H(n); when the cost is charged (on "
        "admission or on service) is not said",
        "section 3",
    ),
    Choice(
        "exchange",
        "next_step",
        "same_step",
        "does not say whether a robot that leaves the line moves in that step or the next",
        "section 6",
    ),
    Choice(
        "revisits",
        True,
        False,
        "the look-ahead's recursion only excludes the current cell, so a plan may revisit a "
        "cell; a look-ahead over distinct cells is the alternative",
        "section 7",
    ),
)
#: The scenarios of the study by default: both paper scenarios.
CHOICES_SCENARIOS = ("high_accuracy_low_cost", "low_accuracy_high_cost")
#: The teams of the study by default: the paper's two.
CHOICES_TEAMS = ("ev", "regret")


def run_choices(
    out: str | Path,
    n_seeds: int = 30,
    first_seed: int = EVALUATION_SEEDS.start,
    scenarios: Sequence[str] = CHOICES_SCENARIOS,
    teams: Sequence[str] = CHOICES_TEAMS,
    fields: Sequence[str] | None = None,
    regret_preset: str | None = None,
    options: RunOptions | None = None,
) -> dict[str, Any]:
    """Run (or resume) the study into ``out``; write and return its summary.

    Args:
        out: The output directory (a bench per variant inside it).
        n_seeds: Paired seeds (>= 1).
        first_seed: The first evaluation seed.
        scenarios: The scenarios (default: both paper scenarios).
        teams: The teams (default: ``ev`` and ``regret``).
        fields: The choices to switch, by field (default: all of :data:`CHOICES`).
        regret_preset: The regret parameters (``None``: the default preset).
        options: How the benches run (:class:`~regret_search_env.experiments.options.RunOptions`:
            workers, backend, console, progress bars; ``None``: its defaults).

    Raises:
        ValueError: Naming the argument, for an unknown field, scenario or team, a bad seed.
    """
    # The benchmark is imported here, not with the module: the command line reads CHOICES.
    from regret_search_env.experiments.bench import BenchSpec
    from regret_search_env.experiments.studies.common import (
        STUDY_METRICS,
        paired_effect,
        run_variants,
        write_study,
    )

    names = tuple(c.field for c in CHOICES)
    fields = names if fields is None else tuple(fields)
    if not fields:
        raise fail("choices", fields, "at least one of " + ", ".join(names))
    for f in fields:
        check_choice("choice", f, names)
    chosen = [c for c in CHOICES if c.field in fields]

    def spec(overrides: dict[str, Any]) -> BenchSpec:
        return BenchSpec(
            scenarios=tuple(scenarios),
            teams=tuple(teams),
            n_seeds=n_seeds,
            first_seed=first_seed,
            regret_preset=regret_preset,
            overrides=overrides,
        )

    variants = {"default": spec({})}
    variants.update({c.variant: spec({c.field: c.alternative}) for c in chosen})
    runs = run_variants(out, variants, options)
    effects: dict[str, Any] = {}
    for c in chosen:
        effects[c.variant] = {
            s: {
                t: {
                    m: paired_effect(runs[c.variant], runs["default"], s, t, m)
                    for m, _ in STUDY_METRICS
                }
                for t in teams
            }
            for s in scenarios
        }
    summary = {
        "study": "choices",
        "seeds": {"first": first_seed, "count": n_seeds, **EVALUATION_SEEDS.to_dict()},
        "scenarios": list(scenarios),
        "teams": list(teams),
        "metrics": [m for m, _ in STUDY_METRICS],
        "choices": [{**asdict(c), "variant": c.variant} for c in chosen],
        "effects": effects,
    }
    write_study(out, summary, choices_table(summary), "choices")
    return summary


def format_effect(effect: dict[str, Any] | None) -> str:
    """An effect as ``+1.2 [+0.3, +2.1]``, marked when it is not significant or exactly 0.

    ``(n.s.)`` when the interval contains 0; ``0 (identical)`` when the alternative gave the
    same value on every seed.
    """
    if effect is None:
        return "-"
    lo, hi = effect["ci95"]
    if effect["mean"] == 0.0 and lo == 0.0 and hi == 0.0:
        return "0 (identical)"
    mark = "" if effect["significant"] else " (n.s.)"
    return f"{effect['mean']:+.1f} [{lo:+.1f}, {hi:+.1f}]{mark}"


def choices_table(summary: dict[str, Any]) -> str:
    """The study's ``table.md``: the choices, then their effects per scenario."""
    from regret_search_env.experiments.studies.common import STUDY_METRICS, seeds_line

    seeds = summary["seeds"]
    labels = dict(STUDY_METRICS)
    parts = [
        "# Modelling choices and their effects",
        "",
        seeds_line(seeds) + ": each effect is alternative - ours, mean [95% interval]; "
        "(n.s.) marks an interval that contains 0; 0 (identical), the same value on every seed.",
        "",
        "| choice | the paper | ours | alternative | docs/model.md |",
        "|---|---|---|---|---|",
    ]
    for c in summary["choices"]:
        parts.append(
            f"| `{c['field']}` | {c['paper']} | `{c['ours']}` | `{c['alternative']}` | "
            f"{c['where']} |"
        )
    parts.append("")
    for scenario in summary["scenarios"]:
        parts += [
            f"## {scenario}",
            "",
            "| alternative | team | " + " | ".join(labels[m] for m in summary["metrics"]) + " |",
            "|---|---|" + "---|" * len(summary["metrics"]),
        ]
        for c in summary["choices"]:
            for team in summary["teams"]:
                by_metric = summary["effects"][c["variant"]][scenario][team]
                cells = [format_effect(by_metric[m]) for m in summary["metrics"]]
                parts.append(f"| `{c['variant']}` | {team} | " + " | ".join(cells) + " |")
        parts.append("")
    return "\n".join(parts)
