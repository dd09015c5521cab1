"""What every study shares: benches of configuration variants, and paired effects between them."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from rich.console import Console

from regret_search_env.experiments.bench import BenchSpec, run_bench
from regret_search_env.experiments.claims import (
    Interval,
    difference_range,
    metric_range,
    unique_runs,
)
from regret_search_env.experiments.store import config_digest, jsonable, load_runs

__all__ = ["STUDY_METRICS", "bench_runs", "paired_effect", "run_variants"]

#: The headline quantities of docs/model.md section 10, in order: (metric, label).
STUDY_METRICS: tuple[tuple[str, str], ...] = (
    ("objects_found_pct", "found (%)"),
    ("human_services", "services"),
    ("avg_queue_length", "avg line"),
    ("duration_steps", "duration"),
    ("mission_cost", "mission cost"),
)


def bench_runs(spec: BenchSpec, out: str | Path) -> list[dict[str, Any]]:
    """The records of ``spec``'s configuration and seeds in the bench directory ``out``."""
    digest = config_digest(jsonable(spec.fingerprint()))
    seeds = set(spec.seeds())
    records = load_runs(Path(out) / "runs.jsonl")
    return unique_runs([r for r in records if r.get("config") == digest and r["seed"] in seeds])


def run_variants(
    out: str | Path,
    variants: Mapping[str, BenchSpec],
    *,
    jobs: int | None = None,
    backend: str = "process",
    ray_address: str | None = None,
    console: Console | None = None,
    progress: bool = True,
) -> dict[str, list[dict[str, Any]]]:
    """Run (or resume) one bench per variant into ``out/NAME``; the runs of each.

    Every spec is validated before the first bench starts (a bad one is refused before
    anything is written); each bench is resumable on its own.
    """
    out = Path(out)
    runs: dict[str, list[dict[str, Any]]] = {}
    for name, spec in variants.items():
        if console is not None:
            console.print(f"{name}: {out / name}/")
        run_bench(
            spec,
            out / name,
            jobs=jobs,
            backend=backend,
            ray_address=ray_address,
            console=console,
            progress=progress,
        )
        runs[name] = bench_runs(spec, out / name)
    return runs


def paired_effect(
    changed: Sequence[dict[str, Any]],
    base: Sequence[dict[str, Any]],
    scenario: str,
    team: str,
    metric: str,
) -> dict[str, Any] | None:
    """``metric(changed) - metric(base)`` of ``team`` in ``scenario``, paired by seed.

    Returns ``{"mean", "ci95", "n", "base", "changed", "significant"}`` (``base`` and
    ``changed`` the two means over the common seeds; ``significant``: the 95% interval
    excludes 0), or ``None`` without a common seed.
    """

    def values(runs: Sequence[dict[str, Any]]) -> dict[int, float]:
        return {
            r["seed"]: float(r["metrics"][metric])
            for r in runs
            if r["scenario"] == scenario and r["team"] == team
        }

    a, b = values(changed), values(base)
    seeds = sorted(set(a) & set(b))
    if not seeds:
        return None
    diff = Interval.of([a[s] - b[s] for s in seeds], difference_range(metric_range(metric)))
    return {
        **diff.to_dict(),
        "n": diff.n,
        "base": sum(b[s] for s in seeds) / len(seeds),
        "changed": sum(a[s] for s in seeds) / len(seeds),
        "significant": bool(diff.n >= 2 and (diff.lo > 0 or diff.hi < 0)),
    }
