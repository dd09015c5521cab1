"""Golden trajectories: the environment's whole behaviour, pinned by SHA-256 digests.

Each case of :data:`CASES` plays whole episodes and hashes everything they expose:
observations (their float32 bytes), rewards (exact, as ``float.hex``), terminations,
truncations, the action masks of the infos, every field of every :class:`StepEvents` of
``history``, ``metrics()``, the line, the fatigue and every robot's path at the end. The
digests in ``tests/data/golden_trajectories.json`` are the recorded trajectories, made under
the accounting of 0.1, which every case of :data:`CASES` therefore sets explicitly
(:data:`RECORDED_ACCOUNTING`: incurred rewards, ``c_H`` charged at admission): the
trajectories, decisions and events do not depend on the accounting, so these digests pin
them under any default, and any change of a decision, a cost or an event in the mechanics
shows up here. :data:`DEFAULT_CASES` pin the default accounting (mission-cost rewards,
``c_H`` charged at service) and every metric, in
``tests/data/golden_default_accounting.json``.

Regenerate (only for an intended change of the mechanics, and say so in the commit)::

    PYTHONPATH=$PWD python tests/test_golden.py --write            # CASES
    PYTHONPATH=$PWD python tests/test_golden.py --write-defaults   # DEFAULT_CASES
"""

from __future__ import annotations

import hashlib
import json
import sys
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from regret_search_env.agents import make_team
from regret_search_env.decision import ExpectedValueModel
from regret_search_env.env.config import ScenarioConfig
from regret_search_env.env.regret_search import RegretSearchEnv
from regret_search_env.world import World

DATA = Path(__file__).parent / "data" / "golden_trajectories.json"
DEFAULT_DATA = Path(__file__).parent / "data" / "golden_default_accounting.json"
#: The accounting the digests of :data:`DATA` were recorded under (docs/model.md section 6).
RECORDED_ACCOUNTING = {"reward": "incurred", "human_cost_at": "admission"}
#: The keys of ``metrics()`` when the digests were recorded (fatigue keys only with fatigue).
RECORDED_METRICS = frozenset(
    "objects_found_pct false_alarms misses human_services avg_queue_length duration_steps "
    "human_utilization team_cost requests rejections declared cells_finalised_pct cost_wrong "
    "cost_human cost_travel fatigue_final fatigue_mean".split()
)


def canon(x: Any) -> Any:
    """``x`` as JSON-able plain values, floats exact (``float.hex``)."""
    if is_dataclass(x) and not isinstance(x, type):
        return {f.name: canon(getattr(x, f.name)) for f in fields(x)}
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x).hex()
    if isinstance(x, np.ndarray):
        return [x.dtype.str, list(x.shape), x.tobytes().hex()]
    if isinstance(x, dict):
        return {str(k): canon(v) for k, v in sorted(x.items())}
    if isinstance(x, (list, tuple)):
        return [canon(v) for v in x]
    if x is None or isinstance(x, str):
        return x
    raise TypeError(f"cannot canonicalise {type(x).__name__}")


class Digest:
    """A running SHA-256 of canonical records."""

    def __init__(self) -> None:
        self.h = hashlib.sha256()

    def add(self, *items: Any) -> None:
        self.h.update(json.dumps(canon(list(items)), separators=(",", ":")).encode())
        self.h.update(b"\n")

    def hexdigest(self) -> str:
        return self.h.hexdigest()


def play(
    env: RegretSearchEnv, act: Any, seed: int, digest: Digest, all_metrics: bool = False
) -> None:
    """One whole episode of ``env`` with the policy ``act(obs) -> actions``, hashed."""
    obs, infos = env.reset(seed=seed)
    digest.add("reset", obs, {a: i["action_mask"] for a, i in infos.items()})
    while env.agents:
        actions = act(obs)
        digest.add("actions", actions)
        obs, rew, term, trunc, infos = env.step(actions)
        digest.add(obs, rew, term, trunc, {a: i["action_mask"] for a, i in infos.items()})
        assert all(type(v) is float for v in rew.values())
    digest.add("history", list(env.history))
    # The keys of the recording only: metrics added since (incurred_cost, mission_cost,
    # cost_missed) are tested on their own and must not invalidate the digests.
    metrics = env.metrics()
    if not all_metrics:
        metrics = {k: v for k, v in metrics.items() if k in RECORDED_METRICS}
    digest.add("metrics", metrics)
    digest.add("end", env.line, env.fatigue, env.step_count)
    digest.add("paths", [env.robot_path(r) for r in range(env.config.n_robots)])
    digest.add("maps", [env.belief_map(r) for r in range(env.config.n_robots)])


def team_case(
    team: str,
    scenario: str,
    seeds: range,
    ordering: str = "paper",
    defaults: bool = False,
    **over: Any,
):
    """A case playing ``team`` on ``seeds``: at the recorded accounting unless ``defaults``."""
    if not defaults:
        over = {**RECORDED_ACCOUNTING, **over}

    def run() -> str:
        digest = Digest()
        for seed in seeds:
            env, agent = make_team(team, scenario, ordering=ordering, seed=seed, **over)
            agent.reset(seed)
            play(env, agent.act, seed, digest, all_metrics=defaults)
        return digest.hexdigest()

    return run


def fixed_world_case(station: Any, human: bool) -> Any:
    """Hand-built worlds (K counted from the world), every robot asking or never asking."""

    def run() -> str:
        digest = Digest()
        rng = np.random.default_rng(42)
        shape = (4, 3, 3)
        for trial in range(4):
            priors = rng.uniform(0.02, 0.4, shape)
            objects = rng.random(shape) < priors
            observations = np.where(rng.random(shape) < 0.7, objects, ~objects)
            checks = np.where(rng.random(shape) < 0.8, objects, ~objects) if human else None
            world = World.from_arrays(priors, objects, observations, checks)
            cfg = ScenarioConfig.from_scenario(
                "high_accuracy_low_cost", n_robots=4, region_shape=(3, 3), n_objects=3,
                human_cost=-2.0, max_steps=60, **RECORDED_ACCOUNTING,
            )  # fmt: skip
            env = RegretSearchEnv(cfg, station=station, world=world)
            ask = trial % 2

            def act(obs: Any, ask: int = ask, env: RegretSearchEnv = env) -> dict[str, int]:
                return dict.fromkeys(env.agents, ask)

            play(env, act, trial, digest)
        return digest.hexdigest()

    return run


class ShiftedEV(ExpectedValueModel):
    """A model the station does not know: evaluated by its own net advantage."""

    def _net_advantage(self, p, c_h, c_w, c_range):  # type: ignore[no-untyped-def]
        return super()._net_advantage(p, c_h, c_w, c_range) + 0.25


SMALL = {"n_robots": 3, "region_shape": (4, 6), "n_objects": 6, "sensor": (0.6, 0.9)}
CASES: dict[str, Any] = {}
for _scenario in ("high_accuracy_low_cost", "low_accuracy_high_cost", "fatigue"):
    for _team in ("regret", "ev", "always", "never", "random"):
        CASES[f"{_scenario}-{_team}"] = team_case(_team, _scenario, range(5))
for _ordering in ("fifo", "optimal", "sorted"):
    for _team in ("regret", "ev"):
        CASES[f"ordering-{_ordering}-{_team}"] = team_case(
            _team, "high_accuracy_low_cost", range(2), _ordering
        )
        CASES[f"fatigue-{_ordering}-{_team}"] = team_case(
            _team, "fatigue", range(1), _ordering, max_steps=120
        )
for _team in ("regret", "ev", "always"):
    CASES[f"brute_force-{_team}"] = team_case(
        _team,
        "high_accuracy_low_cost",
        range(3),
        "brute_force",
        n_robots=5,
        region_shape=(3, 4),
        n_objects=4,
    )
for _planner in ("greedy", "lawnmower"):
    for _team in ("regret", "ev"):
        CASES[f"planner-{_planner}-{_team}"] = team_case(
            _team, "high_accuracy_low_cost", range(2), planner=_planner, max_steps=150
        )
for _team in ("regret", "ev"):
    CASES[f"path_planning-{_team}"] = team_case(_team, "path_planning", range(1), max_steps=150)
    CASES[f"human_accuracy-{_team}"] = team_case(
        _team, "high_accuracy_low_cost", range(3), human_accuracy=0.8
    )
    CASES[f"small-{_team}"] = team_case(_team, "low_accuracy_high_cost", range(40), **SMALL)
    CASES[f"long_lines-{_team}"] = team_case(
        _team, "high_accuracy_low_cost", range(1), n_robots=40, region_shape=(5, 5), n_objects=120,
        human_cost=-0.2, max_steps=150,
    )  # fmt: skip
    CASES[f"slow_human-{_team}"] = team_case(
        _team, "high_accuracy_low_cost", range(2), service_rate=1, human_cost=-0.5,
        prior_range=(0.1, 0.1), max_steps=150,
    )  # fmt: skip
    CASES[f"kappa0-{_team}"] = team_case(
        _team, "high_accuracy_low_cost", range(2), kappa=0.0, horizon=3
    )
for _station, _name in (("ev", "ev"), ("regret", "regret"), (ShiftedEV(), "custom")):
    CASES[f"world-{_name}"] = fixed_world_case(_station, human=False)
    CASES[f"world-{_name}-human"] = fixed_world_case(_station, human=True)


#: The default accounting (mission-cost rewards, ``c_H`` at service), every metric hashed.
DEFAULT_CASES: dict[str, Any] = {}
for _scenario in ("high_accuracy_low_cost", "low_accuracy_high_cost", "fatigue"):
    for _team in ("regret", "ev", "always", "never", "random"):
        DEFAULT_CASES[f"{_scenario}-{_team}"] = team_case(_team, _scenario, range(3), defaults=True)
for _team in ("regret", "ev"):
    DEFAULT_CASES[f"path_planning-{_team}"] = team_case(
        _team, "path_planning", range(1), defaults=True, max_steps=150
    )
    DEFAULT_CASES[f"all_cells-{_team}"] = team_case(
        _team, "low_accuracy_high_cost", range(2), defaults=True, stop_rule="all_cells"
    )
    DEFAULT_CASES[f"small-{_team}"] = team_case(
        _team, "low_accuracy_high_cost", range(20), defaults=True, **SMALL
    )


def stored() -> dict[str, str]:
    return json.loads(DATA.read_text())


def stored_defaults() -> dict[str, str]:
    return json.loads(DEFAULT_DATA.read_text())


def test_every_case_has_a_digest():
    """The stored file and the case list name the same cases."""
    assert sorted(stored()) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_trajectory(name):
    """The case's episodes hash to the recorded digest."""
    assert CASES[name]() == stored()[name]


def test_every_default_case_has_a_digest():
    assert sorted(stored_defaults()) == sorted(DEFAULT_CASES)


@pytest.mark.parametrize("name", sorted(DEFAULT_CASES))
def test_golden_trajectory_default_accounting(name):
    """The case's episodes, at the default accounting, hash to the recorded digest."""
    assert DEFAULT_CASES[name]() == stored_defaults()[name]


def test_digest_sees_a_changed_reward():
    """The digest is sensitive: one changed float of one step changes it."""
    a, b = Digest(), Digest()
    a.add({"robot_0": -1.5})
    b.add({"robot_0": -1.5000000000000002})
    assert a.hexdigest() != b.hexdigest()


if __name__ == "__main__":  # pragma: no cover - regeneration helper
    if "--write" in sys.argv:
        cases, path = CASES, DATA
    elif "--write-defaults" in sys.argv:
        cases, path = DEFAULT_CASES, DEFAULT_DATA
    else:
        raise SystemExit("usage: python tests/test_golden.py --write | --write-defaults")
    path.write_text(json.dumps({k: cases[k]() for k in sorted(cases)}, indent=1) + "\n")
    print(f"wrote {len(cases)} digests to {path}")
