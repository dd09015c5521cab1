"""``regret-search study learned-front``: PPO per workload weight, as a front."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import pytest

from regret_search_env.cli import main
from regret_search_env.experiments.studies.learned_front import (
    LEARNED_FRONT_HYPER,
    LEARNED_FRONT_RANGES,
    SELECTION_SEED,
    best_analytic,
    conditioned_dir,
    conditioned_weights,
    folded_dir,
    front_comparisons,
    learned_front,
    policy_dir,
    run_learned_front,
    train_conditioned,
    train_policies,
    training_options,
)

S = "high_accuracy_low_cost"


def no_training(*args, **kwargs):
    """A trainer for tests that must not train."""
    raise AssertionError("nothing is trained here")


LEARNED = [(0.0, "l0"), (0.1, "l1"), (0.5, "l5")]


def runs(team: str, services: list[float], found: list[float], cost: float = -100.0) -> list:
    """Records of ``team`` on seeds 10000.. (mission cost ``cost`` + the seed's index)."""
    return [
        {
            "scenario": S,
            "team": team,
            "seed": 10_000 + i,
            "metrics": {"human_services": x, "objects_found_pct": y, "mission_cost": cost + i},
        }
        for i, (x, y) in enumerate(zip(services, found, strict=True))
    ]


# The learned front in lambda order: 300, 100 and 0 services for 80, 60 and 30 % found.
FRONT = (
    runs("l0", [290, 310, 300, 300], [79, 81, 80, 80], cost=-50)
    + runs("l1", [100, 100, 90, 110], [59, 61, 60, 60], cost=-80)
    + runs("l5", [0, 0, 0, 0], [29, 31, 30, 30], cost=-200)
)
ANALYTIC = (
    runs("never", [0, 0, 0, 0], [19, 21, 20, 20], cost=-300)  # below l5 at 0 services
    + runs("always", [200, 200, 190, 210], [49, 51, 50, 50], cost=-70)  # front: 70 at 200
    + runs("random", [50, 50, 50, 50], [35, 55, 40, 50], cost=-150)  # front: 45 at 50, spread
    + runs("regret", [400] * 4, [90] * 4, cost=-90)  # beyond the front's workloads
    + runs("ev", [150] * 4, [70, 71, 69, 70], cost=-60)
)
EV_CURVE = [(0.5, "ev_a"), (1.0, "ev")]
EV_RUNS = runs("ev_a", [50] * 4, [40, 41, 39, 40])


def test_the_front_dominates_the_baselines_below_it_and_not_those_on_it() -> None:
    got = front_comparisons(FRONT + ANALYTIC + EV_RUNS, {}, S, LEARNED, EV_CURVE)
    never, always, random = (got["points"][b] for b in ("never", "always", "random"))
    # The front in the order of the services: l5, l1, l0 (all on the concave envelope).
    assert got["front"] == [(0.5, "l5"), (0.1, "l1"), (0.0, "l0")]
    # never: the learned front at 0 services is l5 (found 30, paired per seed: +10 each).
    assert never["verdict"] == "dominated" and never["between"] == ["l5", "l1"]
    assert never["lam"] == pytest.approx(0.0) and never["difference"]["mean"] == pytest.approx(10)
    # always: half-way between l0 and l1 (at 200 services the front finds 70).
    assert always["verdict"] == "dominated" and always["lam"] == pytest.approx(0.5)
    assert always["curve_found"] == pytest.approx(70.0)
    # random: 45 on average where the front finds 45; its seeds spread: on the front.
    assert random["verdict"] == "on the curve"
    assert got["dominates"] == {"never": True, "always": True, "random": False}
    assert got["points"]["regret (calibrated)"]["verdict"] == "outside the curve"
    # EV's front point by point, and each policy against EV's front.
    assert got["points"]["ev F=1"]["verdict"] == "beyond the curve"  # 70 where the front has 65
    assert got["points"]["ev F=0.5"]["verdict"] == "dominated"  # 40 where the front has 45
    assert got["policies"]["l1"]["verdict"] == "beyond the curve"  # 60 at 100: EV has 50
    assert got["policies"]["l0"]["verdict"] == "outside the curve"


def test_the_front_is_the_upper_concave_envelope_of_the_policies() -> None:
    # In lambda order: 300 services (80 %), 100 (40 %: under the segment from 0 to 300, which
    # is at 46.7 there), 0 (30 %), a policy on a's point again and one at 300 finding less.
    policies = (
        runs("a", [300] * 4, [80] * 4)
        + runs("b", [100] * 4, [40] * 4)
        + runs("c", [0] * 4, [30] * 4)
        + runs("d", [300] * 4, [80] * 4)
        + runs("e", [300] * 4, [70] * 4)
    )
    learned = [(0.0, "a"), (0.05, "b"), (0.5, "c"), (0.01, "d"), (0.02, "e")]
    assert learned_front(policies, S, learned) == [(0.5, "c"), (0.0, "a")]
    # random at 100 services finding 44 %: above policy b, under the envelope (46.7).
    others = runs("random", [100] * 4, [43, 45, 44, 44]) + runs("never", [0] * 4, [30] * 4)
    others += runs("always", [200] * 4, [70] * 4) + runs("regret", [400] * 4, [90] * 4)
    got = front_comparisons(policies + others + runs("ev", [150] * 4, [60] * 4), {}, S, learned, [])
    assert got["front"] == [(0.5, "c"), (0.0, "a")]
    assert got["points"]["random"]["verdict"] == "dominated"
    assert got["points"]["random"]["difference"]["mean"] == pytest.approx(80 / 3 - 24)
    # A policy that is the never team exactly: on the curve, with a difference of exactly 0.
    assert got["points"]["never"]["verdict"] == "on the curve"
    assert got["points"]["never"]["difference"]["ci95"] == pytest.approx([0.0, 0.0])
    # Points on a line: the middle one is on the segment, not a vertex.
    line = (
        runs("a", [0, 0], [10, 10]) + runs("b", [10, 10], [20, 20]) + runs("c", [20, 20], [30, 30])
    )
    assert learned_front(line, S, [(0.0, "c"), (0.1, "b"), (0.2, "a")]) == [(0.2, "a"), (0.0, "c")]
    with pytest.raises(ValueError, match="common seeds"):
        learned_front(policies, S, [(0.0, "nobody")])


def selection(team: str, services: list[float], found: list[float], cost: float) -> list:
    """Records of ``team`` on selection worlds (training seeds from SELECTION_SEED)."""
    return [
        {**r, "seed": SELECTION_SEED + i}
        for i, r in enumerate(runs(team, services, found, cost=cost))
    ]


def test_the_front_is_chosen_on_the_selection_worlds_and_judged_on_the_evaluation_seeds() -> None:
    # On the evaluation seeds "lucky" finds 70 % at 100 services, above l1 (60 %): it would be
    # a vertex of the in-sample envelope. On the selection worlds it finds 40 %, under the
    # segment from l5 to l0 (46.7 at 100 services): not a vertex of the held-out front, l1 is.
    learned = [*LEARNED, (0.2, "lucky")]
    lucky = runs("lucky", [100, 100, 90, 110], [69, 71, 70, 70], cost=-40)
    random = runs("random", [100] * 4, [64, 66, 65, 65])
    evaluation = FRONT + lucky + random + [r for r in ANALYTIC if r["team"] != "random"]
    chosen = (
        selection("l0", [300] * 4, [80] * 4, cost=-50)
        + selection("l1", [100] * 4, [60] * 4, cost=-80)
        + selection("l5", [0] * 4, [30] * 4, cost=-200)
        + selection("lucky", [100] * 4, [40] * 4, cost=-90)
    )
    held_out = front_comparisons(evaluation, {}, S, learned, [], chosen)
    in_sample = held_out["in_sample"]
    assert held_out["front"] == [(0.5, "l5"), (0.1, "l1"), (0.0, "l0")]
    assert in_sample["front"] == [(0.5, "l5"), (0.2, "lucky"), (0.0, "l0")]
    # random at 100 services: 60 on the held-out front (l1's evaluation points), 70 in sample.
    r_held, r_in = held_out["points"]["random"], in_sample["points"]["random"]
    assert r_held["between"] == ["l5", "l1"] and r_held["lam"] == pytest.approx(1.0)
    assert r_held["verdict"] == "beyond the curve" and not held_out["dominates"]["random"]
    assert r_held["difference"]["mean"] == pytest.approx(-5.0)
    assert r_in["verdict"] == "dominated" and in_sample["dominates"]["random"]
    assert r_in["difference"]["mean"] == pytest.approx(5.0)
    # always at 200: half-way from l1 to l0 (70 %) held out, from lucky to l0 (75 %) in sample.
    assert held_out["points"]["always"]["curve_found"] == pytest.approx(70.0)
    assert in_sample["points"]["always"]["curve_found"] == pytest.approx(75.0)
    # The best mission cost: l0 on the selection worlds (-50 there), judged on the evaluation
    # seeds against ev (-60 + i): +10; in sample lucky (-40 + i), +20.
    assert held_out["best_analytic"] == "ev"
    best = held_out["best_cost"]
    assert best["team"] == "l0" and best["chosen_mean"] == pytest.approx(-48.5)
    assert best["difference"]["mean"] == pytest.approx(10.0)
    assert in_sample["best_cost"]["team"] == "lucky"
    assert in_sample["best_cost"]["difference"]["mean"] == pytest.approx(20.0)
    # Without selection worlds the choices are the in-sample ones.
    alone = front_comparisons(evaluation, {}, S, learned, [])
    assert alone["front"] == in_sample["front"] and alone["best_cost"]["team"] == "lucky"


def test_mission_cost_is_compared_with_the_best_analytic_team_paired() -> None:
    records = FRONT + ANALYTIC
    assert best_analytic(records, S) == "ev"  # -60 + i: the highest mean
    got = front_comparisons(records, {}, S, LEARNED, [])
    beats = got["cost_vs_best"]["l0"]  # -50 + i against -60 + i: +10 on every seed
    assert beats["mean"] == pytest.approx(10.0) and beats["ci95"] == pytest.approx([10.0, 10.0])
    assert got["cost_vs_best"]["l5"]["mean"] == pytest.approx(-140.0)
    assert got["policies"] == {}  # no EV front given
    with pytest.raises(ValueError, match="runs of the analytic teams"):
        best_analytic(FRONT, S)


def test_a_policy_with_the_same_training_options_is_reused(tmp_path: Path) -> None:
    path = policy_dir(tmp_path, S, 0.05)
    path.mkdir(parents=True)
    options = training_options(S, 0.05, 1000, 3, 2)
    recorded = {"n_envs": options.pop("n_envs"), **options.pop("hyper"), "clip_range": 0.2}
    meta = {**options, "hyperparameters": recorded}
    (path / "metadata.json").write_text(json.dumps(meta), encoding="utf-8")
    record = {
        "robot_steps": 5120,
        "wall_seconds": 2.0,
        "cpu_seconds": 1.5,
        "robot_steps_per_second": 2560.0,
    }
    (path / "training.json").write_text(json.dumps(record), encoding="utf-8")
    got = train_policies(no_training, tmp_path, [S], [0.05], 1000, seed=3, n_envs=2)
    assert got[S][0.05] == {**record, "path": str(path), "trained": False}


def test_a_policy_trained_with_other_hyper_parameters_is_retrained(tmp_path: Path) -> None:
    calls = []

    def trainer(algo, scenario, station, *, timesteps, seed, out, n_envs, hyper, **kw):
        """Writes the metadata train() would (the options and hyperparameters)."""
        calls.append(dict(hyper))
        Path(out).mkdir(parents=True)
        meta = {
            "algo": algo,
            "scenario": scenario,
            "station": station,
            "workload_weight": kw["workload_weight"],
            "credit": kw["credit"],
            "timesteps_requested": timesteps,
            "seed": seed,
            "hyperparameters": {"learning_rate": 1e-3, **hyper, "n_envs": n_envs},
        }
        (Path(out) / "metadata.json").write_text(json.dumps(meta), encoding="utf-8")
        return SimpleNamespace(num_timesteps=timesteps)

    first = {"gamma": 0.999, "gae_lambda": 1.0}
    got = train_policies(trainer, tmp_path, [S], [0.1], 500, hyper=first)
    assert calls == [first] and got[S][0.1]["trained"]
    train_policies(trainer, tmp_path, [S], [0.1], 500, hyper=dict(first))
    assert len(calls) == 1  # the same options: reused
    other = {"gamma": 0.99, "gae_lambda": 1.0}
    got = train_policies(trainer, tmp_path, [S], [0.1], 500, hyper=other)
    assert calls == [first, other] and got[S][0.1]["trained"]
    meta = json.loads((policy_dir(tmp_path, S, 0.1) / "metadata.json").read_text())
    assert meta["hyperparameters"]["gamma"] == 0.99
    # By default the study's own hyper-parameters are used and recorded.
    train_policies(trainer, tmp_path, [S], [0.2], 500)
    assert calls[-1] == LEARNED_FRONT_HYPER


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"weights": (0.1,)}, "weights"),
        ({"weights": (0.1, 0.1)}, "weights"),
        ({"weights": (0.0, -1.0)}, "weights"),
        ({"scenarios": ("nowhere",)}, "scenario"),
        ({"timesteps": 0}, "timesteps"),
        ({"hyper": [("gamma", 0.99)]}, "hyper"),
        ({"hyper": {1: 0.99}}, "hyper"),
        ({"recipe": "ensemble"}, "recipe"),
        ({"recipe": "conditioned", "fold": None}, "fold"),
        ({"weights": (0.1, 0.3), "scenarios": ("low_accuracy_high_cost",)}, "weights"),
        ({"ranges": {S: (0.2, 0.1)}, "scenarios": (S,)}, "ranges"),
        ({"ranges": {}, "scenarios": (S,)}, "ranges"),
        ({"points": 1}, "points"),
        ({"selection_episodes": 1}, "selection_episodes"),
    ],
)
def test_bad_arguments_are_refused_before_any_work(tmp_path: Path, kwargs, match) -> None:
    kwargs = {"fold": no_training, **kwargs}
    with pytest.raises(ValueError, match=match):
        run_learned_front(no_training, tmp_path / "out", **kwargs)
    assert not (tmp_path / "out").exists()


def test_conditioned_weights_cover_the_range_evenly() -> None:
    assert conditioned_weights((0.0, 0.25), 51)[:3] == (0.0, 0.005, 0.01)
    assert conditioned_weights((0.0, 0.25), 51)[-1] == 0.25
    assert conditioned_weights((0.1, 0.2), 3) == (0.1, 0.15, 0.2)
    # Each default range reaches beyond where never becomes the optimum over EV's front.
    assert LEARNED_FRONT_RANGES["high_accuracy_low_cost"][1] > 0.1905
    assert LEARNED_FRONT_RANGES["low_accuracy_high_cost"][1] > 0.1012


def conditioned_trainer(calls: list):
    """A trainer that writes a real (tiny, random) weight-conditioned policy."""
    import numpy as np

    from regret_search_env.agents.learned import policy_metadata, write_policy
    from regret_search_env.regret_search_v0 import parallel_env
    from regret_search_env.training.conditioned import conditioned_metadata

    def trainer(algo, scenario, station, *, timesteps, seed, out, n_envs, hyper, **kw):
        calls.append(kw["weight_range"])
        env = parallel_env(scenario, station=station)
        meta = policy_metadata(
            backend="sb3", algo=algo, env=env, scenario=scenario, station=station,
            ordering="paper", regret_preset=None, reward=kw["credit"], timesteps=timesteps,
            seed=seed, seconds=1.0, hyper={**hyper, "n_envs": n_envs}, command=None,
        )  # fmt: skip
        meta.update(timesteps_requested=timesteps, credit=kw["credit"])
        conditioned_metadata(meta, kw["weight_range"])
        rng = np.random.default_rng(seed)
        layers = [(rng.normal(size=(4, 17)), rng.normal(size=4), "tanh"),
                  (rng.normal(size=(2, 4)), rng.normal(size=2), "identity")]  # fmt: skip
        write_policy(out, layers, "logits", meta, source="test")
        return SimpleNamespace(num_timesteps=timesteps)

    return trainer


def test_one_conditioned_policy_per_scenario_and_seed_folded_at_each_weight(
    tmp_path: Path,
) -> None:
    from regret_search_env.agents.learned import read_metadata
    from regret_search_env.training.conditioned import fold_weight

    calls: list = []
    trainer = conditioned_trainer(calls)
    ranges, weights = {S: (0.1, 0.3)}, {S: (0.1, 0.2)}
    got = train_conditioned(trainer, fold_weight, tmp_path, ranges, weights, 500, seeds=(0, 1))
    assert calls == [(0.1, 0.3), (0.1, 0.3)]
    assert [(r["train_seed"], r["workload_weight"]) for r in got[S]] == [
        (0, 0.1), (0, 0.2), (1, 0.1), (1, 0.2)
    ]  # fmt: skip
    assert all(r["trained"] and r["selection_services"] is None for r in got[S])
    for seed in (0, 1):
        source = read_metadata(conditioned_dir(tmp_path, S, seed))
        assert source["conditioned"]["range"] == [0.1, 0.3] and source["seed"] == seed
        for w in (0.1, 0.2):
            meta = read_metadata(folded_dir(tmp_path, S, seed, w))
            assert meta["workload_weight"] == w and meta["observation"]["shape"] == [16]
            assert meta["conditioned"]["folded_at"] == w and meta["seed"] == seed
    # The two seeds' networks differ, so do their folded policies.
    a = (folded_dir(tmp_path, S, 0, 0.1) / "policy.npz").read_bytes()
    assert a != (folded_dir(tmp_path, S, 1, 0.1) / "policy.npz").read_bytes()
    # Again, with one more weight: nothing trained, the new weight folded, the others kept.
    before = (folded_dir(tmp_path, S, 0, 0.1) / "policy.npz").stat().st_mtime_ns
    again = train_conditioned(
        trainer, fold_weight, tmp_path, ranges, {S: (0.1, 0.2, 0.3)}, 500, seeds=(0, 1)
    )
    assert len(calls) == 2 and not any(r["trained"] for r in again[S])
    assert (folded_dir(tmp_path, S, 0, 0.1) / "policy.npz").stat().st_mtime_ns == before
    assert read_metadata(folded_dir(tmp_path, S, 1, 0.3))["conditioned"]["folded_at"] == 0.3
    # Another range: retrained, and every weight folded again from the new policy.
    train_conditioned(
        trainer, fold_weight, tmp_path, {S: (0.05, 0.3)}, {S: (0.1,)}, 500, seeds=(0,)
    )
    assert calls[-1] == (0.05, 0.3) and len(calls) == 3
    meta = read_metadata(folded_dir(tmp_path, S, 0, 0.1))
    assert meta["conditioned"]["range"] == [0.05, 0.3]


@pytest.mark.slow
def test_quick_study_trains_evaluates_and_resumes(tmp_path: Path, capsys, monkeypatch) -> None:
    # A relative --out, as from a checkout: the teams are learned:study/policies/...
    monkeypatch.chdir(tmp_path)
    out = Path("study")
    stale = policy_dir(out, S, 0.0).with_name(".lambda=0.partial")  # a killed training's
    stale.mkdir(parents=True)
    (stale / "policy.npz").write_bytes(b"half")
    args = ["study", "learned-front", "--quick", "--recipe", "per-weight", "--jobs", "2"]
    args += ["--out", str(out), "--json"]
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["scenarios"] == [S] and summary["weights"] == {S: [0.0, 0.5]}
    assert not stale.exists()
    result = summary["results"][S]
    for p, w in zip(result["policies"], (0.0, 0.5), strict=True):
        meta = json.loads((policy_dir(out, S, w) / "metadata.json").read_text())
        assert meta["workload_weight"] == w and meta["training_signal"].startswith("found")
        assert p["training"]["robot_steps"] == meta["timesteps"] >= 5000
        assert p["trained_now"] and p["training"]["robot_steps_per_second"] > 0
        assert p["cost_vs_best"]["n"] == 2
    assert set(result["dominates"]) == {"never", "always", "random"}
    assert result["best_analytic"] in ("regret", "ev", "never", "always", "random")
    assert (out / "learned_front.png").stat().st_size > 10_000
    assert "lambda" in (out / "table.md").read_text()
    # Again: every policy and episode is reused.
    assert main(args) == 0
    again = json.loads(capsys.readouterr().out)
    assert not any(p["trained_now"] for p in again["results"][S]["policies"])
    assert again["run"]["episodes"] == 0
    assert again["results"][S]["policies"] == [
        {**p, "trained_now": False} for p in result["policies"]
    ]
    # Another weight: one policy more, a new bench of the policies, the analytic teams reused.
    extra = [*args[:-1], "--weights", "0,0.5,1", "--json"]
    assert main(extra) == 0
    more = json.loads(capsys.readouterr().out)
    assert [p["trained_now"] for p in more["results"][S]["policies"]] == [False, False, True]
    assert more["run"]["episodes"] == 3 * 2  # the three policies on the two seeds
    benches = sorted(p.name for p in (out / "bench" / S).iterdir())
    assert [b for b in benches if not b.startswith("learned-")] == ["analytic", "regret-yg"]
    assert len(benches) == 4  # and the benches of the two sets of policies


@pytest.mark.slow
def test_quick_conditioned_study_folds_one_policy_and_resumes(
    tmp_path: Path, capsys, monkeypatch
) -> None:
    """The default recipe: a conditioned policy per seed, evaluated at 3 weights of its range."""
    monkeypatch.chdir(tmp_path)  # short team names (learned:study/...), as from a checkout
    out = Path("study")
    args = ["study", "learned-front", "--quick", "--jobs", "1", "--out", str(out), "--json"]
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    lo, hi = LEARNED_FRONT_RANGES[S]
    weights = [lo, round((lo + hi) / 2, 6), hi]
    assert summary["recipe"] == "conditioned" and summary["weights"] == {S: weights}
    assert summary["training"]["weight_ranges"] == {S: [lo, hi]}
    assert summary["training"]["seeds"] == [0, 1]
    policies = summary["results"][S]["policies"]
    assert [(p["train_seed"], p["workload_weight"]) for p in policies] == [
        (seed, w) for seed in (0, 1) for w in weights
    ]
    walls = 0.0
    for seed in (0, 1):
        source = json.loads((conditioned_dir(out, S, seed) / "metadata.json").read_text())
        assert source["conditioned"]["range"] == [lo, hi] and source["timesteps"] >= 5000
        walls += json.loads((conditioned_dir(out, S, seed) / "training.json").read_text())[
            "wall_seconds"
        ]
    for p in policies:
        meta = json.loads(Path(p["team"].removeprefix("learned:"), "metadata.json").read_text())
        assert meta["conditioned"]["folded_at"] == p["workload_weight"]
        assert meta["seed"] == p["train_seed"] and p["trained_now"]
        assert p["selection_services"] is not None and p["selection_services"] >= 0
    # Two trainings, each counted once however many weights it was folded at.
    assert summary["training"]["policy_wall_seconds"] == pytest.approx(walls)
    result = summary["results"][S]
    assert set(result["by_train_seed"]) == {"0", "1"}
    # Every folded policy played the same 4 selection worlds, recorded once each.
    assert summary["selection"]["first"] == SELECTION_SEED and summary["selection"]["count"] == 4
    log = out / "selection" / S / "runs.jsonl"
    lines = log.read_text().splitlines()
    assert len(lines) == 6 * 4
    assert {json.loads(x)["seed"] for x in lines} == set(range(SELECTION_SEED, SELECTION_SEED + 4))
    teams = {p["team"] for p in policies}
    assert all(p["selection"]["human_services"] >= 0 for p in policies)
    assert set(result["front"]) <= teams and set(result["in_sample"]["front"]) <= teams
    assert result["best_cost"]["team"] in teams and result["best_cost"]["difference"]["n"] == 2
    best = next(p for p in policies if p["team"] == result["best_cost"]["team"])
    assert best["selection"]["mission_cost"] == max(
        p["selection"]["mission_cost"] for p in policies
    )
    table = (out / "table.md").read_text()
    assert "training seed" in table and "In sample (secondary" in table
    assert main(args) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["run"]["episodes"] == 0
    assert log.read_text().splitlines() == lines  # nothing played again
    assert again["results"][S]["front"] == result["front"]
    assert not any(p["trained_now"] for p in again["results"][S]["policies"])
