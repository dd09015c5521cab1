"""``regret-search bench``: compare teams over many paired worlds, resumably.

Every ``(scenario, team, seed)`` is one episode; seed ``i`` gives every team the same world
(common random numbers, SPEC section 1), so differences between teams are paired. Results
go to ``DIR``:

``config.json``
    What defines the runs (library and observation versions, ordering, regret parameters,
    overrides, scenario configurations, teams). A bench in an existing ``DIR`` with another
    configuration is refused rather than mixed; more seeds in the same ``DIR`` are fine.
``runs.jsonl``
    One line per finished run, appended and flushed as each run finishes: an interrupted
    bench resumes where it stopped (finished runs are never recomputed).
``summary.json``
    ``{"rows": [{"scenario", "team", "n_seeds", "metrics": {NAME: {"mean", "ci95"}}}],
    "claims": [{"scenario", "claim", "holds", "detail"}]}``, and for scenarios with a tiring
    human (runs.jsonl then also keeps each run's per-step ``series``) ``"fatigue"``: the
    time-resolved request share, line length and risk attitude of
    :func:`baselines.fatigue.summarise_fatigue`.
``table.md``
    One table per scenario in the paper's layout, each entry a mean with its 95% interval.

Work runs in a process pool (``--jobs``, default: the machine's cores) or as Ray tasks on a
local or existing Ray cluster (``--backend ray``, ``--ray-address``).
"""

from __future__ import annotations

import itertools
import json
import os
import time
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
from baselines import fatigue
from baselines.claims import check_claims, summarise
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
        if not self.teams:
            raise fail("teams", self.teams, "at least one of " + ", ".join(team_names()))
        for t in self.teams:
            if not (t.startswith("learned:") or t == "ppo"):
                check_choice("team", t, tuple(n for n in team_names() if ":" not in n))
        check_int("seeds", self.n_seeds, low=1)
        check_choice("ordering", self.ordering, METHODS)
        for s in self.scenarios:  # validates the overrides against every scenario
            ScenarioConfig.from_scenario(s, **self.overrides)
        if self.regret_params is not None:
            RegretModel(**self.regret_params)  # validated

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
        cells = env._paths[0]
        dist = env._dist
        moves = [dist[a, b] for a, b in itertools.pairwise(cells)]
        unvisited = np.ones(env.config.cells_per_region, dtype=bool)
        alternatives = []
        for a in cells[:-1]:
            unvisited[a] = False
            if unvisited.any():
                alternatives.append(float(dist[a, unvisited].mean()))
        cost = env._local_cost[0, cells]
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

    Returns the summary (also written to ``out/summary.json``).
    """
    check_choice("backend", backend, ("process", "ray"))
    jobs = os.cpu_count() or 1 if jobs is None else check_int("jobs", jobs, low=1)
    console = console or Console(width=150)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _check_config(out, spec)
    runs_path = out / "runs.jsonl"
    done = {(r["scenario"], r["team"], r["seed"]): r for r in load_runs(runs_path)}
    todo = [t for t in spec.tasks() if (t["scenario"], t["team"], t["seed"]) not in done]
    if done:
        console.print(f"resuming: {len(done)} runs found in {runs_path}, {len(todo)} to go")
    with runs_path.open("a") as sink, _progress(console, progress) as bar:
        task_id = bar.add_task("episodes", total=len(todo))
        for record in _execute(todo, spec, jobs, backend, ray_address):
            sink.write(json.dumps(record) + "\n")
            sink.flush()
            done[(record["scenario"], record["team"], record["seed"])] = record
            bar.advance(task_id)
    # In the spec's order (scenario, team, seed), whatever order the runs finished in.
    runs = [
        done[(s, t, i)] for s in spec.scenarios for t in spec.teams for i in range(spec.n_seeds)
    ]
    summary = {"rows": summarise(runs), "claims": check_claims(runs)}
    trends = fatigue.summarise_fatigue(runs)
    if trends:  # scenarios with a tiring human (see baselines.fatigue)
        summary["fatigue"] = trends
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    (out / "table.md").write_text(markdown_tables(summary["rows"]))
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
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = [pool.submit(_worker, (task, spec)) for task in todo]
            for fut in as_completed(futures):
                yield fut.result()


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
    """Read ``runs.jsonl``; a last line cut short by an interruption is ignored."""
    path = Path(path)
    if not path.exists():
        return []
    runs = []
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        try:
            runs.append(json.loads(line))
        except json.JSONDecodeError:
            continue  # a run killed while writing: it is simply run again
    return runs


def _check_config(out: Path, spec: BenchSpec) -> None:
    path = out / "config.json"
    fingerprint = spec.fingerprint()
    if path.exists():
        previous = json.loads(path.read_text())
        if previous != json.loads(json.dumps(fingerprint)):
            changed = sorted(
                k
                for k in set(previous) | set(fingerprint)
                if previous.get(k) != json.loads(json.dumps(fingerprint.get(k)))
            )
            raise fail(
                "out",
                str(out),
                "a directory holding runs of the same configuration (this one differs in "
                + ", ".join(changed)
                + "); use a new --out directory",
            )
    else:
        path.write_text(json.dumps(fingerprint, indent=2))


def markdown_tables(rows: Sequence[dict[str, Any]]) -> str:
    """One markdown table per scenario, each entry ``mean [lo, hi]``."""
    parts = []
    for scenario in dict.fromkeys(r["scenario"] for r in rows):
        sub = [r for r in rows if r["scenario"] == scenario]
        parts.append(f"### {scenario} ({sub[0]['n_seeds']} paired seeds)\n")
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


def _jsonable(value: Any) -> Any:
    return json.loads(json.dumps(value, default=repr))
