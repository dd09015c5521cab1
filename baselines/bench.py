"""``regret-search bench``: compare teams over many paired worlds, resumably.

Every ``(scenario, team, seed)`` is one episode; seed ``i`` gives every team the same world
(common random numbers, SPEC section 1), so differences between teams are paired. Results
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
    "warnings": [...]}`` (claims and warnings of :mod:`baselines.claims`), and for scenarios
    with a tiring human (runs.jsonl then also keeps each run's per-step ``series``)
    ``"fatigue"``: the time-resolved request share, line length and risk attitude of
    :func:`baselines.fatigue.summarise_fatigue`.
``table.md``
    One table per scenario in the paper's layout, each entry a mean with its 95% interval.

Work runs in a process pool (``--jobs``, default: the machine's cores) or as Ray tasks on a
local or existing Ray cluster (``--backend ray``, ``--ray-address``). Pool workers end when
the bench's process does, even when it is killed (SIGKILL): see :func:`_worker_init`.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import hashlib
import itertools
import json
import math
import os
import signal
import sys
import threading
import time
from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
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
from baselines import fatigue
from baselines.claims import MIN_CLAIM_SEEDS, check_claims, claim_warnings, summarise
from regret_search_env._validation import check_choice, check_int, fail
from regret_search_env.agents import make_team, run_episode, team_names
from regret_search_env.decision import DEFAULT_PRESET, RegretModel
from regret_search_env.env.config import SCENARIOS, ScenarioConfig
from regret_search_env.env.observation import OBSERVATION_VERSION
from regret_search_env.station import METHODS

#: Columns of ``table.md``: (metric, heading), the paper's four first.
TABLE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("avg_queue_length", "average queue length"),
    ("objects_found_pct", "objects found (%)"),
    ("human_services", "human services"),
    ("duration_steps", "task duration (steps)"),
    ("false_alarms", "false alarms"),
    ("team_cost", "team cost"),
)

RUNS_FILE = "runs.jsonl"
CONFIG_FILE = "config.json"
LOCK_FILE = "bench.lock"
#: The fields every record of ``runs.jsonl`` has.
RECORD_FIELDS = ("scenario", "team", "seed", "metrics")


@dataclass(frozen=True)
class BenchSpec:
    """What a bench runs: scenarios x teams x seeds ``0 .. n_seeds - 1``."""

    scenarios: tuple[str, ...]
    teams: tuple[str, ...]
    n_seeds: int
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

    def tasks(self) -> list[dict[str, Any]]:
        """Every run, seed-major so that paired runs finish close together."""
        return [
            {"scenario": s, "team": t, "seed": i}
            for i in range(self.n_seeds)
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
            "overrides": {k: _jsonable(v) for k, v in sorted(self.overrides.items())},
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
    else:  # a tiring human: keep the per-step series of baselines.fatigue as well
        regret = spec.regret_model() or RegretModel.preset(spec.regret_preset or DEFAULT_PRESET)
        metrics, series = fatigue.play_recording(env, agent, task["seed"], regret)
    metrics.update(episode_extras(env))
    record = {**task, "metrics": metrics, "seconds": time.perf_counter() - start}
    if series is not None:
        record["series"] = series
    return record


def episode_extras(env: Any) -> dict[str, float]:
    """Measures of an episode beyond ``metrics()`` that the claims of SPEC section 9 use.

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


def config_digest(fingerprint: dict[str, Any]) -> str:
    """The short hash every run record carries: SHA-256 of the canonical JSON, 16 hex digits.

    Canonical: keys sorted, no spaces, after a JSON round trip (so a fingerprint and the
    ``config.json`` it was written to give the same digest).
    """
    canonical = json.dumps(_jsonable(fingerprint), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:16]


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
    _prepare_directory(out)
    with _DirectoryLock(out):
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
    fingerprint = _jsonable(spec.fingerprint())
    digest = config_digest(fingerprint)
    runs_path = out / RUNS_FILE
    if runs_path.exists() and not runs_path.is_file():
        raise fail("runs.jsonl", str(runs_path), f"a file of run records ({_kind(runs_path)})")
    with _io_errors(out):
        aside = repair_tail(runs_path)
    if aside is not None:
        console.print(
            f"{runs_path} ended in a cut-off line (a bench killed while writing): "
            f"set aside as {aside.name}; that run is run again"
        )
    with _io_errors(out):
        numbered = _read_records(runs_path)
    _check_config(out, fingerprint, digest, [r for _, r in numbered])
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
    _check_same_metrics(runs_path, done, where)
    todo = [t for t in spec.tasks() if (t["scenario"], t["team"], t["seed"]) not in done]
    if done or ignored:
        notice = f"resuming: {len(done)} runs found in {runs_path}, {len(todo)} to go"
        if ignored:
            notice += f"; {ignored} records of another configuration ignored"
        if duplicates:
            notice += f"; {duplicates} duplicate records counted once"
        console.print(notice)
    with _io_errors(out):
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
            with _io_errors(out):
                sink.write(json.dumps(record, allow_nan=False) + "\n")
                sink.flush()
            done[(record["scenario"], record["team"], record["seed"])] = record
            bar.advance(task_id)
    # In the spec's order (scenario, team, seed), whatever order the runs finished in.
    runs = [
        done[(s, t, i)] for s in spec.scenarios for t in spec.teams for i in range(spec.n_seeds)
    ]
    claims = check_claims(runs)
    summary: dict[str, Any] = {
        "rows": summarise(runs),
        "claims": claims,
        "warnings": claim_warnings(claims),
    }
    trends = fatigue.summarise_fatigue(runs)
    if trends:  # scenarios with a tiring human (see baselines.fatigue)
        summary["fatigue"] = trends
    with _io_errors(out):
        _write_atomic(out / "summary.json", json.dumps(summary, indent=2))
        _write_atomic(out / "table.md", markdown_tables(summary["rows"]))
        draw_figures(spec, out, summary)
    return summary


def draw_figures(spec: BenchSpec, out: Path, summary: dict[str, Any]) -> list[Path]:
    """Draw ``pareto.png``, ``queue_timeline.png`` and the figures of special scenarios.

    With ``path_planning``: ``path.png``; for every scenario with a tiring human:
    ``fatigue_trend.png`` (``fatigue_trend_<scenario>.png`` unless it is ``fatigue``).
    The queue timeline replays seed 0 of the first multi-robot scenario for the ``regret``
    and ``ev`` teams (or the first two teams benchmarked); the path figure replays seed 0
    of ``path_planning`` for the first team, a third of the way into the episode.
    """
    from baselines import plots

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
        timelines = {t: plots.record_queue_timeline(multi[0], t, 0, **kw) for t in teams}
        written.append(plots.plot_queue_timeline(timelines, out / "queue_timeline.png"))
    if "path_planning" in spec.scenarios:
        snapshot = plots.record_path("path_planning", spec.teams[0], 0, **kw)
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


def load_runs(path: str | Path) -> list[dict[str, Any]]:
    """Read ``runs.jsonl``: every record, validated (:func:`check_record`), in file order.

    A last line without its newline (a bench killed while writing it) is not a record and
    is left out (:func:`run_bench` sets it aside before appending). Any other line that is
    not a valid record raises a ``ValueError`` naming the file and the line; blank lines
    are skipped. Records of every configuration are returned (see their ``"config"``).
    """
    return [r for _, r in _read_records(Path(path))]


def _read_records(path: Path) -> list[tuple[int, dict[str, Any]]]:
    """``(line number, record)`` of every complete line of ``path`` (see :func:`load_runs`)."""
    if not path.exists():
        return []
    if not path.is_file():
        raise fail("runs.jsonl", str(path), f"a file of run records ({_kind(path)})")
    lines = path.read_bytes().split(b"\n")[:-1]  # the part after the last newline: cut off
    records: list[tuple[int, dict[str, Any]]] = []
    errors: list[tuple[int, str]] = []
    for number, raw in enumerate(lines, start=1):
        if not raw.strip():
            continue
        where = f"{path} line {number}"
        try:
            text = raw.decode("utf-8")
            record = json.loads(text)
            check_record(record, where, text)
        except UnicodeDecodeError:
            errors.append((number, str(fail(where, _clip(raw), "UTF-8 text (a JSON record)"))))
        except json.JSONDecodeError as err:
            errors.append((number, str(fail(where, _clip(text), f"a JSON record ({err})"))))
        except ValueError as err:
            errors.append((number, str(err)))
        else:
            records.append((number, record))
    if errors:
        first = errors[0][1]
        more = [n for n, _ in errors[1:]]
        also = ""
        if more:
            shown = ", ".join(map(str, more[:5])) + (", ..." if len(more) > 5 else "")
            also = f" (also line{'s' if len(more) > 1 else ''} {shown})"
        raise ValueError(
            f"{first}{also}; fix or delete the malformed line(s) (their runs are then run "
            "again), or give a new --out"
        )
    return records


def check_record(record: Any, where: str, text: str | None = None) -> None:
    """Raise a ``ValueError`` (naming ``where``) unless ``record`` is a valid run record.

    A record is a JSON object with ``scenario`` and ``team`` (strings), ``seed`` (an integer
    >= 0) and ``metrics`` (a non-empty object of finite numbers); ``config`` if present is a
    string, ``series`` if present an object of equally long lists of finite numbers (or
    null). ``text`` is the line it was read from, shown when the record is not an object.
    """
    allowed = "a run record: a JSON object with " + ", ".join(RECORD_FIELDS)
    if not isinstance(record, dict):
        shown = _clip(text) if text is not None else type(record).__name__
        raise fail(where, shown, f"{allowed} (this is a JSON {_json_type(record)})")
    missing = [k for k in RECORD_FIELDS if k not in record]
    if missing:
        shown = _clip(text) if text is not None else sorted(record)
        raise fail(where, shown, f"{allowed} (missing: {', '.join(missing)})")
    for name in ("scenario", "team"):
        if not isinstance(record[name], str):
            raise fail(f"{where}: {name}", record[name], "a name (a string)")
    seed = record["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise fail(f"{where}: seed", seed, "an integer >= 0")
    metrics = record["metrics"]
    if not isinstance(metrics, dict) or not metrics:
        raise fail(f"{where}: metrics", _clip(json.dumps(metrics)), "a non-empty JSON object")
    for name, value in metrics.items():
        if not _finite(value):
            raise fail(f"{where}: metrics[{name!r}]", value, "a finite number")
    if "config" in record and not isinstance(record["config"], str):
        raise fail(f"{where}: config", record["config"], "a configuration digest (a string)")
    series = record.get("series")
    if series is not None:
        if not isinstance(series, dict) or set(series) < set(fatigue.SERIES):
            raise fail(
                f"{where}: series",
                _clip(json.dumps(series)),
                "an object of the lists " + ", ".join(fatigue.SERIES),
            )
        lengths = set()
        for name in fatigue.SERIES:
            values = series[name]
            if not isinstance(values, list) or not all(v is None or _finite(v) for v in values):
                raise fail(
                    f"{where}: series[{name!r}]",
                    _clip(json.dumps(values)),
                    "a list of finite numbers (or null)",
                )
            lengths.add(len(values))
        if len(lengths) > 1:
            raise fail(f"{where}: series", sorted(lengths), "lists of one length")


def repair_tail(path: str | Path) -> Path | None:
    """Set aside a last line cut short by a killed bench, so that appends stay parsable.

    When ``path`` does not end with a newline, the bytes after its last newline are written
    to ``<path>.fragment-<UTC time>`` (kept for inspection) and cut off ``path``. Returns
    the fragment's file, or None when there was nothing to repair.
    """
    path = Path(path)
    if not path.exists():
        return None
    with path.open("rb+") as f:
        size = f.seek(0, os.SEEK_END)
        if size == 0:
            return None
        f.seek(size - 1)
        if f.read(1) == b"\n":
            return None
        cut, stop = 0, size
        while stop > 0:  # the last newline, read backwards in blocks
            start = max(0, stop - 65536)
            f.seek(start)
            i = f.read(stop - start).rfind(b"\n")
            if i >= 0:
                cut = start + i + 1
                break
            stop = start
        f.seek(cut)
        fragment = f.read()
        stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
        for attempt in itertools.count():
            suffix = "" if attempt == 0 else f"-{attempt}"
            aside = path.with_name(f"{path.name}.fragment-{stamp}{suffix}")
            try:
                with aside.open("xb") as keep:
                    keep.write(fragment)
                break
            except FileExistsError:
                continue
        f.truncate(cut)
    return aside


def _check_same_metrics(
    path: Path, done: dict[tuple[str, str, int], dict[str, Any]], where: dict[Any, int]
) -> None:
    """Refuse records of one (scenario, team) that carry different metrics (naming lines)."""
    first: dict[tuple[str, str], tuple[int, set[str]]] = {}
    for key, r in done.items():
        names = set(r["metrics"])
        line, want = first.setdefault(key[:2], (where[key], names))
        if names != want:
            raise ValueError(
                f"{path} line {where[key]}: metrics = {sorted(names)} are not those of line "
                f"{line} ({sorted(want)}), a run of the same scenario and team; fix or "
                "delete the malformed line, or give a new --out"
            )


def _read_config(out: Path) -> dict[str, Any] | None:
    """``config.json`` of ``out`` (None if there is none), refused if it is not one."""
    path = out / CONFIG_FILE
    if not path.exists():
        return None
    hint = "restore it, delete it (the runs' own fingerprints then decide), or give a new --out"
    if not path.is_file():
        raise fail("config.json", str(path), f"a file ({_kind(path)}); {hint}")
    with _io_errors(out):
        raw = path.read_bytes()
    try:
        stored = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise fail(
            "config.json",
            str(path),
            f"the configuration a bench wrote, a JSON object (it is not JSON: {err}); {hint}",
        ) from None
    if not isinstance(stored, dict):
        raise fail(
            "config.json",
            str(path),
            f"the configuration a bench wrote, a JSON object (it is a JSON "
            f"{_json_type(stored)}); {hint}",
        )
    return stored


def _check_config(
    out: Path, fingerprint: dict[str, Any], digest: str, records: Sequence[dict[str, Any]]
) -> None:
    """Refuse a directory of another configuration; write ``config.json`` if it is missing.

    With ``config.json`` present it must equal ``fingerprint``. Without it, the records
    decide: any of another digest, or without one (their configuration is unknown), make
    the directory another bench's.
    """
    stored = _read_config(out)
    if stored is not None:
        if stored != fingerprint:
            raise ValueError(_describe_change(out, stored, fingerprint))
        return
    others = Counter(r.get("config") for r in records if r.get("config") != digest)
    if None in others:
        raise ValueError(
            f"out = {str(out)!r} holds {others[None]} runs of an unknown configuration: "
            f"their records carry no configuration digest (written by an older "
            f"regret-search bench) and {CONFIG_FILE} is missing; restore {CONFIG_FILE}, or "
            "give a new --out"
        )
    if others:
        raise ValueError(
            f"out = {str(out)!r} holds {sum(others.values())} runs of another configuration "
            f"(digest {', '.join(sorted(others))}; this bench's is {digest}) and its "
            f"{CONFIG_FILE}, which would say which, is missing: give a new --out, or rerun "
            "the bench that wrote them"
        )
    with _io_errors(out):
        _write_atomic(out / CONFIG_FILE, json.dumps(fingerprint, indent=2))


def _describe_change(out: Path, stored: dict[str, Any], given: dict[str, Any]) -> str:
    """The refusal of a changed configuration: what differs, and how to continue that bench.

    ``stored`` is the directory's ``config.json``, ``given`` this bench's fingerprint. Where
    command-line flags can give the stored configuration back (ordering, teams, scenarios,
    regret preset or profile) the message names them; otherwise (another library version,
    other overrides, a retrained policy) only a new ``--out`` helps.
    """
    changed = sorted(k for k in set(stored) | set(given) if stored.get(k) != given.get(k))
    items: list[str] = []
    flags: list[str] = []
    by_flags = True  # whether command-line flags alone can give the stored configuration
    for key in changed:
        old, new = stored.get(key), given.get(key)
        detail = ""
        if key in ("ordering", "teams", "regret_preset", "library_version"):
            detail = f"{_brief(old)} there, {_brief(new)} here"
        if key == "ordering" and isinstance(old, str):
            flags.append(f"--ordering {old}")
        elif key == "teams" and isinstance(old, list):
            flags.append("--teams " + ",".join(map(str, old)))
        elif key == "scenarios" and isinstance(old, dict) and isinstance(new, dict):
            if set(old) != set(new):
                detail = f"{','.join(old)} there, {','.join(new)} here"
                flags.append("--scenario " + ",".join(old))
            if any(old[s] != new[s] for s in set(old) & set(new)):
                by_flags = False  # their settings differ: overrides or another library
                detail = (detail + "; " if detail else "") + "their settings"
        elif key == "regret_preset" and old is not None:
            flags.append(f"--regret-preset {old}")
        elif key in ("regret_preset", "regret_params") and stored.get("regret_preset") is None:
            if not any(f.startswith("--regret-profile") for f in flags):
                flags.append(
                    "--regret-profile PROFILE.json (a profile with the parameters "
                    f"{json.dumps(stored.get('regret_params'))})"
                )
        elif key == "regret_params":
            if "regret_preset" not in changed:  # the same preset with other values
                by_flags = False
        else:
            by_flags = False  # versions, overrides, policies, garbage: no flag gives them back
        items.append(f"{key} ({detail})" if detail else key)
    head = (
        f"out = {str(out)!r} holds a bench of another configuration "
        f"(it differs in {', '.join(items)})"
    )
    if by_flags and flags:
        return f"{head}; to continue that bench, run it with {' '.join(flags)}; or give a new --out"
    return (
        f"{head}; it cannot be continued with these flags, library and policies (see "
        f"{out / CONFIG_FILE}): give a new --out"
    )


def markdown_tables(rows: Sequence[dict[str, Any]]) -> str:
    """One markdown table per scenario, each entry ``mean [lo, hi]``.

    A scenario with fewer than :data:`~baselines.claims.MIN_CLAIM_SEEDS` seeds gets a note
    under its heading: its intervals rest on very few values.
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
    """The note of a table over ``n`` < :data:`~baselines.claims.MIN_CLAIM_SEEDS` seeds."""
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


def _prepare_directory(out: Path) -> None:
    """Create ``out`` (and its parents) or refuse it in one line: a file, or not creatable."""
    if out.exists() and not out.is_dir():
        raise fail("out", str(out), "a directory (it is a file)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise fail("out", str(out), "a directory (a part of its path is a file)") from None
    except OSError as err:
        raise fail("out", str(out), f"a directory that can be created ({err.strerror})") from None


@contextlib.contextmanager
def _io_errors(out: Path) -> Iterator[None]:
    """Turn an ``OSError`` on the bench's files into the one-line ``ValueError`` of ``out``."""
    try:
        yield
    except OSError as err:
        what = f"{err.filename}: " if err.filename else ""
        raise fail(
            "out",
            str(out),
            f"a bench directory that can be read and written ({what}{err.strerror or err})",
        ) from None


class _DirectoryLock:
    """An exclusive, non-blocking lock on ``out/bench.lock``, held while a bench runs.

    ``fcntl.flock`` (``msvcrt.locking`` on Windows): the system drops it when the process
    ends, by SIGKILL too, so a killed bench never leaves a stale lock. The file keeps the
    holder's process id, for the refusal's message.
    """

    def __init__(self, out: Path) -> None:
        self.out = out
        self.path = out / LOCK_FILE
        self.fd: int | None = None

    def __enter__(self) -> _DirectoryLock:
        with _io_errors(self.out):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            _lock(fd)
        except OSError as err:
            holder = _read_pid(self.path)
            os.close(fd)
            if err.errno in (errno.EAGAIN, errno.EWOULDBLOCK, errno.EACCES):
                raise fail(
                    "out",
                    str(self.out),
                    "a directory no other bench is writing to (another bench"
                    + (f", process {holder}," if holder else "")
                    + f" holds {self.path}): wait for it to finish, or give a new --out",
                ) from None
            raise fail(
                "out", str(self.out), f"a directory that can be locked ({err.strerror})"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self.fd = fd
        return self

    def __exit__(self, *exc: object) -> None:
        if self.fd is not None:
            with contextlib.suppress(OSError):
                _unlock(self.fd)
            os.close(self.fd)
            self.fd = None


if os.name == "nt":  # pragma: no cover - Windows
    import msvcrt

    def _lock(fd: int) -> None:
        msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)

    def _unlock(fd: int) -> None:
        os.lseek(fd, 0, os.SEEK_SET)
        msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)

else:
    import fcntl

    def _lock(fd: int) -> None:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)

    def _unlock(fd: int) -> None:
        fcntl.flock(fd, fcntl.LOCK_UN)


def _kind(path: Path) -> str:
    """What ``path`` is, when it is not the regular file it should be."""
    return "it is a directory" if path.is_dir() else "it is not a regular file"


def _read_pid(path: Path) -> int | None:
    try:
        return int(path.read_text().strip() or "x")
    except (OSError, ValueError):
        return None


def _write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file: a reader never sees half of it."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _json_type(value: Any) -> str:
    names = {list: "array", str: "string", int: "number", float: "number", bool: "boolean"}
    return "null" if value is None else names.get(type(value), type(value).__name__)


def _clip(text: str | bytes, limit: int = 60) -> str | bytes:
    return (
        text if len(text) <= limit else text[:limit] + ("..." if isinstance(text, str) else b"...")
    )


def _brief(value: Any) -> str:
    return ",".join(map(str, value)) if isinstance(value, list) else repr(value)


def _jsonable(value: Any) -> Any:
    return json.loads(json.dumps(value, default=repr))
