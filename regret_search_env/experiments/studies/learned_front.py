"""The ``learned-front`` study: PPO policies trained for the trade-off, as a front.

Two recipes train SB3 PPO policies, shared by the ten robots, on ``found - lambda *
services`` (the team's mean reward as every robot's signal, the hyper-parameters
:data:`LEARNED_FRONT_HYPER`, the expected-value station :data:`LEARNED_FRONT_STATION`, the
station of ``never``, ``always`` and ``random``). ``lambda`` is the objects a team should
give up to spare the human one service.

* ``"conditioned"`` (the default, :func:`train_conditioned`): per paper scenario and
  training seed (:data:`LEARNED_FRONT_TRAIN_SEEDS`) one policy that sees the weight, an
  observation entry (:data:`regret_search_env.training.slots.WEIGHT_FIELD`), trained with
  ``lambda`` drawn per episode over the scenario's range (:data:`LEARNED_FRONT_RANGES`:
  from 0 to twice the weight beyond which the optimum over EV's front is ``never``, so the
  range holds every weight at which that optimum moves and as wide a band where the policy
  should learn not to ask), :data:`LEARNED_FRONT_CONDITIONED_TIMESTEPS` robot-steps each.
  It is evaluated at weights chosen along the workload axis on selection worlds
  (:func:`select_weights`: 11 evenly spaced, then more where the services jump, at most
  :data:`SELECTION_MAX_WEIGHTS`), each the network with the weight folded into its first
  layer (:func:`regret_search_env.training.conditioned.fold_weight`), an ordinary policy;
* ``"per-weight"`` (:func:`train_policies`): one policy per weight of
  :data:`LEARNED_FRONT_WEIGHTS`, :data:`LEARNED_FRONT_TIMESTEPS` robot-steps each, trained
  with ``workload_weight=lambda``. Its policies are all-or-nothing: the stochastic policy
  asks on "present" readings with a probability that falls with ``lambda`` but hardly
  depends on the reading, and the greedy policy evaluated asks on all of them (340
  services in ``high_accuracy_low_cost``) or on none, the switch between ``0.16`` and
  ``0.17`` (docs/guide/learned.md, "The learned front").

Every policy is evaluated as the team ``learned:PATH`` on the evaluation seeds, with the
analytic teams (``regret``, ``ev``, ``never``, ``always``, ``random``) and the
expected-value front of the ``front`` study (``ev`` deciding with ``F c_w``,
:func:`~regret_search_env.experiments.studies.front.curve_teams`), all on the same worlds
(paired by seed). Per scenario the policies run in one bench (named by a digest of the
policies, :func:`learned_bench`: a bench cannot take other teams later), the analytic teams
and EV's front in another, the regret presets other than the default in a third.

**Selection worlds, then evaluation seeds.** Every policy also plays
:data:`SELECTION_EVAL_EPISODES` episodes on selection worlds (:func:`selection_runs`:
training seeds from :data:`SELECTION_SEED` on, the same for every policy, paired), and the
choices are made there: the front's vertices and the best policy by mission cost. The
verdicts are measured on the evaluation seeds, which took no part in those choices. Taking
the best of many noisy policies on the seeds that then judge them inflates the verdicts
(the winner's curse); the envelope of the evaluation points is kept in the summary as
``in_sample``, a secondary result.

**The learned front** (:func:`learned_front`) is the upper concave envelope of the policies'
points on the selection worlds (mean services, mean found %), in the order of the
services: a policy below the segment joining two others is left out, since a team that
plays one of those two policies per episode, at random in the right proportion, finds more
for the same mean workload (the front is then drawn and judged at its vertices' evaluation
points, interpolated between them). It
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
  cost among ``regret``, ``ev``, ``never``, ``always``, ``random``), paired per seed; the
  policy reported as the learned teams' best (``best_cost``) is the one of the highest mean
  mission cost on the selection worlds.

**Resuming.** A policy is trained into a temporary directory beside its final place and
renamed when complete, so an interrupted training leaves no half policy; a policy whose
``metadata.json`` records the same training options (:func:`training_options`) is reused,
one with other options is retrained. The benches resume as every bench does (a policy
retrained changes its digest, so its old episodes are not mixed in).

With several training seeds the summary also gives each seed's own front against the
baselines (``by_train_seed``).

Output (``regret-search study learned-front --out DIR``)::

    DIR/policies/<scenario>/conditioned-seed=<K>/ a weight-conditioned policy (17 inputs)
    DIR/policies/<scenario>/seed=<K>/lambda=<L>/  it folded at lambda = L
    DIR/policies/<scenario>/lambda=<L>/   each policy of --recipe per-weight (policy.npz,
                                          metadata.json, training.json: wall and CPU seconds)
    DIR/bench/<scenario>/learned-<digest>/ the policies (resumable; another set of weights or
                                          a retrained policy: another digest, a new bench)
    DIR/bench/<scenario>/analytic/        the analytic teams and EV's front (resumable)
    DIR/bench/<scenario>/regret-<preset>/ the regret team with another preset
    DIR/selection/<scenario>/runs.jsonl   every policy's episodes on the selection worlds
                                          (keyed by the policy's digest; resumable)
    DIR/summary.json, DIR/table.md, DIR/learned_front.png
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from regret_search_env._validation import check_choice, check_int, check_real, fail
from regret_search_env.experiments.options import RunOptions
from regret_search_env.experiments.seeds import EVALUATION_SEEDS
from regret_search_env.experiments.studies.learned_front_compare import (
    ANALYTIC_TEAMS,
    PRESETS,
    best_analytic,
    front_comparisons,
    learned_front,
)
from regret_search_env.experiments.studies.learned_front_table import learned_front_table
from regret_search_env.experiments.studies.learned_front_training import (
    LEARNED_FRONT_HYPER,
    LEARNED_FRONT_POINTS,
    LEARNED_FRONT_STATION,
    LEARNED_FRONT_TRAIN_SEEDS,
    SELECTION_EVAL_EPISODES,
    SELECTION_MAX_WEIGHTS,
    SELECTION_SEED,
    conditioned_dir,
    conditioned_weights,
    folded_dir,
    policy_dir,
    select_weights,
    selection_runs,
    train_conditioned,
    train_policies,
    training_options,
    weight_services,
)

__all__ = [
    "ANALYTIC_TEAMS",
    "LEARNED_FRONT_CONDITIONED_TIMESTEPS",
    "LEARNED_FRONT_HYPER",
    "LEARNED_FRONT_POINTS",
    "LEARNED_FRONT_RANGES",
    "LEARNED_FRONT_SCENARIOS",
    "LEARNED_FRONT_STATION",
    "LEARNED_FRONT_TIMESTEPS",
    "LEARNED_FRONT_TRAIN_SEEDS",
    "LEARNED_FRONT_WEIGHTS",
    "QUICK_POINTS",
    "QUICK_SELECTION_EPISODES",
    "QUICK_TIMESTEPS",
    "QUICK_WEIGHTS",
    "RECIPES",
    "SELECTION_EVAL_EPISODES",
    "SELECTION_MAX_WEIGHTS",
    "SELECTION_SEED",
    "best_analytic",
    "conditioned_dir",
    "conditioned_weights",
    "folded_dir",
    "front_comparisons",
    "learned_bench",
    "learned_front",
    "learned_front_table",
    "policy_dir",
    "run_learned_front",
    "select_weights",
    "selection_runs",
    "train_conditioned",
    "train_policies",
    "training_options",
    "weight_services",
]

#: The workload weights ``lambda`` of the front (see the module docstring for the range).
LEARNED_FRONT_WEIGHTS: tuple[float, ...] = (
    0.0, 0.02, 0.05, 0.07, 0.085, 0.1, 0.12, 0.14, 0.15, 0.16, 0.17, 0.5,
)  # fmt: skip
#: The weights of ``--quick``.
QUICK_WEIGHTS: tuple[float, ...] = (0.0, 0.5)
#: The range of workload weights of the weight-conditioned policy of each paper scenario
#: (the default recipe): from 0 to twice (rounded down to a hundredth) the weight beyond which
#: the optimum of ``found - lambda * services`` over EV's front (the ``ev_cw<F>`` teams and
#: ``ev``, 30 evaluation seeds) is the ``never`` team: 0.1905 in ``high_accuracy_low_cost``
#: and 0.1012 in ``low_accuracy_high_cost`` (the steepest slope from ``never`` to a point of
#: that front). Below that weight the optimum moves along the front; above it, in a band as
#: wide, the policy should learn not to ask (with 1.3 times that weight, 0.13, the
#: ``low_accuracy_high_cost`` policy of either training seed asked the same at every weight).
LEARNED_FRONT_RANGES: dict[str, tuple[float, float]] = {
    "high_accuracy_low_cost": (0.0, 0.38),
    "low_accuracy_high_cost": (0.0, 0.2),
}
#: Weights of ``--quick`` (no more are added).
QUICK_POINTS = 3
#: Selection worlds of ``--quick`` (:func:`selection_runs`).
QUICK_SELECTION_EPISODES = 4
#: Robot-steps of the weight-conditioned policy of each scenario (rounded up to whole
#: rollouts: 2,007,040).
LEARNED_FRONT_CONDITIONED_TIMESTEPS = 2_000_000
#: The study's recipes: one weight-conditioned policy per scenario (the default), or one
#: policy per weight.
RECIPES = ("conditioned", "per-weight")
#: Robot-steps of experience per policy by default (rounded up to whole PPO rollouts of
#: 1,024 steps x 4 copies x 10 robots = 40,960 robot-steps: 1,024,000).
LEARNED_FRONT_TIMESTEPS = 1_000_000
#: Robot-steps per policy of ``--quick``.
QUICK_TIMESTEPS = 5_000
#: The paper scenarios.
LEARNED_FRONT_SCENARIOS = ("high_accuracy_low_cost", "low_accuracy_high_cost")
X_METRIC, Y_METRIC, COST = "human_services", "objects_found_pct", "mission_cost"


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


def run_learned_front(
    trainer: Callable[..., Any],
    out: str | Path,
    n_seeds: int = 30,
    first_seed: int = EVALUATION_SEEDS.start,
    scenarios: Sequence[str] = LEARNED_FRONT_SCENARIOS,
    weights: Sequence[float] | None = None,
    timesteps: int | None = None,
    train_seed: int = 0,
    n_envs: int = 4,
    ev_front: bool = True,
    options: RunOptions | None = None,
    hyper: Mapping[str, Any] | None = None,
    recipe: str = "conditioned",
    fold: Callable[..., Any] | None = None,
    ranges: Mapping[str, tuple[float, float]] | None = None,
    points: int = LEARNED_FRONT_POINTS,
    max_weights: int = SELECTION_MAX_WEIGHTS,
    train_seeds: Sequence[int] = LEARNED_FRONT_TRAIN_SEEDS,
    selection_episodes: int = SELECTION_EVAL_EPISODES,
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
            least two: a front): those trained (``"per-weight"``; ``None``:
            :data:`LEARNED_FRONT_WEIGHTS`) or those the conditioned policy is evaluated at,
            inside every scenario's range (``None``: ``points`` weights over each range,
            :func:`conditioned_weights`).
        timesteps: Robot-steps of training per policy (>= 1; rounded up to whole rollouts;
            ``None``: :data:`LEARNED_FRONT_TIMESTEPS` per weight, or
            :data:`LEARNED_FRONT_CONDITIONED_TIMESTEPS` per conditioned policy).
        train_seed: The training seed of every policy.
        n_envs: Environment copies per training (1 to 64).
        ev_front: Whether EV's front (``ev`` deciding with ``F c_w``) runs in the benches.
        options: How the training and the benches run
            (:class:`~regret_search_env.experiments.options.RunOptions`: its ``jobs`` also
            trains that many policies at a time; ``None``: its defaults).
        hyper: PPO's hyper-parameters over the trainer's defaults, recorded with each
            policy (``None``: :data:`LEARNED_FRONT_HYPER`; ``{}``: the trainer's defaults).
        recipe: ``"conditioned"`` (one weight-conditioned policy per scenario, trained over
            its range, :func:`train_conditioned`) or ``"per-weight"`` (one policy per weight,
            :func:`train_policies`).
        fold: :func:`regret_search_env.training.conditioned.fold_weight` (``"conditioned"``
            only; passed in like ``trainer``).
        ranges: ``{scenario: (lo, hi)}``, the conditioned policies' ranges (``None``:
            :data:`LEARNED_FRONT_RANGES`).
        points: Weights of the first grid over each range when ``weights`` is ``None``
            (>= 2; :func:`select_weights` adds more, up to ``max_weights``).
        max_weights: The most weights :func:`select_weights` evaluates a policy at.
        train_seeds: The training seeds of the conditioned policies (one policy per scenario
            and seed; ``train_seed`` is the per-weight recipe's).
        selection_episodes: Selection worlds every policy plays (>= 2,
            :func:`selection_runs`), on which the front's vertices and the best policy by
            mission cost are chosen.

    Raises:
        ValueError: Naming the argument, for an unknown scenario, a bad weight, seed, size,
            recipe, range or hyper-parameter mapping.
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
    check_choice("recipe", recipe, RECIPES)
    conditioned = recipe == "conditioned"
    if weights is not None:
        weights = tuple(float(check_real("weights", w, low=0.0, high=1e6)) for w in weights)
        if len(weights) < 2 or len(set(weights)) != len(weights):
            raise fail("weights", weights, "at least two distinct numbers in [0, 1e6]")
        weights = tuple(sorted(weights))
    weight_ranges: dict[str, tuple[float, float]] = {}
    by_scenario: dict[str, tuple[float, ...]] = {}
    if conditioned:
        if not callable(fold):
            raise fail("fold", fold, "the function that folds a weight into a policy")
        check_int("points", points, low=2)
        check_int("max_weights", max_weights, low=points)
        given = LEARNED_FRONT_RANGES if ranges is None else ranges
        for s in scenarios:
            if s not in given:
                raise fail("ranges", dict(given), f"a range of weights for {s}")
            lo, hi = (float(x) for x in given[s])
            if not 0.0 <= lo < hi <= 1e6:
                raise fail(f"ranges[{s!r}]", given[s], "(lo, hi) with 0 <= lo < hi <= 1e6")
            weight_ranges[s] = (lo, hi)
            if weights is not None and not all(lo <= w <= hi for w in weights):
                raise fail("weights", weights, f"weights in {s}'s range [{lo:g}, {hi:g}]")
        timesteps = LEARNED_FRONT_CONDITIONED_TIMESTEPS if timesteps is None else timesteps
        train_seeds = tuple(train_seeds)
        if not train_seeds or len(set(train_seeds)) != len(train_seeds):
            raise fail("train_seeds", train_seeds, "distinct integers >= 0, at least one")
        for seed in train_seeds:
            check_int("train_seeds", seed, low=0)
    else:
        weights = weights or LEARNED_FRONT_WEIGHTS
        by_scenario = {s: weights for s in scenarios}
        timesteps = LEARNED_FRONT_TIMESTEPS if timesteps is None else timesteps
    check_int("timesteps", timesteps, low=1)
    check_int("n_envs", n_envs, low=1, high=64)
    check_int("seeds", n_seeds, low=1)
    check_int("selection_episodes", selection_episodes, low=2)
    if not _is_hyper(hyper):
        raise fail("hyper", hyper, "a mapping of PPO's keyword names to values")
    hyper = dict(LEARNED_FRONT_HYPER if hyper is None else hyper)
    options = RunOptions.of(options)
    start = time.perf_counter()
    records: dict[str, list[dict[str, Any]]]
    if conditioned:
        assert fold is not None
        records = train_conditioned(
            trainer,
            fold,
            out,
            weight_ranges,
            None if weights is None else {s: weights for s in scenarios},
            timesteps,
            train_seeds,
            n_envs,
            jobs=options.workers,
            console=options.console,
            hyper=hyper,
            points=points,
            max_weights=max_weights,
        )
        by_scenario = {
            s: tuple(sorted({r["workload_weight"] for r in records[s]})) for s in scenarios
        }
    else:
        trained = train_policies(
            trainer,
            out,
            scenarios,
            by_scenario[scenarios[0]],
            timesteps,
            train_seed,
            n_envs,
            jobs=options.workers,
            console=options.console,
            hyper=hyper,
        )
        records = {
            s: [{**trained[s][w], "train_seed": train_seed, "workload_weight": w} for w in weights]
            for s in scenarios
        }
    training_call = time.perf_counter() - start
    ev_curve = [(f, t) for f, t in curve_teams() if t != "ev"] if ev_front else []
    full_curve = curve_teams() if ev_front else []
    kw = {"n_seeds": n_seeds, "first_seed": first_seed}
    variants: dict[str, BenchSpec] = {}
    learned: dict[str, list[tuple[float, str]]] = {}
    analytic_bench = "analytic" if ev_front else "analytic-no-ev-front"
    for s in scenarios:
        learned[s] = [(r["workload_weight"], f"learned:{r['path']}") for r in records[s]]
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
        selection = selection_runs(
            out,
            s,
            [(t, r["path"]) for (_, t), r in zip(learned[s], records[s], strict=True)],
            selection_episodes,
        )
        main = runs[f"bench/{s}/{learned_bench(learned[s])}"] + runs[f"bench/{s}/{analytic_bench}"]
        rows = {r["team"]: r["metrics"] for r in summarise(main)}
        preset_runs = {p: runs[f"bench/{s}/regret-{p}"] for p in PRESETS[1:]}
        preset_rows = {
            f"regret ({p})": next(iter(summarise(r)))["metrics"] for p, r in preset_runs.items()
        }
        comparisons = front_comparisons(main, preset_runs, s, learned[s], full_curve, selection)
        seed_of = {t: r["train_seed"] for (_, t), r in zip(learned[s], records[s], strict=True)}

        def best_of(c: Mapping[str, Any], seed_of: Mapping[str, int] = seed_of) -> dict[str, Any]:
            return {**c, "train_seed": seed_of[c["team"]]}

        by_train_seed: dict[str, Any] = {}
        seeds_here = sorted({r["train_seed"] for r in records[s]})
        if len(seeds_here) > 1:  # each seed's own front against the baselines
            for seed in seeds_here:
                own = [
                    lt
                    for lt, r in zip(learned[s], records[s], strict=True)
                    if r["train_seed"] == seed
                ]
                c = front_comparisons(main, {}, s, own, [], selection)
                by_train_seed[str(seed)] = {
                    "front": [t for _, t in c["front"]],
                    "points": {b: c["points"][b] for b in c["dominates"]},
                    "dominates": c["dominates"],
                    "best_cost": best_of(c["best_cost"]),
                    "in_sample": _in_sample(c["in_sample"], best_of),
                }

        def stat(m: Mapping[str, Any]) -> dict[str, Any]:
            return {
                k: {"mean": m[k]["mean"], "ci95": m[k]["ci95"]} for k in (X_METRIC, Y_METRIC, COST)
            }

        policies = []
        for (w, team), record in zip(learned[s], records[s], strict=True):
            policies.append(
                {
                    "workload_weight": w,
                    "train_seed": record["train_seed"],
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
                    "selection_services": record.get("selection_services"),
                    "selection": _means(selection, s, team),
                    "on_front": any(t == team for _, t in comparisons["front"]),
                    "on_in_sample_front": any(
                        t == team for _, t in comparisons["in_sample"]["front"]
                    ),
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
            "front": [t for _, t in comparisons["front"]],
            "by_train_seed": by_train_seed,
            "points": comparisons["points"],
            "best_analytic": comparisons["best_analytic"],
            "best_cost": best_of(comparisons["best_cost"]),
            "dominates": comparisons["dominates"],
            "in_sample": _in_sample(comparisons["in_sample"], best_of),
        }
    # Each training once (a conditioned policy's record is shared by its weights).
    trainings = {r.get("conditioned", r["path"]): r for s in scenarios for r in records[s]}
    training_wall = sum(r["wall_seconds"] for r in trainings.values())
    summary = {
        "study": "learned-front",
        "seeds": {"first": first_seed, "count": n_seeds, **EVALUATION_SEEDS.to_dict()},
        "selection": {
            "first": SELECTION_SEED,
            "count": selection_episodes,
            "chosen": "the front's vertices and the best policy by mission cost",
        },
        "scenarios": list(scenarios),
        "recipe": recipe,
        "weights": {s: list(by_scenario[s]) for s in scenarios},
        "training": {
            "recipe": recipe,
            "weight_ranges": {s: list(r) for s, r in weight_ranges.items()} or None,
            "algo": "ppo",
            "timesteps": timesteps,
            "seed": train_seed if not conditioned else None,
            "seeds": list(train_seeds) if conditioned else [train_seed],
            "n_envs": n_envs,
            "credit": "team",
            "station": LEARNED_FRONT_STATION,
            "hyper": hyper,
            "signal": "found - lambda * services"
            + (", lambda drawn per episode in the range" if conditioned else ""),
            "policy_wall_seconds": training_wall,
            "call_wall_seconds": training_call,
        },
        "x": X_METRIC,
        "y": Y_METRIC,
        "results": scenario_summaries,
    }
    write_study(out, summary, learned_front_table(summary), "learned_front")
    return {**summary, "run": stats.to_dict()}


def _means(runs: Sequence[dict[str, Any]], scenario: str, team: str) -> dict[str, float]:
    """``team``'s mean services, found % and mission cost over its ``runs`` in ``scenario``."""
    rows = [r["metrics"] for r in runs if r["scenario"] == scenario and r["team"] == team]
    return {k: sum(float(m[k]) for m in rows) / len(rows) for k in (X_METRIC, Y_METRIC, COST)}


def _in_sample(
    c: Mapping[str, Any], best_of: Callable[[Mapping[str, Any]], dict[str, Any]]
) -> dict[str, Any]:
    """The in-sample comparisons (:func:`front_comparisons`) as the summary keeps them.

    ``best_of`` completes the best policy's entry (with its training seed).
    """
    return {
        "front": [t for _, t in c["front"]],
        "points": dict(c["points"]),
        "dominates": dict(c["dominates"]),
        "best_cost": best_of(c["best_cost"]),
    }


def _is_hyper(hyper: Any) -> bool:
    """Whether ``hyper`` is ``None`` or a mapping with string keys."""
    return hyper is None or (isinstance(hyper, Mapping) and all(isinstance(k, str) for k in hyper))
