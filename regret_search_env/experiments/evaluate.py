"""A short paired evaluation: teams on the same worlds, mission cost with paired 95% intervals.

The training scripts in the repository's ``baselines/`` folder end with it: the policy they
just trained plays the same evaluation seeds as the analytic teams (from 10,000, worlds no
training saw; :mod:`~regret_search_env.experiments.seeds`), so the differences are paired
(docs/model.md section 10).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from regret_search_env.agents import make_team, run_episode
from regret_search_env.experiments.claims import Interval
from regret_search_env.experiments.seeds import evaluation_seeds

__all__ = ["paired_cost_table"]


def paired_cost_table(
    scenario: str, teams: Mapping[str, str], seeds: int, reference: str = "ev"
) -> str:
    """Play each team on the first ``seeds`` evaluation seeds; the table of mission costs.

    Args:
        scenario: A scenario name.
        teams: Row label -> team name of :func:`~regret_search_env.agents.make_team` (for
            example ``{"ppo (this run)": "learned:runs/ppo", "ev": "ev"}``).
        seeds: How many paired seeds.
        reference: The row label the paired differences are taken against.

    Returns:
        The table as text: per team the mean mission cost with its 95% interval and the
        paired difference to ``reference`` (``-`` on the reference's own row).
    """
    costs: dict[str, list[float]] = {name: [] for name in teams}
    worlds = evaluation_seeds(seeds)
    for seed in worlds:
        for name, team in teams.items():
            team_env, agent = make_team(team, scenario, seed=seed)
            costs[name].append(run_episode(team_env, agent, seed=seed)["mission_cost"])
    lines = [
        f"\n{scenario}: mission cost over {seeds} paired seeds "
        f"({worlds.start}..{worlds.stop - 1}, evaluation seeds)",
        f"{'team':<16}{'mean [95% interval]':>32}{f'paired difference to {reference}':>36}",
    ]
    for name in teams:
        mine = Interval.of(costs[name])
        diff = Interval.of(np.subtract(costs[name], costs[reference]))
        paired = "-" if name == reference else f"{diff.mean:.1f} [{diff.lo:.1f}, {diff.hi:.1f}]"
        lines.append(
            f"{name:<16}{f'{mine.mean:.1f} [{mine.lo:.1f}, {mine.hi:.1f}]':>32}{paired:>36}"
        )
    return "\n".join(lines)
