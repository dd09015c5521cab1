"""The ``learned-front`` study: PPO policies trained for the trade-off, as a front.

For each paper scenario and each workload weight ``lambda`` (:data:`LEARNED_FRONT_WEIGHTS`)
one SB3 PPO policy, shared by the ten robots, is trained on ``found - lambda * services``
(:func:`regret_search_env.training.sb3.train` with ``workload_weight=lambda``, the team's
mean reward as every robot's signal, the hyper-parameters :data:`LEARNED_FRONT_HYPER`,
:data:`LEARNED_FRONT_TIMESTEPS` robot-steps each). ``lambda`` is the objects a team should
give up to spare the human one service. In ``high_accuracy_low_cost`` the ``never`` team
finds about a fifth of the objects without asking and the ``always`` team about three
quarters with some 360 services: the average service is worth about ``0.14`` objects, those
beyond ``always`` (the regret team's 670 services for 91 %) about ``0.06``; in
``low_accuracy_high_cost`` ``always``'s 62 services find 6 points more than ``never``,
about ``0.1`` objects each. The policies are trained and evaluated with the expected-value
station (:data:`LEARNED_FRONT_STATION`), the station of those teams. Trained with these
settings the ``high_accuracy_low_cost`` policies play the ``always`` team's episodes
exactly at most weights up to ``0.14``, ask a little less (340 services, 70.2 %) at ``0.1 ..
0.16`` and never ask from ``0.17``; in ``low_accuracy_high_cost`` they ask on most readings
at ``0`` (153 services), play ``ev``'s episodes at ``0.07`` and ``always``'s at ``0.02 ..
0.085``, and are never served from ``0.1``. So the weights (:data:`LEARNED_FRONT_WEIGHTS`)
are dense in ``0.05 .. 0.17``, where the policies change, and reach ``0.5``.

Every policy is evaluated as the team ``learned:PATH`` on the evaluation seeds, with the
analytic teams (``regret``, ``ev``, ``never``, ``always``, ``random``) and the
expected-value front of the ``front`` study (``ev`` deciding with ``F c_w``,
:func:`~regret_search_env.experiments.studies.front.curve_teams`), all on the same worlds
(paired by seed). Per scenario the policies run in one bench (named by a digest of the
policies, :func:`learned_bench`: a bench cannot take other teams later), the analytic teams
and EV's front in another, the regret presets other than the default in a third.

**The learned front** (:func:`learned_front`) is the upper concave envelope of the policies'
points (mean services, mean found %), in the order of the services: a policy below the
segment joining two others is left out, since a team that plays one of those two policies
per episode, at random in the right proportion, finds more for the same mean workload. It
is also what a linearly scalarised reward can reach: the policy that maximises ``found -
lambda * services`` for some ``lambda`` is a vertex of that envelope, so a policy under it
is one that the training of its ``lambda`` did not find. (The policies' order in
``lambda`` is not always their order in services, and a line through them in that order
would zigzag.)

**Comparisons** (:func:`front_comparisons`), all by
:func:`~regret_search_env.experiments.studies.front.compare_with_curve` (linear
interpolation between neighbouring points at the point's mean services, the difference in
found % paired per seed, 95% interval):

* each baseline (``never``, ``always``, ``random``), each regret preset and each point of
  EV's front against the learned front: ``dominated`` means the learned front finds more
  at that workload. At 0 services the front is a policy that is never served, which is
  the ``never`` team's episodes exactly unless the station turns away requests it makes
  (each costs the robot a step); so ``never`` is at best ``on the curve`` (a difference of
  exactly 0), and the same holds for any analytic team that a policy learned exactly;
* each learned policy against EV's front;
* each policy's mission cost against the best analytic team's (the highest mean mission
  cost among ``regret``, ``ev``, ``never``, ``always``, ``random``), paired per seed.

**Resuming.** A policy is trained into a temporary directory beside its final place and
renamed when complete, so an interrupted training leaves no half policy; a policy whose
``metadata.json`` records the same training options (:func:`training_options`) is reused,
one with other options is retrained. The benches resume as every bench does (a policy
retrained changes its digest, so its old episodes are not mixed in).

Output (``regret-search study learned-front --out DIR``)::

    DIR/policies/<scenario>/lambda=<L>/   each policy (policy.npz, metadata.json,
                                          training.json: wall and CPU seconds)
    DIR/bench/<scenario>/learned-<digest>/ the policies (resumable; another set of weights or
                                          a retrained policy: another digest, a new bench)
    DIR/bench/<scenario>/analytic/        the analytic teams and EV's front (resumable)
    DIR/bench/<scenario>/regret-<preset>/ the regret team with another preset
    DIR/summary.json, DIR/table.md, DIR/learned_front.png
"""

from __future__ import annotations

import json
import os
import shutil
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from rich.console import Console

from regret_search_env._validation import check_choice, check_int, check_real, fail
from regret_search_env.experiments.options import RunOptions
from regret_search_env.experiments.seeds import EVALUATION_SEEDS
from regret_search_env.experiments.studies.learned_front_table import learned_front_table

__all__ = [
    "ANALYTIC_TEAMS",
    "LEARNED_FRONT_HYPER",
    "LEARNED_FRONT_SCENARIOS",
    "LEARNED_FRONT_STATION",
    "LEARNED_FRONT_TIMESTEPS",
    "LEARNED_FRONT_WEIGHTS",
    "QUICK_TIMESTEPS",
    "QUICK_WEIGHTS",
    "best_analytic",
    "front_comparisons",
    "learned_bench",
    "learned_front",
    "learned_front_table",
    "policy_dir",
    "run_learned_front",
    "train_policies",
    "training_options",
]

#: The workload weights ``lambda`` of the front (see the module docstring for the range).
LEARNED_FRONT_WEIGHTS: tuple[float, ...] = (
    0.0, 0.02, 0.05, 0.07, 0.085, 0.1, 0.12, 0.14, 0.15, 0.16, 0.17, 0.5,
)  # fmt: skip
#: The weights of ``--quick``.
QUICK_WEIGHTS: tuple[float, ...] = (0.0, 0.5)
#: Robot-steps of experience per policy by default (rounded up to whole PPO rollouts of
#: 1,024 steps x 4 copies x 10 robots = 40,960 robot-steps: 1,024,000).
LEARNED_FRONT_TIMESTEPS = 1_000_000
#: PPO's hyper-parameters over the trainer's defaults (``PPO_DEFAULTS`` of
#: ``regret_search_env.training.sb3``): advantages from the returns collected to the end of
#: each rollout of 1,024 steps (``gae_lambda = 1``: no bootstrapping inside it), discounted by
#: ``gamma = 0.999``; the settings with which PPO trained on the mission cost learned the best
#: analytic team of each paper scenario (docs/guide/learned.md, "Shipped policies").
LEARNED_FRONT_HYPER: dict[str, Any] = {"gamma": 0.999, "gae_lambda": 1.0, "n_steps": 1024}
#: The station the policies are trained and evaluated with: the expected-value station of the
#: ``never``, ``always`` and ``random`` teams, so that a policy and those teams differ only in
#: the robots' decisions (as for the shipped policies).
LEARNED_FRONT_STATION = "ev"
#: Robot-steps per policy of ``--quick``.
QUICK_TIMESTEPS = 5_000
#: The paper scenarios.
LEARNED_FRONT_SCENARIOS = ("high_accuracy_low_cost", "low_accuracy_high_cost")
#: The analytic teams every policy is compared with (the best by mission cost is the goal).
ANALYTIC_TEAMS = ("regret", "ev", "never", "always", "random")
#: The regret presets drawn as points (the first, the default preset, is the ``regret`` team
#: of the main bench).
PRESETS = ("calibrated", "yg")
X_METRIC, Y_METRIC, COST = "human_services", "objects_found_pct", "mission_cost"


def policy_dir(out: str | Path, scenario: str, weight: float) -> Path:
    """Where the policy of ``scenario`` and ``lambda = weight`` lives in the study ``out``."""
    return Path(out) / "policies" / scenario / f"lambda={weight:g}"


def training_options(
    scenario: str,
    weight: float,
    timesteps: int,
    seed: int,
    n_envs: int,
    hyper: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The options a policy is trained with, as its ``metadata.json`` records them.

    ``hyper`` (default :data:`LEARNED_FRONT_HYPER`) are the PPO hyper-parameters set over the
    trainer's defaults. A policy whose metadata holds the same values (each of ``hyper``
    read from its recorded ``hyperparameters``) is reused (:func:`train_policies`).
    """
    hyper = LEARNED_FRONT_HYPER if hyper is None else hyper
    return {
        "algo": "ppo",
        "scenario": scenario,
        "station": LEARNED_FRONT_STATION,
        "workload_weight": float(weight),
        "credit": "team",
        "timesteps_requested": int(timesteps),
        "seed": int(seed),
        "n_envs": int(n_envs),
        "hyper": dict(sorted(hyper.items())),
    }


def learned_bench(learned: Sequence[tuple[float, str]]) -> str:
    """The name of the bench of the policies ``learned`` (``(lambda, "learned:PATH")``).

    ``learned-`` and 12 hex digits of a digest of the weights and the policies' files: a
    bench cannot take other teams or policies later, so another set of weights, or a policy
    retrained, gets a bench of its own (the analytic teams' benches are kept).
    """
    import hashlib

    from regret_search_env.agents.learned import policy_digest

    digest = hashlib.sha256()
    for w, team in learned:
        path = team.removeprefix("learned:")
        digest.update(f"{w!r}:{policy_digest(path)}\n".encode())
    return f"learned-{digest.hexdigest()[:12]}"


def _recorded_options(path: Path, hyper_keys: Sequence[str]) -> dict[str, Any] | None:
    """The training options recorded in ``path/metadata.json`` (``None``: no policy).

    ``hyper_keys``: the hyper-parameters to read back from its ``hyperparameters``.
    """
    try:
        meta = json.loads((path / "metadata.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    weight = meta.get("workload_weight")
    recorded = meta.get("hyperparameters") or {}
    return {
        "algo": meta.get("algo"),
        "scenario": meta.get("scenario"),
        "station": meta.get("station"),
        "workload_weight": None if weight is None else float(weight),
        "credit": meta.get("credit"),
        "timesteps_requested": meta.get("timesteps_requested"),
        "seed": meta.get("seed"),
        "n_envs": recorded.get("n_envs"),
        "hyper": {k: recorded.get(k) for k in sorted(hyper_keys)},
    }


def _train_one(job: tuple[Callable[..., Any], str, dict[str, Any]]) -> dict[str, Any]:
    """Train one policy (``job``: trainer, path, options) elsewhere, then move it to ``path``.

    The policy is trained into a temporary directory beside ``path`` and renamed when
    complete. Runs in a worker process (or in this one for ``jobs = 1``): one torch thread, the
    environments stepped in this process, so the CPU seconds measured here are the policy's.
    Returns its ``training.json``.
    """
    train, target, options = job[0], Path(job[1]), job[2]

    partial = target.with_name(f".{target.name}.partial")
    if partial.exists():
        shutil.rmtree(partial)
    wall, cpu = time.perf_counter(), time.process_time()
    model = train(
        "ppo",
        options["scenario"],
        options["station"],
        timesteps=options["timesteps_requested"],
        seed=options["seed"],
        out=partial,
        n_envs=options["n_envs"],
        credit=options["credit"],
        workload_weight=options["workload_weight"],
        hyper=dict(options["hyper"]),
        checkpoint_freq=0,
        progress_bar=False,
        torch_threads=1,
        command="regret-search study learned-front",
    )
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    steps = int(model.num_timesteps)
    record = {
        "robot_steps": steps,
        "wall_seconds": wall,
        "cpu_seconds": cpu,
        "robot_steps_per_second": steps / wall if wall > 0 else 0.0,
    }
    (partial / "training.json").write_text(json.dumps(record, indent=2), encoding="utf-8")
    if target.exists():
        shutil.rmtree(target)
    os.replace(partial, target)
    return record


def train_policies(
    trainer: Callable[..., Any],
    out: str | Path,
    scenarios: Sequence[str],
    weights: Sequence[float],
    timesteps: int,
    seed: int = 0,
    n_envs: int = 4,
    jobs: int = 1,
    console: Console | None = None,
    hyper: Mapping[str, Any] | None = None,
) -> dict[str, dict[float, dict[str, Any]]]:
    """Train (or reuse) the policy of every scenario and weight; their training records.

    ``trainer`` is :func:`regret_search_env.training.sb3.train` (passed in: the tools do not
    import each other, and the CLI, which may, hands it over). Returns ``{scenario:
    {weight: training.json + {"path", "trained"}}}`` (``trained``: whether this call
    trained it). ``jobs > 1`` trains that many policies at a time, each in its own process
    with one torch thread. ``hyper``: PPO's hyper-parameters over the trainer's defaults
    (``None``: :data:`LEARNED_FRONT_HYPER`).
    """
    todo: list[tuple[Callable[..., Any], str, dict[str, Any]]] = []
    for s in scenarios:
        for w in weights:
            path = policy_dir(out, s, w)
            options = training_options(s, w, timesteps, seed, n_envs, hyper)
            recorded = _recorded_options(path, options["hyper"])
            if recorded == options and (path / "training.json").is_file():
                continue
            if recorded is not None and console is not None:
                console.print(f"{path}/: trained with other options, retraining")
            todo.append((trainer, str(path), options))
    if console is not None and todo:
        console.print(f"training {len(todo)} PPO policies ({jobs} at a time)")
    done: set[str] = set()
    if jobs > 1 and len(todo) > 1:
        with ProcessPoolExecutor(max_workers=min(jobs, len(todo))) as pool:
            for path, record in zip((j[1] for j in todo), pool.map(_train_one, todo), strict=True):
                done.add(path)
                _report(console, path, record)
    else:
        for job in todo:
            record = _train_one(job)
            done.add(job[1])
            _report(console, job[1], record)
    result: dict[str, dict[float, dict[str, Any]]] = {}
    for s in scenarios:
        result[s] = {}
        for w in weights:
            path = policy_dir(out, s, w)
            record = json.loads((path / "training.json").read_text(encoding="utf-8"))
            result[s][w] = {**record, "path": str(path), "trained": str(path) in done}
    return result


def _report(console: Console | None, path: str, record: Mapping[str, Any]) -> None:
    if console is not None:
        console.print(
            f"{path}/: {record['robot_steps']:,} robot-steps in {record['wall_seconds']:.1f} s "
            f"({record['robot_steps_per_second']:,.0f} robot-steps/s)"
        )


def best_analytic(runs: Sequence[dict[str, Any]], scenario: str) -> str:
    """The analytic team (:data:`ANALYTIC_TEAMS`) of the highest mean mission cost."""
    means: dict[str, float] = {}
    for t in ANALYTIC_TEAMS:
        values = [
            float(r["metrics"][COST]) for r in runs if r["scenario"] == scenario and r["team"] == t
        ]
        if values:
            means[t] = sum(values) / len(values)
    if not means:
        raise fail("runs", scenario, "runs of the analytic teams " + ", ".join(ANALYTIC_TEAMS))
    return max(means, key=lambda t: means[t])


def learned_front(
    runs: Sequence[dict[str, Any]], scenario: str, learned: Sequence[tuple[float, str]]
) -> list[tuple[float, str]]:
    """The policies on the upper concave envelope of (mean services, mean found %).

    Args:
        runs: Runs of the policies.
        scenario: The scenario.
        learned: ``(lambda, team)`` of every policy.

    Returns:
        ``(lambda, team)`` of the envelope's vertices in increasing mean services (see the
        module docstring): of policies on the same point, or at the same services, the one
        that finds more (then the smaller ``lambda``) is kept; one between two vertices on
        the segment joining them is left out. Means are taken over the seeds every policy
        ran.
    """

    def by_seed(team: str, metric: str) -> dict[int, float]:
        return {
            r["seed"]: float(r["metrics"][metric])
            for r in runs
            if r["scenario"] == scenario and r["team"] == team
        }

    xs = {t: by_seed(t, X_METRIC) for _, t in learned}
    ys = {t: by_seed(t, Y_METRIC) for _, t in learned}
    seeds = sorted(set.intersection(*(set(x) for x in xs.values()))) if xs else []
    if not seeds:
        raise fail("runs", scenario, "common seeds of the learned policies")
    points = sorted(
        (
            sum(xs[t][s] for s in seeds) / len(seeds),
            -sum(ys[t][s] for s in seeds) / len(seeds),
            w,
            t,
        )
        for w, t in learned
    )
    hull: list[tuple[float, float, float, str]] = []
    for x, neg_y, w, t in points:
        y = -neg_y
        if hull and x == hull[-1][0]:
            continue  # the same services as a vertex that finds at least as much
        while len(hull) >= 2:
            (x0, y0, _, _), (x1, y1, _, _) = hull[-2], hull[-1]
            if (x1 - x0) * (y - y0) - (y1 - y0) * (x - x0) >= 0:
                hull.pop()  # the last vertex is on or below the segment to this point
            else:
                break
        hull.append((x, y, w, t))
    return [(w, t) for _, _, w, t in hull]


def front_comparisons(
    runs: Sequence[dict[str, Any]],
    preset_runs: Mapping[str, Sequence[dict[str, Any]]],
    scenario: str,
    learned: Sequence[tuple[float, str]],
    ev_curve: Sequence[tuple[float, str]],
) -> dict[str, Any]:
    """The study's comparisons in ``scenario`` (see the module docstring).

    Args:
        runs: The main bench's runs: the learned teams, the analytic teams, EV's front.
        preset_runs: ``{preset: runs of its regret team}`` for presets in other benches.
        scenario: The scenario.
        learned: ``(lambda, team)`` of every policy, in the order of ``lambda``.
        ev_curve: ``(F, team)`` of EV's front, in the order of ``F`` (empty: none).

    Returns:
        ``{"front": (lambda, team) of the learned front (:func:`learned_front`), "points":
        {name: comparison with the learned front}, "policies": {team: comparison with EV's
        front}, "best_analytic": team, "cost_vs_best": {team: paired mission-cost
        difference policy - best}, "dominates": {baseline: bool}}``.
    """
    from regret_search_env.experiments.studies.front import BASELINES, compare_with_curve

    front = learned_front(runs, scenario, learned)
    points: dict[str, Any] = {}
    for b in BASELINES:
        points[b] = compare_with_curve(runs, runs, scenario, front, b)
    points[f"regret ({PRESETS[0]})"] = compare_with_curve(runs, runs, scenario, front, "regret")
    for p, prs in preset_runs.items():
        points[f"regret ({p})"] = compare_with_curve(runs, prs, scenario, front, "regret")
    for f, t in ev_curve:
        points[f"ev F={f:g}"] = compare_with_curve(runs, runs, scenario, front, t)
    policies = {}
    if ev_curve:
        for _, t in learned:
            policies[t] = compare_with_curve(runs, runs, scenario, ev_curve, t)
    best = best_analytic(runs, scenario)
    cost = {t: _paired_difference(runs, scenario, t, best) for _, t in learned}
    return {
        "front": front,
        "points": points,
        "policies": policies,
        "best_analytic": best,
        "cost_vs_best": cost,
        "dominates": {b: points[b]["verdict"] == "dominated" for b in BASELINES},
    }


def _paired_difference(
    runs: Sequence[dict[str, Any]], scenario: str, team: str, base: str
) -> dict[str, Any] | None:
    """Mission cost ``team - base`` paired by seed (``{"mean", "ci95", "n", "significant"}``)."""
    from regret_search_env.experiments.studies.common import paired_contrast

    return paired_contrast(runs, scenario, COST, {team: 1.0, base: -1.0})


def run_learned_front(
    trainer: Callable[..., Any],
    out: str | Path,
    n_seeds: int = 30,
    first_seed: int = EVALUATION_SEEDS.start,
    scenarios: Sequence[str] = LEARNED_FRONT_SCENARIOS,
    weights: Sequence[float] = LEARNED_FRONT_WEIGHTS,
    timesteps: int = LEARNED_FRONT_TIMESTEPS,
    train_seed: int = 0,
    n_envs: int = 4,
    ev_front: bool = True,
    options: RunOptions | None = None,
    hyper: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Train (or reuse) the policies, run (or resume) the benches; write and return the summary.

    The summary returned also has ``run`` (this call's episodes and seconds, training
    included, :class:`~.common.RunStats`).

    Args:
        trainer: The trainer, :func:`regret_search_env.training.sb3.train` (passed in:
            ``experiments`` does not import ``training``; any function with its signature
            and its ``out`` format will do).
        out: The output directory (policies and benches inside it).
        n_seeds: Paired evaluation seeds (>= 1; intervals need 2).
        first_seed: The first evaluation seed.
        scenarios: The scenarios (default: both paper scenarios).
        weights: The workload weights ``lambda``, distinct numbers in ``[0, 1e6]`` (at
            least two: a front).
        timesteps: Robot-steps of training per policy (>= 1; rounded up to whole rollouts).
        train_seed: The training seed of every policy.
        n_envs: Environment copies per training (1 to 64).
        ev_front: Whether EV's front (``ev`` deciding with ``F c_w``) runs in the benches.
        options: How the training and the benches run
            (:class:`~regret_search_env.experiments.options.RunOptions`: its ``jobs`` also
            trains that many policies at a time; ``None``: its defaults).
        hyper: PPO's hyper-parameters over the trainer's defaults, recorded with each
            policy (``None``: :data:`LEARNED_FRONT_HYPER`; ``{}``: the trainer's defaults).

    Raises:
        ValueError: Naming the argument, for an unknown scenario, a bad weight, seed, size
            or hyper-parameter mapping.
    """
    from regret_search_env.env.config import SCENARIOS
    from regret_search_env.experiments.bench import BenchSpec
    from regret_search_env.experiments.claims import summarise
    from regret_search_env.experiments.studies.common import RunStats, run_variants, write_study
    from regret_search_env.experiments.studies.front import curve_teams

    scenarios = tuple(scenarios)
    if not scenarios:
        raise fail("scenarios", scenarios, "at least one of " + ", ".join(SCENARIOS))
    for s in scenarios:
        check_choice("scenario", s, tuple(SCENARIOS))
    weights = tuple(float(check_real("weights", w, low=0.0, high=1e6)) for w in weights)
    if len(weights) < 2 or len(set(weights)) != len(weights):
        raise fail("weights", weights, "at least two distinct numbers in [0, 1e6]")
    weights = tuple(sorted(weights))
    check_int("timesteps", timesteps, low=1)
    check_int("n_envs", n_envs, low=1, high=64)
    check_int("seeds", n_seeds, low=1)
    if not _is_hyper(hyper):
        raise fail("hyper", hyper, "a mapping of PPO's keyword names to values")
    hyper = dict(LEARNED_FRONT_HYPER if hyper is None else hyper)
    options = RunOptions.of(options)
    start = time.perf_counter()
    trained = train_policies(
        trainer,
        out,
        scenarios,
        weights,
        timesteps,
        train_seed,
        n_envs,
        jobs=options.workers,
        console=options.console,
        hyper=hyper,
    )
    training_call = time.perf_counter() - start
    ev_curve = [(f, t) for f, t in curve_teams() if t != "ev"] if ev_front else []
    full_curve = curve_teams() if ev_front else []
    kw = {"n_seeds": n_seeds, "first_seed": first_seed}
    variants: dict[str, BenchSpec] = {}
    learned: dict[str, list[tuple[float, str]]] = {}
    analytic_bench = "analytic" if ev_front else "analytic-no-ev-front"
    for s in scenarios:
        learned[s] = [(w, f"learned:{trained[s][w]['path']}") for w in weights]
        variants[f"bench/{s}/{learned_bench(learned[s])}"] = BenchSpec(
            scenarios=(s,), teams=tuple(t for _, t in learned[s]), **kw
        )
        variants[f"bench/{s}/{analytic_bench}"] = BenchSpec(
            scenarios=(s,), teams=ANALYTIC_TEAMS + tuple(t for _, t in ev_curve), **kw
        )
        for p in PRESETS[1:]:
            variants[f"bench/{s}/regret-{p}"] = BenchSpec(
                scenarios=(s,), teams=("regret",), regret_preset=p, **kw
            )
    stats = RunStats()
    runs = run_variants(out, variants, options, stats=stats)
    scenario_summaries: dict[str, Any] = {}
    for s in scenarios:
        main = runs[f"bench/{s}/{learned_bench(learned[s])}"] + runs[f"bench/{s}/{analytic_bench}"]
        rows = {r["team"]: r["metrics"] for r in summarise(main)}
        preset_runs = {p: runs[f"bench/{s}/regret-{p}"] for p in PRESETS[1:]}
        preset_rows = {
            f"regret ({p})": next(iter(summarise(r)))["metrics"] for p, r in preset_runs.items()
        }
        comparisons = front_comparisons(main, preset_runs, s, learned[s], full_curve)

        def stat(m: Mapping[str, Any]) -> dict[str, Any]:
            return {
                k: {"mean": m[k]["mean"], "ci95": m[k]["ci95"]} for k in (X_METRIC, Y_METRIC, COST)
            }

        policies = []
        for w, team in learned[s]:
            record = trained[s][w]
            policies.append(
                {
                    "workload_weight": w,
                    "team": team,
                    **stat(rows[team]),
                    "training": {
                        k: record[k]
                        for k in (
                            "robot_steps",
                            "wall_seconds",
                            "cpu_seconds",
                            "robot_steps_per_second",
                        )
                    },
                    "trained_now": record["trained"],
                    "on_front": any(t == team for _, t in comparisons["front"]),
                    "vs_ev_front": comparisons["policies"].get(team),
                    "cost_vs_best": comparisons["cost_vs_best"][team],
                }
            )
        analytic = {t: stat(rows[t]) for t in ANALYTIC_TEAMS}
        analytic["regret"] = {**analytic["regret"], "preset": PRESETS[0]}
        scenario_summaries[s] = {
            "policies": policies,
            "analytic": analytic,
            "presets": {name: stat(m) for name, m in preset_rows.items()},
            "ev_front": [{"factor": f, "team": t, **stat(rows[t])} for f, t in full_curve],
            "front": [w for w, _ in comparisons["front"]],
            "points": comparisons["points"],
            "best_analytic": comparisons["best_analytic"],
            "dominates": comparisons["dominates"],
        }
    training_wall = sum(trained[s][w]["wall_seconds"] for s in scenarios for w in weights)
    summary = {
        "study": "learned-front",
        "seeds": {"first": first_seed, "count": n_seeds, **EVALUATION_SEEDS.to_dict()},
        "scenarios": list(scenarios),
        "weights": list(weights),
        "training": {
            "algo": "ppo",
            "timesteps": timesteps,
            "seed": train_seed,
            "n_envs": n_envs,
            "credit": "team",
            "station": LEARNED_FRONT_STATION,
            "hyper": hyper,
            "signal": "found - lambda * services",
            "policy_wall_seconds": training_wall,
            "call_wall_seconds": training_call,
        },
        "x": X_METRIC,
        "y": Y_METRIC,
        "results": scenario_summaries,
    }
    write_study(out, summary, learned_front_table(summary), "learned_front")
    return {**summary, "run": stats.to_dict()}


def _is_hyper(hyper: Any) -> bool:
    """Whether ``hyper`` is ``None`` or a mapping with string keys."""
    return hyper is None or (isinstance(hyper, Mapping) and all(isinstance(k, str) for k in hyper))
