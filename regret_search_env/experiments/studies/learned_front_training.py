"""Training for the ``learned-front`` study: the per-weight policies, the conditioned ones.

The study (:mod:`regret_search_env.experiments.studies.learned_front`, which re-exports every
name here) trains its policies through these functions: :func:`train_policies` (one policy
per weight), :func:`train_conditioned` (a weight-conditioned policy per scenario and
training seed, folded at the weights :func:`select_weights` chooses on selection worlds).
The trainer and the folding function are passed in (``experiments`` does not import
``training``).
"""

from __future__ import annotations

import itertools
import json
import os
import shutil
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from rich.console import Console

from regret_search_env.experiments.seeds import TRAINING_SEEDS

__all__ = [
    "LEARNED_FRONT_HYPER",
    "LEARNED_FRONT_POINTS",
    "LEARNED_FRONT_STATION",
    "LEARNED_FRONT_TRAIN_SEEDS",
    "SELECTION_EPISODES",
    "SELECTION_EVAL_EPISODES",
    "SELECTION_GAP",
    "SELECTION_MAX_WEIGHTS",
    "SELECTION_MIN_STEP",
    "SELECTION_SEED",
    "conditioned_dir",
    "conditioned_weights",
    "folded_dir",
    "policy_dir",
    "select_weights",
    "selection_runs",
    "train_conditioned",
    "train_policies",
    "training_options",
    "weight_services",
]

#: The services metric (the workload axis).
X_METRIC = "human_services"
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
#: Weights of the first grid on which a weight-conditioned policy is played: evenly spaced over
#: its range, both ends included (:func:`select_weights` then adds weights between them).
LEARNED_FRONT_POINTS = 11
#: :func:`select_weights`: a weight is added half-way between two neighbouring weights whose
#: policies' mean services differ by more than this, ...
SELECTION_GAP = 20.0
#: ... unless they are closer than this, ...
SELECTION_MIN_STEP = 1e-4
#: ... until the policy is evaluated at this many weights.
SELECTION_MAX_WEIGHTS = 40
#: Episodes per weight on which :func:`select_weights` measures the services, ...
SELECTION_EPISODES = 16
#: ... reset from these seeds on: a block of the training seeds far from the training
#: environments' own (``1,000,000 + seed + copy``), so the weights are chosen on worlds that
#: no evaluation plays (docs/model.md section 10).
SELECTION_SEED = TRAINING_SEEDS.start + 1_000_000_000
#: Selection worlds on which every folded policy is played (:func:`selection_runs`, the same
#: worlds for every policy, paired by seed, from :data:`SELECTION_SEED` on): the learned
#: front's vertices and the best policy by mission cost are chosen there, and judged on the
#: evaluation seeds, which took no part in the choice.
SELECTION_EVAL_EPISODES = 30
#: The training seeds of the weight-conditioned policies: two per scenario, since one seed's
#: policy may switch from asking on most readings to never asking within a few thousandths
#: of the weight, its policies in between playing erratically (docs/guide/learned.md).
LEARNED_FRONT_TRAIN_SEEDS: tuple[int, ...] = (0, 1)


def policy_dir(out: str | Path, scenario: str, weight: float) -> Path:
    """Where the policy of ``scenario`` and ``lambda = weight`` lives in the study ``out``."""
    return Path(out) / "policies" / scenario / f"lambda={weight:g}"


def conditioned_dir(out: str | Path, scenario: str, seed: int) -> Path:
    """Where the weight-conditioned policy of ``scenario`` and training ``seed`` lives."""
    return Path(out) / "policies" / scenario / f"conditioned-seed={seed}"


def folded_dir(out: str | Path, scenario: str, seed: int, weight: float) -> Path:
    """Where the policy folded at ``weight`` from :func:`conditioned_dir` lives."""
    return Path(out) / "policies" / scenario / f"seed={seed}" / f"lambda={weight:g}"


def conditioned_weights(weight_range: tuple[float, float], points: int) -> tuple[float, ...]:
    """``points`` weights evenly spaced over ``weight_range``, ends included, rounded to 1e-6."""
    lo, hi = weight_range
    if points == 1:
        return (float(lo),)
    return tuple(round(lo + (hi - lo) * i / (points - 1), 6) for i in range(points))


def training_options(
    scenario: str,
    weight: float,
    timesteps: int,
    seed: int,
    n_envs: int,
    hyper: Mapping[str, Any] | None = None,
    weight_range: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """The options a policy is trained with, as its ``metadata.json`` records them.

    ``hyper`` (default :data:`LEARNED_FRONT_HYPER`) are the PPO hyper-parameters set over the
    trainer's defaults. A policy whose metadata holds the same values (each of ``hyper``
    read from its recorded ``hyperparameters``) is reused (:func:`train_policies`).
    ``weight_range``: the weight-conditioned policy trained over that range (``weight`` is
    then ignored and recorded as ``None``).
    """
    hyper = LEARNED_FRONT_HYPER if hyper is None else hyper
    options: dict[str, Any] = {
        "algo": "ppo",
        "scenario": scenario,
        "station": LEARNED_FRONT_STATION,
        "workload_weight": None if weight_range is not None else float(weight),
        "credit": "team",
        "timesteps_requested": int(timesteps),
        "seed": int(seed),
        "n_envs": int(n_envs),
        "hyper": dict(sorted(hyper.items())),
    }
    if weight_range is not None:
        options["weight_range"] = [float(weight_range[0]), float(weight_range[1])]
    return options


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
    conditioned = meta.get("conditioned")
    options = {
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
    if isinstance(conditioned, dict) and "folded_at" not in conditioned:
        options["weight_range"] = conditioned.get("range")
    return options


def _needs_training(path: Path, options: dict[str, Any], console: Console | None) -> bool:
    """Whether ``path`` lacks a finished policy trained with ``options`` (said when it differs)."""
    recorded = _recorded_options(path, options["hyper"])
    if recorded == options and (path / "training.json").is_file():
        return False
    if recorded is not None and console is not None:
        console.print(f"{path}/: trained with other options, retraining")
    return True


def _run_training(
    todo: list[tuple[Callable[..., Any], str, dict[str, Any]]],
    jobs: int,
    console: Console | None,
    what: str,
) -> set[str]:
    """Train the policies of ``todo`` (``jobs`` at a time), reporting each; their paths."""
    if console is not None and todo:
        console.print(f"training {len(todo)} {what} ({jobs} at a time)")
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
    return done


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
        **({"weight_range": tuple(options["weight_range"])} if "weight_range" in options else {}),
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
            if _needs_training(path, options, console):
                todo.append((trainer, str(path), options))
    done = _run_training(todo, jobs, console, "PPO policies")
    result: dict[str, dict[float, dict[str, Any]]] = {}
    for s in scenarios:
        result[s] = {}
        for w in weights:
            path = policy_dir(out, s, w)
            record = json.loads((path / "training.json").read_text(encoding="utf-8"))
            result[s][w] = {**record, "path": str(path), "trained": str(path) in done}
    return result


def train_conditioned(
    trainer: Callable[..., Any],
    fold: Callable[..., Any],
    out: str | Path,
    ranges: Mapping[str, tuple[float, float]],
    weights: Mapping[str, Sequence[float]] | None,
    timesteps: int,
    seeds: Sequence[int] = LEARNED_FRONT_TRAIN_SEEDS,
    n_envs: int = 4,
    jobs: int = 1,
    console: Console | None = None,
    hyper: Mapping[str, Any] | None = None,
    points: int = LEARNED_FRONT_POINTS,
    max_weights: int = SELECTION_MAX_WEIGHTS,
) -> dict[str, list[dict[str, Any]]]:
    """Train (or reuse) the weight-conditioned policies; fold each at its weights.

    ``trainer`` is :func:`regret_search_env.training.sb3.train` (called with
    ``weight_range``), ``fold`` :func:`regret_search_env.training.conditioned.fold_weight`
    (both passed in, as for :func:`train_policies`). For each scenario ``s`` and training
    seed one conditioned policy is trained over ``ranges[s]`` into :func:`conditioned_dir`
    (in a temporary directory, renamed when complete; reused when its metadata records the
    same options), then folded at each of ``weights[s]`` (``None``: the weights
    :func:`select_weights` chooses, from ``points`` evenly spaced ones, at most
    ``max_weights``) into :func:`folded_dir` (a folded policy is reused when it was folded at
    that weight from these very files).

    Returns:
        ``{scenario: [record, ...]}`` in the order of the seeds, then of the weights: the
        training's ``training.json`` (shared by the seed's weights) with ``train_seed``,
        ``workload_weight``, ``path``, ``trained`` (whether this call trained it) and
        ``selection_services`` (the services :func:`select_weights` measured; ``None`` for
        given weights).
    """
    from regret_search_env.agents.learned import policy_digest

    todo: list[tuple[Callable[..., Any], str, dict[str, Any]]] = []
    for s, weight_range in ranges.items():
        for seed in seeds:
            path = conditioned_dir(out, s, seed)
            options = training_options(s, 0.0, timesteps, seed, n_envs, hyper, weight_range)
            if _needs_training(path, options, console):
                todo.append((trainer, str(path), options))
    done = _run_training(todo, jobs, console, "weight-conditioned PPO policies")
    result: dict[str, list[dict[str, Any]]] = {}
    for s in ranges:
        result[s] = []
        for seed in seeds:
            source = conditioned_dir(out, s, seed)
            record = json.loads((source / "training.json").read_text(encoding="utf-8"))
            digest = policy_digest(source)
            selected: dict[float, float] = {}
            if weights is None:
                chosen, selected = select_weights(
                    source, s, ranges[s], points=points, max_weights=max_weights
                )
            else:
                chosen = tuple(weights[s])
            for w in chosen:
                path = folded_dir(out, s, seed, w)
                if not _folded_from(path, digest, w):
                    partial = path.with_name(f".{path.name}.partial")
                    if partial.exists():
                        shutil.rmtree(partial)
                    fold(source, w, partial)
                    text = json.dumps({**record, "conditioned": str(source)}, indent=2)
                    (partial / "training.json").write_text(text, encoding="utf-8")
                    if path.exists():
                        shutil.rmtree(path)
                    os.replace(partial, path)
                result[s].append(
                    {
                        **record,
                        "train_seed": seed,
                        "workload_weight": w,
                        "conditioned": str(source),
                        "path": str(path),
                        "trained": str(source) in done,
                        "selection_services": selected.get(w),
                    }
                )
    return result


def weight_services(
    source: str | Path,
    scenario: str,
    weights: Sequence[float],
    episodes: int = SELECTION_EPISODES,
    seed: int = SELECTION_SEED,
) -> dict[float, float]:
    """Mean human services of the conditioned policy at ``source`` at each of ``weights``.

    Each weight's policy (the network with the weight entry fixed, acting greedily as
    ``learned:PATH`` does) plays ``episodes`` episodes of the batched simulator, reset from
    ``seed, seed + 1, ...`` (by default selection worlds among the training seeds), with the
    policy's station.
    """
    import numpy as np

    from regret_search_env.agents.learned import read_metadata, read_policy
    from regret_search_env.env.observation import INDEX
    from regret_search_env.regret_search_v0 import parallel_env
    from regret_search_env.vector import VectorSearch

    meta = read_metadata(source)
    spec = meta["conditioned"]
    lo, hi = (float(x) for x in spec["range"])
    net = read_policy(source, meta)
    env = parallel_env(scenario, station=meta.get("station", LEARNED_FRONT_STATION))
    batch = VectorSearch(env, episodes, autoreset=False)
    pending = INDEX["pending"]
    result: dict[float, float] = {}
    for w in weights:
        obs, _ = batch.reset(seed=seed)
        entry = np.full((*obs.shape[:2], 1), (float(w) - lo) / (hi - lo), dtype=np.float32)
        services: dict[int, float] = {}
        while len(services) < episodes:
            x = np.concatenate([obs, entry], axis=2).reshape(-1, net.n_inputs)
            actions = np.argmax(net(x), axis=1).reshape(obs.shape[:2])
            actions = np.where(obs[..., pending] > 0.5, actions, 0)
            obs, _, _, _, infos = batch.step(actions)
            for b, m in infos.get("final_metrics", {}).items():
                services[b] = float(m[X_METRIC])
        result[float(w)] = sum(services.values()) / episodes
    return result


def selection_runs(
    out: str | Path,
    scenario: str,
    policies: Sequence[tuple[str, str | Path]],
    episodes: int = SELECTION_EVAL_EPISODES,
    seed: int = SELECTION_SEED,
) -> list[dict[str, Any]]:
    """Every policy's episodes on the selection worlds, played (or read back) once each.

    Each policy of ``policies`` (``(team, policy directory)``: an ordinary policy, such as one
    folded from a conditioned policy) plays ``episodes`` episodes of the batched simulator,
    reset from ``seed, seed + 1, ...`` (selection worlds among the training seeds, the same
    for every policy: paired by seed), acting as ``learned:PATH`` does (the most likely
    action; robots without a pending detection ask nothing), with the policy's station.

    The episodes are recorded in ``out/selection/<scenario>/runs.jsonl``, one line per
    episode with the policy's digest (:func:`regret_search_env.agents.learned.policy_digest`)
    and appended per policy, so a rerun plays only the policies not yet complete there (a
    retrained policy has another digest; a cut-off last line is ignored).

    Returns:
        Records shaped like a bench's (``scenario``, ``team``, ``seed``, ``metrics``: mean
        services, found % and mission cost), ``episodes`` per policy, in the order given.
    """
    import numpy as np

    from regret_search_env.agents.learned import policy_digest, read_metadata, read_policy
    from regret_search_env.env.observation import INDEX
    from regret_search_env.regret_search_v0 import parallel_env
    from regret_search_env.vector import VectorSearch

    wanted = set(range(seed, seed + episodes))
    log = Path(out) / "selection" / scenario / "runs.jsonl"
    recorded: dict[str, dict[int, dict[str, float]]] = {}
    if log.is_file():
        for line in log.read_text(encoding="utf-8").splitlines():
            try:
                row = json.loads(line)
                recorded.setdefault(row["digest"], {})[int(row["seed"])] = row["metrics"]
            except (ValueError, KeyError, TypeError):
                continue  # a line cut off by an interruption
    metrics = (X_METRIC, "objects_found_pct", "mission_cost")
    pending = INDEX["pending"]
    result: list[dict[str, Any]] = []
    for team, path in policies:
        digest = policy_digest(path)
        have = recorded.get(digest, {})
        if not wanted <= set(have):
            meta = read_metadata(path)
            net = read_policy(path, meta)
            env = parallel_env(scenario, station=meta.get("station", LEARNED_FRONT_STATION))
            batch = VectorSearch(env, episodes, autoreset=False)
            obs, _ = batch.reset(seed=seed)
            have = {}
            while len(have) < episodes:
                x = obs.reshape(-1, net.n_inputs)
                actions = np.argmax(net(x), axis=1).reshape(obs.shape[:2])
                actions = np.where(obs[..., pending] > 0.5, actions, 0)
                obs, _, _, _, infos = batch.step(actions)
                for b, m in infos.get("final_metrics", {}).items():
                    have[seed + int(b)] = {k: float(m[k]) for k in metrics}
            log.parent.mkdir(parents=True, exist_ok=True)
            with log.open("a", encoding="utf-8") as f:
                for s in sorted(have):
                    row = {"digest": digest, "seed": s, "metrics": have[s]}
                    f.write(json.dumps(row) + "\n")
                f.flush()
                os.fsync(f.fileno())
            recorded[digest] = have
        result.extend(
            {"scenario": scenario, "team": team, "seed": s, "metrics": have[s]}
            for s in sorted(wanted)
        )
    return result


def select_weights(
    source: str | Path,
    scenario: str,
    weight_range: tuple[float, float],
    points: int = LEARNED_FRONT_POINTS,
    gap: float = SELECTION_GAP,
    max_weights: int = SELECTION_MAX_WEIGHTS,
    episodes: int = SELECTION_EPISODES,
) -> tuple[tuple[float, ...], dict[float, float]]:
    """The weights at which the study evaluates a conditioned policy, and their services.

    A weight-conditioned policy's workload moves with the weight, steeply in places (between
    two weights a few thousandths apart it may go from asking on every "present" reading to
    never asking). So the weights are chosen to spread its policies along the workload axis:
    from ``points`` weights evenly spaced over ``weight_range``, a weight is added half-way
    between the two neighbouring weights whose mean services (:func:`weight_services`, on
    the selection worlds, not the evaluation seeds) differ the most, while that difference
    exceeds ``gap``, they are at least :data:`SELECTION_MIN_STEP` apart and there are fewer
    than ``max_weights``. The objects found play no part in the choice.

    Returns:
        The weights in increasing order (rounded to 1e-6) and ``{weight: mean services}``.
    """
    weights = list(conditioned_weights(weight_range, points))
    services = weight_services(source, scenario, weights, episodes)
    while len(weights) < max_weights:
        pairs = [
            (abs(services[b] - services[a]), a, b)
            for a, b in itertools.pairwise(weights)
            if b - a >= 2 * SELECTION_MIN_STEP
        ]
        widest = max(pairs, default=None)
        if widest is None or widest[0] <= gap:
            break
        middle = round((widest[1] + widest[2]) / 2, 6)
        if middle in services:
            break
        services.update(weight_services(source, scenario, [middle], episodes))
        weights = sorted([*weights, middle])
    return tuple(weights), services


def _folded_from(path: Path, digest: str, weight: float) -> bool:
    """Whether ``path`` holds the policy folded at ``weight`` from the policy of ``digest``."""
    try:
        meta = json.loads((path / "metadata.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    spec = meta.get("conditioned")
    return (
        isinstance(spec, dict)
        and spec.get("source_digest") == digest
        and spec.get("folded_at") == weight
        and (path / "training.json").is_file()
    )


def _report(console: Console | None, path: str, record: Mapping[str, Any]) -> None:
    if console is not None:
        console.print(
            f"{path}/: {record['robot_steps']:,} robot-steps in {record['wall_seconds']:.1f} s "
            f"({record['robot_steps_per_second']:,.0f} robot-steps/s)"
        )
