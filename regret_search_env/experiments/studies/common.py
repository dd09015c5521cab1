"""What every study shares: benches of configuration variants, and paired effects between them."""

from __future__ import annotations

import contextlib
import io
import time
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from regret_search_env.experiments.bench import BenchSpec, run_bench
from regret_search_env.experiments.claims import (
    Interval,
    difference_range,
    metric_range,
    unique_runs,
)
from regret_search_env.experiments.options import RunOptions
from regret_search_env.experiments.store import config_digest, jsonable, load_runs
from regret_search_env.files import write_atomic

__all__ = [
    "STUDY_METRICS",
    "RunStats",
    "bench_runs",
    "contrast_range",
    "format_interval",
    "paired_contrast",
    "paired_effect",
    "run_variants",
    "seeds_line",
    "write_study",
]

#: The headline quantities of docs/model.md section 10, in order: (metric, label).
STUDY_METRICS: tuple[tuple[str, str], ...] = (
    ("objects_found_pct", "found (%)"),
    ("human_services", "services"),
    ("avg_queue_length", "avg line"),
    ("duration_steps", "duration"),
    ("mission_cost", "mission cost"),
)


def bench_runs(spec: BenchSpec, out: str | Path) -> list[dict[str, Any]]:
    """The records of ``spec``'s configuration and seeds in the bench ``out``, in spec order."""
    digest = config_digest(jsonable(spec.fingerprint()))
    seeds = set(spec.seeds())
    records = load_runs(Path(out) / "runs.jsonl")
    found = unique_runs([r for r in records if r.get("config") == digest and r["seed"] in seeds])
    # In the spec's order (scenario, team, seed), whatever order the runs finished in, so
    # that every mean over them is summed in one order.
    place = {
        (s, t, i): n
        for n, (s, t, i) in enumerate(
            (s, t, i) for s in spec.scenarios for t in spec.teams for i in spec.seeds()
        )
    }
    return sorted(found, key=lambda r: place.get((r["scenario"], r["team"], r["seed"]), -1))


@dataclass
class RunStats:
    """How much work a study's benches did in this call: episodes run (not resumed), time."""

    #: Episodes run by this call (those found in the benches' files are not counted).
    episodes: int = 0
    #: Wall-clock seconds of the benches (summaries and figures included).
    seconds: float = 0.0

    @property
    def rate(self) -> float:
        """Episodes per second (0 when nothing ran)."""
        return self.episodes / self.seconds if self.episodes and self.seconds > 0 else 0.0

    def to_dict(self) -> dict[str, float]:
        """``{"episodes", "seconds", "episodes_per_second"}``."""
        return {
            "episodes": self.episodes,
            "seconds": self.seconds,
            "episodes_per_second": self.rate,
        }

    def line(self) -> str:
        """One line for the end of a study: episodes, seconds and episodes per second."""
        if not self.episodes:
            return f"0 episodes run (all resumed) in {self.seconds:.1f} s"
        return (
            f"{self.episodes} episodes in {self.seconds:.1f} s: "
            f"{self.rate:.1f} episodes/s (benches' summaries and figures included)"
        )


def _count(spec: BenchSpec, out: Path) -> int:
    """Records of ``spec`` already in ``out`` (0 where the bench cannot be read yet)."""
    try:
        return len(bench_runs(spec, out))
    except (ValueError, OSError):  # the bench itself refuses the directory, with its message
        return 0


def run_variants(
    out: str | Path,
    variants: Mapping[str, BenchSpec],
    options: RunOptions | None = None,
    *,
    stats: RunStats | None = None,
    per_variant: bool = False,
) -> dict[str, list[dict[str, Any]]]:
    """Run (or resume) one bench per variant into ``out/NAME``; the runs of each.

    Every spec is validated before the first bench starts (a bad one is refused before
    anything is written); each bench is resumable on its own. ``options`` says how the
    benches run (:class:`~regret_search_env.experiments.options.RunOptions`; ``None``: its
    defaults). ``stats``, when given, is increased by the episodes run and the seconds taken.

    By default the benches run one after the other, each spreading its episodes over
    ``options.jobs`` workers. With ``per_variant=True`` (and the process backend, more than
    one job) the benches themselves run that many at a time, each in one worker process: for
    many small benches (a grid of configurations) that saves starting a pool of workers per
    bench, which otherwise costs more than the bench's episodes. With ``backend="ray"`` one
    Ray session (local, or the cluster at ``ray_address``) serves every bench.
    """
    out = Path(out)
    options = RunOptions.of(options)
    options = replace(options, jobs=options.workers)
    start = time.perf_counter()
    before = {name: _count(spec, out / name) for name, spec in variants.items()}
    if per_variant and options.backend == "process" and options.workers > 1 and len(variants) > 1:
        _run_in_pool(out, variants, options)
    else:
        use_ray = options.backend == "ray"
        with _ray_session(options.ray_address) if use_ray else contextlib.nullcontext():
            for name, spec in variants.items():
                if options.console is not None:
                    options.console.print(f"{name}: {out / name}/")
                _bench(spec, out / name, options)
    runs = {name: bench_runs(spec, out / name) for name, spec in variants.items()}
    if stats is not None:
        stats.episodes += sum(len(runs[name]) - before[name] for name in variants)
        stats.seconds += time.perf_counter() - start
    return runs


@contextlib.contextmanager
def _ray_session(address: str | None) -> Iterator[None]:
    """One Ray session for all the benches (each bench would start and stop its own)."""
    try:
        import ray
    except ImportError:  # the bench says how to install it
        yield
        return
    started = not ray.is_initialized()
    if started:
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    try:
        yield
    finally:
        if started:
            ray.shutdown()


def _bench(spec: BenchSpec, out: Path, options: RunOptions) -> None:
    """One bench of ``spec`` into ``out``: the one place the run options reach ``run_bench``."""
    run_bench(
        spec,
        out,
        jobs=options.jobs,
        backend=options.backend,
        ray_address=options.ray_address,
        console=options.console,
        progress=options.progress,
        engine=options.engine,
    )


def _one_bench(args: tuple[BenchSpec, Path, RunOptions]) -> str:
    """A pool worker's bench (one worker, no progress bar); what it printed."""
    spec, out, options = args
    text = io.StringIO()
    console = Console(file=text, width=150)
    _bench(spec, out, replace(options, jobs=1, console=console, progress=False))
    return text.getvalue()


def _run_in_pool(out: Path, variants: Mapping[str, BenchSpec], options: RunOptions) -> None:
    """The benches of ``variants``, ``options.jobs`` at a time, one worker process each."""
    console = options.console or Console(width=150)
    worker = replace(options, console=None)  # a console stays in this process
    pool = ProcessPoolExecutor(max_workers=options.workers)
    try:
        futures = {
            pool.submit(_one_bench, (spec, out / name, worker)): name
            for name, spec in variants.items()
        }
        with Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=console,
            disable=not options.progress,
        ) as bar:
            task = bar.add_task("benches", total=len(futures))
            for fut in as_completed(futures):
                printed = fut.result().strip()
                if printed:
                    bar.console.print(f"{futures[fut]}: {out / futures[fut]}/\n{printed}")
                bar.advance(task)
    finally:  # on an error or an interruption, drop the benches not started yet
        pool.shutdown(wait=True, cancel_futures=True)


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


def contrast_range(metric: str, weights: Mapping[str, float]) -> tuple[float, float]:
    """The range of ``sum(w_t x_t)`` for every ``x_t`` in the range of ``metric``."""
    lo, hi = metric_range(metric)
    low = sum(w * (lo if w > 0 else hi) for w in weights.values() if w)
    high = sum(w * (hi if w > 0 else lo) for w in weights.values() if w)
    return (low, high)


def paired_contrast(
    runs: Sequence[dict[str, Any]],
    scenario: str,
    metric: str,
    weights: Mapping[str, float],
) -> dict[str, Any] | None:
    """``sum(weights[t] * metric(t))`` over teams ``t``, per seed; its mean and 95% interval.

    The contrast is formed on every seed that all the weighted teams ran (paired: the same
    world for every team), so, e.g., ``{"regret": 1, "ev": -1}`` is the paired difference
    regret - ev and ``{"a": 1, "b": -1, "c": -1, "d": 1}`` an interaction. The interval is
    clipped to the range the contrast can take (:func:`contrast_range`).

    Returns ``{"mean", "ci95", "n", "significant"}`` (``significant``: at least two seeds
    and an interval that excludes 0), or ``None`` without a common seed.
    """
    by: dict[str, dict[int, float]] = {t: {} for t in weights}
    for r in unique_runs(runs):
        if r["scenario"] == scenario and r["team"] in by:
            by[r["team"]][r["seed"]] = float(r["metrics"][metric])
    common = set.intersection(*(set(v) for v in by.values())) if by else set()
    seeds = sorted(common)
    if not seeds:
        return None
    values = [sum(w * by[t][s] for t, w in weights.items()) for s in seeds]
    diff = Interval.of(values, contrast_range(metric, weights))
    return {
        **diff.to_dict(),
        "n": diff.n,
        "significant": bool(diff.n >= 2 and (diff.lo > 0 or diff.hi < 0)),
    }


def format_interval(effect: dict[str, Any] | None) -> str:
    """An effect as ``+1.2 [+0.3, +2.1]``, with as many decimals as its size needs.

    One decimal when the largest of the mean and the bounds is at least 1 in size, two below
    1, three below 0.1 (so that a small significant effect does not read ``+0.0 [+0.0,
    +0.0]``); ``(n.s.)`` marks an interval that contains 0, ``0 (identical)`` an effect that
    is exactly 0 on every seed, ``-`` no effect (no common seed).
    """
    if effect is None:
        return "-"
    mean = effect["mean"]
    lo, hi = effect["ci95"]
    if mean == 0.0 and lo == 0.0 and hi == 0.0:
        return "0 (identical)"
    size = max(abs(mean), abs(lo), abs(hi))
    digits = 1 if size >= 1 else 2 if size >= 0.1 else 3
    mark = "" if effect["significant"] else " (n.s.)"
    return f"{mean:+.{digits}f} [{lo:+.{digits}f}, {hi:+.{digits}f}]{mark}"


def seeds_line(seeds: Mapping[str, Any]) -> str:
    """``"Paired over evaluation seeds 10000..10029 (30 seeds)"`` of a summary's ``seeds``."""
    first, count = seeds["first"], seeds["count"]
    return f"Paired over evaluation seeds {first}..{first + count - 1} ({count} seeds)"


def write_study(out: str | Path, summary: dict[str, Any], table: str, figure: str) -> None:
    """Write a study's ``summary.json``, ``table.md`` and ``FIGURE.png`` into ``out``.

    ``figure`` names the figure module: :mod:`regret_search_env.figures` ``.FIGURE``'s
    ``plot_FIGURE(summary, path)`` draws it (imported here, so a study module loads without
    matplotlib until it writes).
    """
    import importlib
    import json

    out = Path(out)
    write_atomic(out / "summary.json", json.dumps(summary, indent=2, allow_nan=False))
    write_atomic(out / "table.md", table)
    module = importlib.import_module(f"regret_search_env.figures.{figure}")
    getattr(module, f"plot_{figure}")(summary, out / f"{figure}.png")
