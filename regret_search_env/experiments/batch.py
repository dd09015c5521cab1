"""Bench episodes on the batched simulator: ``regret-search bench --engine vector``.

:func:`play_seeds` plays one episode per seed with a batch of ``B`` slots
(:class:`~regret_search_env.vector.VectorSearch`), handing each slot the next seed as its
episode ends, and
:func:`run_tasks` turns a bench's tasks into the very records
:func:`~regret_search_env.experiments.runner.run_task` writes: the same metrics (every
episode is bit-identical to the environment's), the same extras and, for a tiring human,
the same per-step series; only ``seconds`` differs (the batch's wall time per episode).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from regret_search_env._validation import check_int
from regret_search_env.agents import make_team
from regret_search_env.agents.batch import BatchTeam
from regret_search_env.decision import DEFAULT_PRESET, RegretModel
from regret_search_env.experiments import fatigue as fatigue_series
from regret_search_env.experiments.extras import path_extras
from regret_search_env.vector import VectorSearch

if TYPE_CHECKING:  # pragma: no cover
    from regret_search_env.experiments.bench import BenchSpec

__all__ = ["DEFAULT_BATCH", "play_seeds", "run_tasks"]

#: Episodes a bench holds at once per (scenario, team) on the batched simulator.
DEFAULT_BATCH = 256


def play_seeds(
    batch: VectorSearch,
    team: BatchTeam,
    seeds: Sequence[int],
    regret: RegretModel | None = None,
) -> Iterator[tuple[int, dict[str, float], dict[str, list[Any]] | None]]:
    """Play one episode per seed; yield ``(seed, metrics, series)`` as each one ends.

    ``batch`` must not reset ended episodes itself (``autoreset=False``). With a fatigue
    model and ``regret`` given, ``series`` is the episode's per-step series of
    :mod:`~regret_search_env.experiments.fatigue` (else ``None``). The metrics include the
    bench's extras (:func:`~regret_search_env.experiments.extras.episode_extras`).
    """
    n = batch.n_envs
    queue = iter(seeds)
    first = list(itertools.islice(queue, n))
    slot_seed: list[int | None] = [*first, *([None] * (n - len(first)))]
    batch.reset_episodes(range(len(first)), first)
    team.reset(range(len(first)), first)
    recording = regret is not None and batch.fatigues() is not None
    series = [fatigue_series.empty_series() for _ in range(n)] if recording else None
    one_robot = batch.n_robots == 1
    dist = batch.env.distances()
    while True:
        active = batch.active
        if not active.any():
            return
        obs = batch.obs.copy() if series is not None else batch.obs  # step() overwrites it
        actions = team.act(obs, active)
        before = batch.fatigues() if series is not None else None
        _, _, terminated, truncated, infos = batch.step(actions)
        if series is not None:
            assert regret is not None and before is not None
            lines = batch.line_lengths()
            for b in np.flatnonzero(active).tolist():
                fatigue_series.record_step(
                    series[b], obs[b], actions[b], float(before[b]), int(lines[b]),
                    batch.layout, batch.config, regret,
                )  # fmt: skip
        for b in np.flatnonzero(terminated | truncated).tolist():
            metrics = infos["final_metrics"][b]
            metrics["overtakes"] = float(batch.overtakes(b))
            if one_robot:
                metrics.update(path_extras(batch.path_cells(b, 0), dist, batch.local_costs(b, 0)))
            seed = slot_seed[b]
            assert seed is not None
            yield seed, metrics, None if series is None else series[b]
            nxt = next(queue, None)
            slot_seed[b] = nxt
            if nxt is not None:
                batch.reset_episodes([b], [nxt])
                team.reset([b], [nxt])
                if series is not None:
                    series[b] = fatigue_series.empty_series()


def run_tasks(
    tasks: Sequence[dict[str, Any]], spec: BenchSpec, batch_size: int = DEFAULT_BATCH
) -> Iterator[dict[str, Any]]:
    """The bench records of ``tasks``, played ``batch_size`` at a time per (scenario, team)."""
    batch_size = check_int("batch_size", batch_size, low=1)
    groups: dict[tuple[str, str], list[int]] = {}
    for task in tasks:
        groups.setdefault((task["scenario"], task["team"]), []).append(task["seed"])
    for (scenario, team_name), seeds in groups.items():
        start = time.perf_counter()
        env, agent = make_team(
            team_name,
            scenario,
            ordering=spec.ordering,
            regret_preset=spec.regret_preset,
            regret_model=spec.regret_model(),
            seed=seeds[0],
            trusted=spec.trust_policy_files,
            **spec.overrides,
        )
        size = min(batch_size, len(seeds))
        batch = VectorSearch(env, size, autoreset=False)
        team = BatchTeam(agent, size, env.possible_agents)
        regret = None
        if env.config.fatigue is not None:
            regret = spec.regret_model() or RegretModel.preset(spec.regret_preset or DEFAULT_PRESET)
        for done, (seed, metrics, series) in enumerate(play_seeds(batch, team, seeds, regret), 1):
            record: dict[str, Any] = {
                "scenario": scenario,
                "team": team_name,
                "seed": seed,
                "metrics": metrics,
                "seconds": (time.perf_counter() - start) / done,
            }
            if series is not None:
                record["series"] = series
            yield record
