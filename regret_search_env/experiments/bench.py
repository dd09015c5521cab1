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
the bench's process does, even when it is killed (SIGKILL): see
:mod:`regret_search_env.experiments.runner`. The pool's workers also draw the figures;
:func:`run_benches` runs several benches (``reproduce``'s two) on one pool, each bench
with its own directory, lock and files.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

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
from regret_search_env.agents import team_names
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
from regret_search_env.experiments.extras import episode_extras
from regret_search_env.experiments.runner import ENGINES, SharedPool, execute, run_task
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
    "BenchRun",
    "BenchSpec",
    "check_record",
    "config_digest",
    "draw_figures",
    "draw_replay_figure",
    "draw_result_figures",
    "episode_extras",
    "load_runs",
    "markdown_tables",
    "repair_tail",
    "replay_figure_names",
    "run_bench",
    "run_benches",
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


def run_bench(
    spec: BenchSpec,
    out: str | Path,
    jobs: int | None = None,
    backend: str = "process",
    ray_address: str | None = None,
    console: Console | None = None,
    progress: bool = True,
    engine: str = "vector",
) -> dict[str, Any]:
    """Run (or resume) a bench into ``out`` and write its summary, table and plots.

    ``engine`` plays the episodes on the batched simulator (``"vector"``,
    :mod:`regret_search_env.experiments.batch`) or on one environment per episode
    (``"env"``); both write the same records (the episodes are bit-identical), so a bench
    may be resumed on either.

    The directory is locked for the whole bench (a second bench on it is refused with a
    ``ValueError``), a cut-off last line of ``runs.jsonl`` is set aside, and only records of
    this configuration are counted (see the module docstring). Every problem with ``out``
    or its files a user can cause ends in a ``ValueError`` naming the file.

    Returns the summary (also written to ``out/summary.json``).
    """
    (summary,) = run_benches([(spec, out)], jobs, backend, ray_address, console, progress, engine)
    return summary


def run_benches(
    benches: Sequence[tuple[BenchSpec, str | Path]],
    jobs: int | None = None,
    backend: str = "process",
    ray_address: str | None = None,
    console: Console | None = None,
    progress: bool = True,
    engine: str = "vector",
    labels: Sequence[str] | None = None,
) -> list[dict[str, Any]]:
    """Run (or resume) several benches, each as :func:`run_bench` would; their summaries.

    Every directory is locked before any episode runs and stays locked until its outputs
    are written; each bench reads, resumes and appends to its own ``runs.jsonl`` as
    :func:`run_bench` does. With more than one job on the process backend one pool of
    workers (:class:`~regret_search_env.experiments.runner.SharedPool`) plays the episodes
    of all the benches, queued one bench after the other, and draws their figures: those
    that replay an episode (:func:`replay_figure_names`) once the episodes are queued, those
    of the results (:func:`draw_result_figures`) when the bench's last run is in. With one
    job, or Ray, the benches run one after the other in this process, figures included.
    ``labels`` (one per bench) name the benches' progress bars and are printed, each with
    its directory, before the bench's own notices.
    """
    check_choice("backend", backend, ("process", "ray"))
    check_choice("engine", engine, ENGINES)
    jobs = os.cpu_count() or 1 if jobs is None else check_int("jobs", jobs, low=1)
    console = console or Console(width=150)
    names = list(labels) if labels is not None else [None] * len(benches)
    with contextlib.ExitStack() as stack:
        opened: list[BenchRun] = []
        for name, (spec, out) in zip(names, benches, strict=True):
            if name is not None:
                console.print(f"{name}: {Path(out)}/")
            opened.append(stack.enter_context(BenchRun(spec, out, console)))
        bar = stack.enter_context(_progress(console, progress))
        bars = [
            bar.add_task("episodes" if name is None else f"episodes ({name})", total=len(b.todo))
            for name, b in zip(names, opened, strict=True)
        ]
        for task, b in zip(bars, opened, strict=True):
            if not b.todo:  # finished at once: its clock stops
                bar.update(task, completed=0)
        if backend == "ray" or jobs == 1 or not any(b.todo for b in opened):
            summaries = []
            for b, task in zip(opened, bars, strict=True):
                work = execute(b.todo, b.spec, jobs, backend, ray_address, engine)
                with contextlib.closing(work) as finished:
                    for record in finished:
                        b.add(record)
                        bar.advance(task)
                summary = b.summarise()
                with io_errors(b.out):
                    draw_figures(b.spec, b.out, summary)
                summaries.append(summary)
            return summaries
        pool = stack.enter_context(SharedPool(jobs))
        return _run_shared(opened, pool, engine, lambda i: bar.advance(bars[i]))


def _run_shared(
    benches: list[BenchRun], pool: SharedPool, engine: str, advance: Callable[[int], None]
) -> list[dict[str, Any]]:
    """:func:`run_benches` on one pool: every bench's episodes, then their figures."""
    left = [len(b.todo) for b in benches]
    summaries: list[dict[str, Any] | None] = [None] * len(benches)

    def complete(i: int) -> None:
        summaries[i] = benches[i].summarise()
        pool.submit_call(i, _draw_result_figures, benches[i].spec, benches[i].out, summaries[i])

    for i, b in enumerate(benches):
        pool.submit_runs(i, b.todo, b.spec, engine)
    for i, b in enumerate(benches):
        for name in replay_figure_names(b.spec):
            pool.submit_call(i, _draw_replay_figure, b.spec, b.out, name)
        if not left[i]:
            complete(i)
    for kind, i, value in pool.results():
        if kind == "runs":
            for record in value:
                benches[i].add(record)
                advance(i)
            left[i] -= len(value)
            if not left[i]:
                complete(i)
    assert all(s is not None for s in summaries)  # every bench's last run came in
    return [s for s in summaries if s is not None]


class BenchRun:
    """One bench while it runs: its directory locked, its finished runs read, records added.

    Entering locks ``out`` (refused at once while another bench holds it), sets aside a
    cut-off last line of ``runs.jsonl``, reads the records and checks them against the
    configuration (``config.json`` is written when missing), and says on ``console`` what
    a resumed bench found; ``todo`` is then the runs still to do, in the spec's order.
    :meth:`add` appends one finished run (flushed at once), :meth:`summarise` writes
    ``summary.json`` and ``table.md`` once every run is in. Leaving releases the lock.
    """

    def __init__(self, spec: BenchSpec, out: str | Path, console: Console) -> None:
        self.spec = spec
        self.out = Path(out)
        self.console = console
        self.todo: list[dict[str, Any]] = []
        self._done: dict[tuple[str, str, int], dict[str, Any]] = {}
        self._stack = contextlib.ExitStack()

    def __enter__(self) -> BenchRun:
        prepare_directory(self.out)
        with self._stack as stack:
            stack.enter_context(DirectoryLock(self.out))
            self._open()
            self._stack = stack.pop_all()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stack.close()

    def _open(self) -> None:
        """Read and check ``runs.jsonl``, find the runs to do, open the file to append."""
        spec, out = self.spec, self.out
        fingerprint = jsonable(spec.fingerprint())
        self.digest = digest = config_digest(fingerprint)
        runs_path = out / RUNS_FILE
        if runs_path.exists() and not runs_path.is_file():
            raise fail(
                "runs.jsonl", str(runs_path), f"a file of run records ({file_kind(runs_path)})"
            )
        with io_errors(out):
            aside = repair_tail(runs_path)
        if aside is not None:
            self.console.print(
                f"{runs_path} ended in a cut-off line (a bench killed while writing): "
                f"set aside as {aside.name}; that run is run again"
            )
        with io_errors(out):
            numbered = read_records(runs_path)
        check_config(out, fingerprint, digest, [r for _, r in numbered])
        done = self._done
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
        self.todo = [t for t in spec.tasks() if (t["scenario"], t["team"], t["seed"]) not in done]
        if done or ignored:
            notice = f"resuming: {len(done)} runs found in {runs_path}, {len(self.todo)} to go"
            if ignored:
                notice += f"; {ignored} records of another configuration ignored"
            if duplicates:
                notice += f"; {duplicates} duplicate records counted once"
            self.console.print(notice)
        with io_errors(out):
            self._sink = self._stack.enter_context(runs_path.open("a", encoding="utf-8"))

    def add(self, record: dict[str, Any]) -> None:
        """Check one finished run's record, tag it with the configuration and append it."""
        record["config"] = self.digest
        check_record(record, f"the run {record.get('scenario')!r}/{record.get('team')!r}")
        with io_errors(self.out):
            self._sink.write(json.dumps(record, allow_nan=False) + "\n")
            self._sink.flush()
        self._done[(record["scenario"], record["team"], record["seed"])] = record

    def summarise(self) -> dict[str, Any]:
        """Write ``summary.json`` and ``table.md`` of every run of the spec; the summary."""
        spec, done = self.spec, self._done
        # In the spec's order (scenario, team, seed), whatever order the runs finished in.
        runs = [done[(s, t, i)] for s in spec.scenarios for t in spec.teams for i in spec.seeds()]
        claims = check_claims(runs)
        summary: dict[str, Any] = {
            "seeds": {
                "first": spec.first_seed,
                "count": spec.n_seeds,
                **EVALUATION_SEEDS.to_dict(),
            },
            "rows": summarise(runs),
            "claims": claims,
            "warnings": claim_warnings(claims),
        }
        trends = fatigue.summarise_fatigue(runs)
        if trends:  # scenarios with a tiring human (see regret_search_env.experiments.fatigue)
            summary["fatigue"] = trends
        with io_errors(self.out):
            write_atomic(self.out / "summary.json", json.dumps(summary, indent=2))
            write_atomic(self.out / "table.md", markdown_tables(summary["rows"]))
        return summary


def draw_figures(spec: BenchSpec, out: Path, summary: dict[str, Any]) -> list[Path]:
    """Draw ``pareto.png``, ``queue_timeline.png`` and the figures of special scenarios.

    With ``path_planning``: ``path.png``; for every scenario with a tiring human:
    ``fatigue_trend.png`` (``fatigue_trend_<scenario>.png`` unless it is ``fatigue``).
    The queue timeline replays the first seed of the first multi-robot scenario for the
    ``regret`` and ``ev`` teams (or the first two teams benchmarked); the path figure replays
    the first seed of ``path_planning`` for the first team, a third of the way into the episode.
    The figures that replay an episode (:func:`draw_replay_figure`) need no results, the
    others (:func:`draw_result_figures`) only the summary: each can be drawn on its own.
    """
    pareto, *trends = draw_result_figures(spec, out, summary)
    replays = [draw_replay_figure(spec, out, name) for name in replay_figure_names(spec)]
    return [pareto, *replays, *trends]


def replay_figure_names(spec: BenchSpec) -> list[str]:
    """The figures of :func:`draw_replay_figure` that ``spec`` has, in the order drawn."""
    names = []
    if any(SCENARIOS[s].n_robots > 1 for s in spec.scenarios):
        names.append("queue_timeline")
    if "path_planning" in spec.scenarios:
        names.append("path")
    return names


def draw_replay_figure(spec: BenchSpec, out: Path, name: str) -> Path:
    """Draw ``out/<name>.png`` of :func:`replay_figure_names` (see :func:`draw_figures`)."""
    from regret_search_env import figures as plots

    check_choice("figure", name, ("queue_timeline", "path"))
    kw = {
        "ordering": spec.ordering,
        "regret_preset": spec.regret_preset,
        "regret_model": spec.regret_model(),
        **spec.overrides,
    }
    if name == "queue_timeline":
        multi = [s for s in spec.scenarios if SCENARIOS[s].n_robots > 1]
        teams = [t for t in ("regret", "ev") if t in spec.teams] or list(spec.teams[:2])
        timelines = {
            t: plots.record_queue_timeline(multi[0], t, spec.first_seed, **kw) for t in teams
        }
        return plots.plot_queue_timeline(timelines, out / "queue_timeline.png")
    snapshot = plots.record_path("path_planning", spec.teams[0], spec.first_seed, **kw)
    return plots.plot_path(snapshot, out / "path.png")


def draw_result_figures(spec: BenchSpec, out: Path, summary: dict[str, Any]) -> list[Path]:
    """Draw ``pareto.png`` and the fatigue trends of :func:`draw_figures` from ``summary``."""
    from regret_search_env import figures as plots

    written = [plots.plot_pareto(summary["rows"], out / "pareto.png")]
    for scenario, trend in summary.get("fatigue", {}).items():
        name = "fatigue_trend.png" if scenario == "fatigue" else f"fatigue_trend_{scenario}.png"
        written.append(plots.plot_fatigue_trend(trend, out / name, scenario=scenario))
    return written


def _draw_replay_figure(spec: BenchSpec, out: Path, name: str) -> Path:
    """:func:`draw_replay_figure` in a pool worker, a problem with ``out`` as its ValueError."""
    with io_errors(out):
        return draw_replay_figure(spec, out, name)


def _draw_result_figures(spec: BenchSpec, out: Path, summary: dict[str, Any]) -> list[Path]:
    """:func:`draw_result_figures` in a pool worker (see :func:`_draw_replay_figure`)."""
    with io_errors(out):
        return draw_result_figures(spec, out, summary)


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
