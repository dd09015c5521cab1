"""``regret-search bench``: compare teams over many paired worlds, resumably.

Every ``(scenario, team, seed)`` is one episode; seed ``i`` gives every team the same world
(common random numbers, docs/model.md section 1), so differences between teams are paired. Results
go to ``DIR``:

``config.json``
    What defines the runs (library and observation versions, ordering, regret parameters,
    overrides, scenario configurations, teams): :meth:`BenchSpec.fingerprint`. A bench in an
    existing ``DIR`` with another configuration is refused rather than mixed (the message
    says what differs and, where flags can say it, how to continue that bench); more seeds
    in the same ``DIR`` are fine.
``runs.jsonl``
    One line per finished run, appended and flushed as each run finishes: an interrupted
    bench resumes where it stopped (finished runs are never recomputed). Every record
    carries ``"config"``, the :func:`config_digest` of the configuration that made it, and
    only records of the bench's own configuration are ever counted, so results do not
    depend on ``config.json`` alone: with it deleted, runs of another configuration are
    refused, not reported as this one. Records written before records carried the digest
    count as ``config.json``'s configuration when it is there, and are refused (unknown
    configuration) when it is not. Each ``(scenario, team, seed)`` counts once. A last line
    cut short (a bench killed while writing) is set aside as
    ``runs.jsonl.fragment-<UTC time>`` and cut off before the bench appends; any other line
    that is not a valid record (not JSON, not an object, missing fields, a metric that is
    not a finite number) is refused with the file and line number.
``bench.lock``
    The bench holds an exclusive lock on it (``fcntl.flock``; ``msvcrt.locking`` on Windows)
    from before it reads ``config.json`` until it has written its outputs; a second bench on
    the same ``DIR`` is refused at once. The operating system releases the lock when the
    process ends, however it ends.
``summary.json``
    ``{"rows": [{"scenario", "team", "n_seeds", "metrics": {NAME: {"mean", "ci95"}}}],
    "claims": [{"scenario", "claim", "holds", "outcome", "n", "warning", "detail"}],
    "warnings": [...]}`` (claims and warnings of
    :mod:`~regret_search_env.experiments.claims`), and for scenarios with a tiring human
    (runs.jsonl then also keeps each run's per-step ``series``) ``"fatigue"``: the
    time-resolved request share, line length and risk attitude of
    :func:`regret_search_env.experiments.fatigue.summarise_fatigue`.
``table.md``
    One table per scenario in the paper's layout, each entry a mean with its 95% interval.

Work runs in a process pool (``--jobs``, default: the machine's cores) or as Ray tasks on a
local or existing Ray cluster (``--backend ray``, ``--ray-address``). Pool workers end when
the bench's process does, even when it is killed (SIGKILL): see :func:`_worker_init`.
"""

from __future__ import annotations

import contextlib
import ctypes
import itertools
import json
import os
import signal
import sys
import threading
import time
from collections import Counter
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

import regret_search_env
from regret_search_env._validation import check_choice, check_int, fail
from regret_search_env.agents import make_team, run_episode, team_names
from regret_search_env.decision import DEFAULT_PRESET, RegretModel
from regret_search_env.env.config import SCENARIOS, ScenarioConfig
from regret_search_env.env.observation import OBSERVATION_VERSION
from regret_search_env.experiments import fatigue
from regret_search_env.experiments.claims import (
    MIN_CLAIM_SEEDS,
    check_claims,
    claim_warnings,
    summarise,
)
from regret_search_env.experiments.seeds import EVALUATION_SEEDS, check_evaluation_seeds
from regret_search_env.experiments.store import (
    CONFIG_FILE,
    LOCK_FILE,
    RECORD_FIELDS,
    RUNS_FILE,
    DirectoryLock,
    check_config,
    check_record,
    check_same_metrics,
    config_digest,
    file_kind,
    io_errors,
    jsonable,
    load_runs,
    prepare_directory,
    read_records,
    repair_tail,
)
from regret_search_env.files import write_atomic
from regret_search_env.station import METHODS

__all__ = [  # the directory's files are read and written by experiments.store
    "CONFIG_FILE",
    "LOCK_FILE",
    "RECORD_FIELDS",
    "RUNS_FILE",
    "TABLE_COLUMNS",
    "BenchSpec",
    "check_record",
    "config_digest",
    "draw_figures",
    "episode_extras",
    "load_runs",
    "markdown_tables",
    "repair_tail",
    "run_bench",
    "run_task",
    "small_seeds_note",
]

#: Columns of ``table.md``: (metric, heading). The headline quantities of docs/model.md
#: section 10 first: objects found against the human's workload, then the line, the
#: duration and the mission cost; the incurred cost last, labelled as such.
TABLE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("objects_found_pct", "found (%)"),
    ("human_services", "services"),
    ("avg_queue_length", "avg line"),
    ("duration_steps", "duration"),
    ("mission_cost", "mission cost"),
    ("false_alarms", "false alarms"),
    ("incurred_cost", "incurred cost"),
)


@dataclass(frozen=True)
class BenchSpec:
    """What a bench runs: scenarios x teams x seeds ``first_seed .. first_seed + n_seeds - 1``.

    The seeds must be evaluation seeds (:mod:`~regret_search_env.experiments.seeds`): from
    10,000 by default, so that no world the calibration or training saw reports a result.
    """

    scenarios: tuple[str, ...]
    teams: tuple[str, ...]
    n_seeds: int
    #: The first world seed (an evaluation seed; the seeds themselves are not part of the
    #: fingerprint: each record carries its own, and only the spec's seeds are summarised).
    first_seed: int = EVALUATION_SEEDS.start
    ordering: str = "paper"
    regret_preset: str | None = None
    overrides: dict[str, Any] = field(default_factory=dict)
    #: Parameters of a regret model used instead of the preset (a measured person's).
    regret_params: dict[str, float] | None = None
    #: Let learned teams load raw SB3/RLlib files, which executes code from them (not part
    #: of the fingerprint: it changes what may load, not the results).
    trust_policy_files: bool = False

    def __post_init__(self) -> None:
        if not self.scenarios:
            raise fail("scenarios", self.scenarios, "at least one of " + ", ".join(SCENARIOS))
        for s in self.scenarios:
            check_choice("scenario", s, tuple(SCENARIOS))
        _check_distinct("scenarios", self.scenarios)
        if not self.teams:
            raise fail("teams", self.teams, "at least one of " + ", ".join(team_names()))
        for t in self.teams:
            if not (t.startswith("learned:") or t == "ppo"):
                check_choice("team", t, tuple(n for n in team_names() if ":" not in n))
        _check_distinct("teams", self.teams)
        check_int("seeds", self.n_seeds, low=1)
        check_evaluation_seeds(self.first_seed, self.n_seeds)
        check_choice("ordering", self.ordering, METHODS)
        for s in self.scenarios:  # validates the overrides against every scenario
            ScenarioConfig.from_scenario(s, **self.overrides)
        if self.regret_params is not None:
            RegretModel(**self.regret_params)  # validated
        self._check_learned_teams()

    def _check_learned_teams(self) -> None:
        """Refuse, before any episode, a learned team that cannot play every scenario.

        ``ppo`` needs a policy shipped for each scenario; ``learned:PATH`` a saved policy
        whose observation layout and action space fit each scenario's environment.
        """
        learned = [t for t in self.teams if t == "ppo" or t.startswith("learned:")]
        if not learned:
            return
        from regret_search_env.agents.learned import (
            LearnedAgent,
            check_compatible,
            read_metadata,
            shipped_policy,
        )
        from regret_search_env.regret_search_v0 import parallel_env

        for team in learned:
            for scenario in self.scenarios:
                if team == "ppo":
                    try:
                        shipped_policy(scenario)
                    except ValueError as err:
                        raise ValueError(f"team 'ppo' cannot play every scenario: {err}") from None
                    continue
                path = team.removeprefix("learned:")
                metadata = read_metadata(path)
                env = parallel_env(
                    scenario,
                    station=metadata.get("station", "regret"),
                    ordering=self.ordering,
                    regret_preset=self.regret_preset or metadata.get("regret_preset"),
                    **self.overrides,
                )
                check_compatible(metadata, env, source=f"team {team!r} (scenario {scenario!r})")
                # Reads the policy's files now (an untrusted raw SB3/RLlib file is refused
                # here, before any episode, not when its first episode runs).
                LearnedAgent.load(path, env, trusted=self.trust_policy_files)

    def regret_model(self) -> RegretModel | None:
        """The regret model given by parameters, if any (else the preset is used)."""
        return None if self.regret_params is None else RegretModel(**self.regret_params)

    def seeds(self) -> range:
        """The world seeds of the bench, ``first_seed .. first_seed + n_seeds - 1``."""
        return range(self.first_seed, self.first_seed + self.n_seeds)

    def tasks(self) -> list[dict[str, Any]]:
        """Every run, seed-major so that paired runs finish close together."""
        return [
            {"scenario": s, "team": t, "seed": i}
            for i in self.seeds()
            for s in self.scenarios
            for t in self.teams
        ]

    def fingerprint(self) -> dict[str, Any]:
        """Everything that defines the result of a run (the seed count excluded).

        With learned teams also ``policies``: the digest of each policy's files
        (:func:`~regret_search_env.agents.learned.policy_digest`), so a policy retrained in
        place is a new configuration.
        """
        preset = self.regret_preset or DEFAULT_PRESET
        params = self.regret_params or RegretModel.preset(preset).params()
        out = {
            "library_version": regret_search_env.__version__,
            "observation_version": OBSERVATION_VERSION,
            "scenarios": {
                s: ScenarioConfig.from_scenario(s, **self.overrides).to_dict()
                for s in self.scenarios
            },
            "teams": list(self.teams),
            "ordering": self.ordering,
            "regret_preset": None if self.regret_params else preset,
            "regret_params": params,
            "overrides": {k: jsonable(v) for k, v in sorted(self.overrides.items())},
        }
        policies = self.policy_digests()
        if policies:  # only then: fingerprints of benches without learned teams are unchanged
            out["policies"] = policies
        return out

    def policy_digests(self) -> dict[str, str]:
        """``{team (or ppo/scenario): digest}`` of the saved policies the teams play."""
        from regret_search_env.agents.learned import policy_digest, shipped_policy

        out: dict[str, str] = {}
        for team in self.teams:
            if team.startswith("learned:"):
                out[team] = policy_digest(team.removeprefix("learned:"))
            elif team == "ppo":
                for scenario in self.scenarios:
                    try:
                        out[f"ppo/{scenario}"] = policy_digest(shipped_policy(scenario))
                    except ValueError:  # none shipped: the run itself will say so
                        continue
        return out


def run_task(task: dict[str, Any], spec: BenchSpec) -> dict[str, Any]:
    """Run one ``(scenario, team, seed)`` episode and return its record."""
    start = time.perf_counter()
    env, agent = make_team(
        task["team"],
        task["scenario"],
        ordering=spec.ordering,
        regret_preset=spec.regret_preset,
        regret_model=spec.regret_model(),
        seed=task["seed"],
        trusted=spec.trust_policy_files,
        **spec.overrides,
    )
    series = None
    if env.config.fatigue is None:
        metrics = run_episode(env, agent, seed=task["seed"])
    else:  # a tiring human: keep the per-step series of experiments.fatigue as well
        regret = spec.regret_model() or RegretModel.preset(spec.regret_preset or DEFAULT_PRESET)
        metrics, series = fatigue.play_recording(env, agent, task["seed"], regret)
    metrics.update(episode_extras(env))
    record = {**task, "metrics": metrics, "seconds": time.perf_counter() - start}
    if series is not None:
        record["series"] = series
    return record


def episode_extras(env: Any) -> dict[str, float]:
    """Measures of an episode beyond ``metrics()`` that the claims of docs/model.md section 9 use.

    * ``overtakes``: waiting robots placed behind a newcomer, summed over steps (the line is
      dynamic when this is positive);
    * for one-robot scenarios, the path measures of the ``path_planning`` claim:
      ``path_step_distance`` (mean length of a move), ``path_random_distance`` (mean
      distance from the robot to the unvisited cells it could have gone to instead) and
      ``path_early_cost_gain`` (expected local cost of the first half of the visited cells
      minus that of the second half: positive when cheap cells come first).
    """
    out = {"overtakes": float(sum(len(ev.overtaken) for ev in env.history))}
    if env.config.n_robots == 1:
        cells = env.path_cells(0)
        dist = env.distances()
        moves = [dist[a, b] for a, b in itertools.pairwise(cells)]
        unvisited = np.ones(env.config.cells_per_region, dtype=bool)
        alternatives = []
        for a in cells[:-1]:
            unvisited[a] = False
            if unvisited.any():
                alternatives.append(float(dist[a, unvisited].mean()))
        cost = env.local_costs(0)[cells]
        half = len(cells) // 2
        out["path_step_distance"] = float(np.mean(moves)) if moves else 0.0
        out["path_random_distance"] = float(np.mean(alternatives)) if alternatives else 0.0
        out["path_early_cost_gain"] = (
            float(cost[:half].mean() - cost[half:].mean()) if half else 0.0
        )
    return out


def _worker(args: tuple[dict[str, Any], BenchSpec]) -> dict[str, Any]:
    return run_task(*args)


def run_bench(
    spec: BenchSpec,
    out: str | Path,
    jobs: int | None = None,
    backend: str = "process",
    ray_address: str | None = None,
    console: Console | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Run (or resume) a bench into ``out`` and write its summary, table and plots.

    The directory is locked for the whole bench (a second bench on it is refused with a
    ``ValueError``), a cut-off last line of ``runs.jsonl`` is set aside, and only records of
    this configuration are counted (see the module docstring). Every problem with ``out``
    or its files a user can cause ends in a ``ValueError`` naming the file.

    Returns the summary (also written to ``out/summary.json``).
    """
    check_choice("backend", backend, ("process", "ray"))
    jobs = os.cpu_count() or 1 if jobs is None else check_int("jobs", jobs, low=1)
    console = console or Console(width=150)
    out = Path(out)
    prepare_directory(out)
    with DirectoryLock(out):
        return _run_locked(spec, out, jobs, backend, ray_address, console, progress)


def _run_locked(
    spec: BenchSpec,
    out: Path,
    jobs: int,
    backend: str,
    ray_address: str | None,
    console: Console,
    progress: bool,
) -> dict[str, Any]:
    """:func:`run_bench` once ``out`` exists and is locked."""
    fingerprint = jsonable(spec.fingerprint())
    digest = config_digest(fingerprint)
    runs_path = out / RUNS_FILE
    if runs_path.exists() and not runs_path.is_file():
        raise fail("runs.jsonl", str(runs_path), f"a file of run records ({file_kind(runs_path)})")
    with io_errors(out):
        aside = repair_tail(runs_path)
    if aside is not None:
        console.print(
            f"{runs_path} ended in a cut-off line (a bench killed while writing): "
            f"set aside as {aside.name}; that run is run again"
        )
    with io_errors(out):
        numbered = read_records(runs_path)
    check_config(out, fingerprint, digest, [r for _, r in numbered])
    done: dict[tuple[str, str, int], dict[str, Any]] = {}
    where: dict[tuple[str, str, int], int] = {}
    ignored = duplicates = 0
    for line, r in numbered:
        if r.get("config", digest) != digest:
            ignored += 1
            continue
        key = (r["scenario"], r["team"], r["seed"])
        if key in done:
            duplicates += 1
            continue
        done[key] = r
        where[key] = line
    check_same_metrics(runs_path, done, where)
    todo = [t for t in spec.tasks() if (t["scenario"], t["team"], t["seed"]) not in done]
    if done or ignored:
        notice = f"resuming: {len(done)} runs found in {runs_path}, {len(todo)} to go"
        if ignored:
            notice += f"; {ignored} records of another configuration ignored"
        if duplicates:
            notice += f"; {duplicates} duplicate records counted once"
        console.print(notice)
    with io_errors(out):
        sink = runs_path.open("a", encoding="utf-8")
    with (
        sink,
        _progress(console, progress) as bar,
        contextlib.closing(_execute(todo, spec, jobs, backend, ray_address)) as finished,
    ):
        task_id = bar.add_task("episodes", total=len(todo))
        for record in finished:
            record["config"] = digest
            check_record(record, f"the run {record.get('scenario')!r}/{record.get('team')!r}")
            with io_errors(out):
                sink.write(json.dumps(record, allow_nan=False) + "\n")
                sink.flush()
            done[(record["scenario"], record["team"], record["seed"])] = record
            bar.advance(task_id)
    # In the spec's order (scenario, team, seed), whatever order the runs finished in.
    runs = [done[(s, t, i)] for s in spec.scenarios for t in spec.teams for i in spec.seeds()]
    claims = check_claims(runs)
    summary: dict[str, Any] = {
        "seeds": {"first": spec.first_seed, "count": spec.n_seeds, **EVALUATION_SEEDS.to_dict()},
        "rows": summarise(runs),
        "claims": claims,
        "warnings": claim_warnings(claims),
    }
    trends = fatigue.summarise_fatigue(runs)
    if trends:  # scenarios with a tiring human (see regret_search_env.experiments.fatigue)
        summary["fatigue"] = trends
    with io_errors(out):
        write_atomic(out / "summary.json", json.dumps(summary, indent=2))
        write_atomic(out / "table.md", markdown_tables(summary["rows"]))
        draw_figures(spec, out, summary)
    return summary


def draw_figures(spec: BenchSpec, out: Path, summary: dict[str, Any]) -> list[Path]:
    """Draw ``pareto.png``, ``queue_timeline.png`` and the figures of special scenarios.

    With ``path_planning``: ``path.png``; for every scenario with a tiring human:
    ``fatigue_trend.png`` (``fatigue_trend_<scenario>.png`` unless it is ``fatigue``).
    The queue timeline replays the first seed of the first multi-robot scenario for the
    ``regret`` and ``ev`` teams (or the first two teams benchmarked); the path figure replays
    the first seed of ``path_planning`` for the first team, a third of the way into the episode.
    """
    from regret_search_env import figures as plots

    kw = {
        "ordering": spec.ordering,
        "regret_preset": spec.regret_preset,
        "regret_model": spec.regret_model(),
        **spec.overrides,
    }
    written = [plots.plot_pareto(summary["rows"], out / "pareto.png")]
    multi = [s for s in spec.scenarios if SCENARIOS[s].n_robots > 1]
    teams = [t for t in ("regret", "ev") if t in spec.teams] or list(spec.teams[:2])
    if multi:
        timelines = {
            t: plots.record_queue_timeline(multi[0], t, spec.first_seed, **kw) for t in teams
        }
        written.append(plots.plot_queue_timeline(timelines, out / "queue_timeline.png"))
    if "path_planning" in spec.scenarios:
        snapshot = plots.record_path("path_planning", spec.teams[0], spec.first_seed, **kw)
        written.append(plots.plot_path(snapshot, out / "path.png"))
    for scenario, trend in summary.get("fatigue", {}).items():
        name = "fatigue_trend.png" if scenario == "fatigue" else f"fatigue_trend_{scenario}.png"
        written.append(plots.plot_fatigue_trend(trend, out / name, scenario=scenario))
    return written


def _execute(
    todo: list[dict[str, Any]], spec: BenchSpec, jobs: int, backend: str, address: str | None
) -> Iterable[dict[str, Any]]:
    """Yield run records as they finish."""
    if not todo:
        return
    if backend == "ray":
        yield from _execute_ray(todo, spec, address)
    elif jobs == 1:
        for task in todo:
            yield run_task(task, spec)
    else:
        pool = ProcessPoolExecutor(
            max_workers=jobs, initializer=_worker_init, initargs=(os.getpid(),)
        )
        try:
            futures = [pool.submit(_worker, (task, spec)) for task in todo]
            for fut in as_completed(futures):
                yield fut.result()
        finally:  # on an error or an interruption, drop the runs not started yet
            pool.shutdown(wait=True, cancel_futures=True)


#: Seconds between two looks of a pool worker at its parent (the portable fallback).
PARENT_POLL_SECONDS = 0.5
_PR_SET_PDEATHSIG = 1


def _worker_init(bench_pid: int) -> None:
    """Pool initializer: make this worker end when the bench's process ends.

    Without it, workers of a bench killed with SIGKILL run on (and then wait forever) while
    holding their memory. On Linux the kernel sends the worker SIGTERM when its parent dies
    (``prctl(PR_SET_PDEATHSIG)``); everywhere a daemon thread also checks every
    :data:`PARENT_POLL_SECONDS` whether the worker's parent changed (it is re-parented when
    the parent dies) and ends the worker then. A worker whose bench ``bench_pid`` is already
    gone when it starts ends at once (a bench that is itself process 1, as in a container,
    is fine).
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the thread remains
            pass
    parent = os.getppid()
    if parent != bench_pid and not _alive(bench_pid):
        os._exit(1)  # the bench died before this worker was set up

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_SECONDS)
        os._exit(1)

    if os.name == "posix":  # elsewhere getppid() does not change when the parent dies
        threading.Thread(target=watch, name="exit-with-bench", daemon=True).start()


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists (POSIX: signal 0)."""
    if os.name != "posix":  # os.kill would terminate the process on Windows
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _execute_ray(
    todo: list[dict[str, Any]], spec: BenchSpec, address: str | None
) -> Iterable[dict[str, Any]]:
    """The same work as Ray tasks, on a local Ray or the cluster at ``address``."""
    try:
        import ray
    except ImportError as exc:  # pragma: no cover - depends on the extra
        raise ImportError("--backend ray needs Ray: pip install 'regret-search-env[ray]'") from exc
    started = not ray.is_initialized()
    if started:
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    remote = ray.remote(run_task)
    try:
        pending = [remote.remote(task, spec) for task in todo]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            yield ray.get(ready[0])
    finally:
        if started:
            ray.shutdown()


def markdown_tables(rows: Sequence[dict[str, Any]]) -> str:
    """One markdown table per scenario, each entry ``mean [lo, hi]``.

    A scenario with fewer than
    :data:`~regret_search_env.experiments.claims.MIN_CLAIM_SEEDS` seeds gets a note under its
    heading: its intervals rest on very few values.
    """
    parts = []
    for scenario in dict.fromkeys(r["scenario"] for r in rows):
        sub = [r for r in rows if r["scenario"] == scenario]
        parts.append(f"### {scenario} ({sub[0]['n_seeds']} paired seeds)\n")
        if sub[0]["n_seeds"] < MIN_CLAIM_SEEDS:
            parts.append(f"*{small_seeds_note(sub[0]['n_seeds'])}*\n")
        parts.append("| team | " + " | ".join(h for _, h in TABLE_COLUMNS) + " |")
        parts.append("|---|" + "---|" * len(TABLE_COLUMNS))
        for r in sub:
            cells = [_fmt_interval(r["metrics"][m]) for m, _ in TABLE_COLUMNS]
            parts.append(f"| {r['team']} | " + " | ".join(cells) + " |")
        parts.append("")
    return "\n".join(parts)


def _fmt_interval(stat: dict[str, Any]) -> str:
    lo, hi = stat["ci95"]
    return f"{stat['mean']:.2f} [{lo:.2f}, {hi:.2f}]"


def _progress(console: Console, enabled: bool) -> Progress:
    return Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        disable=not enabled,
    )


def small_seeds_note(n: int) -> str:
    """The note of a table over fewer than ``MIN_CLAIM_SEEDS`` seeds (``n`` of them)."""
    return (
        f"only {n} seeds (fewer than {MIN_CLAIM_SEEDS}): the intervals rest on very few "
        "values; run more seeds (the same --out resumes) before drawing conclusions"
    )


def _check_distinct(name: str, values: Sequence[str]) -> None:
    """Refuse a name given twice (it would count every run of it twice)."""
    twice = [v for v, k in Counter(values).items() if k > 1]
    if twice:
        raise fail(
            name,
            ",".join(values),
            f"distinct names ({', '.join(repr(v) for v in twice)} given more than once)",
        )
