"""Does PPO reach more with richer observations? The line's ``p_r`` and the prior mass left.

Run from the repository root (needs the ``rl`` extra: ``pip install -e ".[rl]"``)::

    python baselines/observation_check.py --out runs/observation_check.json
    python baselines/observation_check.py --timesteps 2560 --train-seeds 1 --eval-seeds 2  # smoke

A robot's observation (``docs/environment.md``, 16 entries) says how long the line is and
where it stands in it, but not *who* waits: whether the robots ahead hold likely or doubtful
detections, which is what the station orders them by. Nor does it say how much of its
region's prior mass is still unsearched, which is what a declaration's value to the team
depends on near the end. This script asks whether either would change what PPO learns.
For each scenario it trains one PPO recipe (the mission cost, the team's mean as every
robot's reward, scaled by ``1 / |c_w|``, SuperSuit's slots) on four observations. The
recipe is ``--recipe shipped`` (the default: the hyper-parameters, copies and robot-steps
the scenario's shipped policy records in its ``metadata.json``) or ``--recipe defaults``
(``PPO_DEFAULTS``, 8 copies, 1,000,000 robot-steps); ``--timesteps`` overrides its length.
The observations:

* ``base``: the environment's 16 entries;
* ``line_p``: plus the ``p_r`` of the robots in the line, in line order (``R`` entries, 0
  past the line's end);
* ``prior_mass``: plus the prior mass of the robot's region in cells not yet final, over
  the region's whole prior mass (1 entry);
* ``both``: plus both.

Every variant trains from the same training seeds and plays the same evaluation seeds, so
its difference to ``base`` is paired (per training seed and world). The table gives, per
scenario and variant, the mission cost, objects found and human services (mean over
training seeds and worlds, 95% interval over the paired values) and the paired difference
in mission cost to ``base``. The extra entries are computed by a PettingZoo wrapper from
the environment's state, not by the library's observation layout: they are a check, and
become part of the layout only if they help.

Results are written to ``--out`` (JSON, replaced whole) after every trained policy, and a
rerun with the same ``--out`` skips the policies already there, so an interrupted check
resumes; a second check on the same ``--out`` is refused while the first runs
(``OUT.lock``), and a file that is not this check's results is refused, never overwritten.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import math
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import stable_baselines3 as sb3
import supersuit as ss
from gymnasium import spaces
from pettingzoo.utils.wrappers import BaseParallelWrapper
from stable_baselines3.common.utils import set_random_seed

from regret_search_env import regret_search_v0
from regret_search_env.agents.learned import POLICIES_DIR, read_metadata
from regret_search_env.experiments.claims import Interval, metric_range
from regret_search_env.experiments.seeds import evaluation_seeds
from regret_search_env.files import write_atomic
from regret_search_env.training.common import TRAIN_SEED_OFFSET, reward_scale
from regret_search_env.training.sb3 import PPO_DEFAULTS, TeamReward

VARIANTS = {
    "base": (),
    "line_p": ("line_p",),
    "prior_mass": ("prior_mass",),
    "both": ("line_p", "prior_mass"),
}
SCENARIOS = ("high_accuracy_low_cost", "low_accuracy_high_cost")
METRICS = ("mission_cost", "objects_found_pct", "human_services")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The script's options."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--scenario", default=",".join(SCENARIOS), help="scenarios, comma-separated"
    )
    parser.add_argument(
        "--variants", default=",".join(VARIANTS), help=f"observations: {', '.join(VARIANTS)}"
    )
    parser.add_argument(
        "--recipe",
        default="shipped",
        choices=["shipped", "defaults"],
        help="the shipped policy's PPO settings, or PPO_DEFAULTS",
    )
    parser.add_argument(
        "--timesteps", type=int, default=None, help="robot-steps per policy (the recipe's)"
    )
    parser.add_argument("--train-seeds", type=int, default=2, help="training seeds per variant")
    parser.add_argument("--eval-seeds", type=int, default=30, help="paired evaluation seeds")
    parser.add_argument("--out", type=Path, default=Path("runs/observation_check.json"))
    args = parser.parse_args(argv)
    args.scenario = args.scenario.split(",")
    args.variants = args.variants.split(",")
    for name in args.variants:
        if name not in VARIANTS:
            parser.error(f"--variants: {name!r} is not one of {', '.join(VARIANTS)}")
    for name in args.scenario:
        if name not in SCENARIOS:
            parser.error(f"--scenario: {name!r} is not one of {', '.join(SCENARIOS)}")
    for flag in ("timesteps", "train_seeds", "eval_seeds"):
        if getattr(args, flag) is not None and getattr(args, flag) < 1:
            parser.error(f"--{flag.replace('_', '-')}: {getattr(args, flag)} is not >= 1")
    return args


class RicherObservations(BaseParallelWrapper):
    """The environment's observations with extra entries appended (see the module docstring)."""

    def __init__(self, env: Any, extras: tuple[str, ...]) -> None:
        super().__init__(env)
        self.extras = extras
        self.n_robots = env.config.n_robots
        base = env.observation_space(env.possible_agents[0])
        size = self.n_robots * ("line_p" in extras) + ("prior_mass" in extras)
        low = np.concatenate([base.low, np.zeros(size, dtype=np.float32)])
        high = np.concatenate([base.high, np.ones(size, dtype=np.float32)])
        self._space = spaces.Box(low, high, dtype=np.float32)

    def observation_space(self, agent: str) -> spaces.Box:  # noqa: D102
        return self._space

    def _extend(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        state = self.env.unwrapped.search
        parts = []
        if "line_p" in self.extras:
            line = state.line
            row = np.zeros(self.n_robots, dtype=np.float32)
            row[: len(line)] = state.p_correct[line, state.cell[line]]
            parts.append(np.broadcast_to(row, (self.n_robots, self.n_robots)))
        if "prior_mass" in self.extras:
            left = np.where(state.final, 0.0, state.priors).sum(axis=1)
            total = state.priors.sum(axis=1)
            mass = np.divide(left, total, out=np.zeros_like(left), where=total > 0)
            parts.append(mass[:, None].astype(np.float32))
        extra = np.concatenate(parts, axis=1)
        agents = self.env.possible_agents
        return {a: np.concatenate([obs[a], extra[i]]) for i, a in enumerate(agents) if a in obs}

    def reset(self, seed: int | None = None, options: dict | None = None) -> Any:  # noqa: D102
        obs, infos = self.env.reset(seed=seed, options=options)
        return self._extend(obs), infos

    def step(self, actions: dict[str, Any]) -> Any:  # noqa: D102
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        return self._extend(obs), rewards, terms, truncs, infos


def make_env(scenario: str, variant: str) -> Any:
    """The scenario's environment (``ev`` station, as the shipped policies) with the variant."""
    env = regret_search_v0.parallel_env(scenario, station="ev")
    extras = VARIANTS[variant]
    return RicherObservations(env, extras) if extras else env


def recipe(scenario: str, name: str, timesteps: int | None) -> dict[str, Any]:
    """The PPO keywords, copies and robot-steps of ``name`` (see the module docstring)."""
    hyper, n_envs, steps = dict(PPO_DEFAULTS), 8, 1_000_000
    if name == "shipped":
        meta = read_metadata(POLICIES_DIR / f"ppo_{scenario}")
        recorded = meta["hyperparameters"]
        hyper = {k: recorded[k] for k in recorded if k in PPO_DEFAULTS}
        n_envs, steps = int(recorded["n_envs"]), int(meta["timesteps_requested"])
    return {"hyper": hyper, "n_envs": n_envs, "timesteps": timesteps or steps}


def train(scenario: str, variant: str, seed: int, plan: dict[str, Any]) -> Any:
    """One PPO policy of the recipe ``plan`` (:func:`recipe`) on the variant's observations."""
    env = make_env(scenario, variant)
    n_envs = plan["n_envs"]
    venv = ss.pettingzoo_env_to_vec_env_v1(env)
    venv = ss.concat_vec_envs_v1(venv, n_envs, num_cpus=0, base_class="stable_baselines3")
    venv.venv.reset(seed=TRAIN_SEED_OFFSET + seed)  # copy i draws worlds from seed + i
    base = env.unwrapped
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "The `render_mode` attribute", UserWarning)
        venv = TeamReward(venv, base.config.n_robots, team=True, scale=reward_scale(base.config))
    hyper = dict(plan["hyper"])
    hyper["batch_size"] = min(hyper["batch_size"], hyper["n_steps"] * n_envs * 10)
    set_random_seed(seed)
    model = sb3.PPO("MlpPolicy", venv, **hyper, device="cpu", verbose=0)
    model.learn(total_timesteps=plan["timesteps"])
    venv.close()
    return model


def evaluate(model: Any, scenario: str, variant: str, seeds: range) -> list[dict[str, float]]:
    """Each evaluation world's metrics, the policy acting greedily for every robot."""
    env = make_env(scenario, variant)
    out = []
    for seed in seeds:
        obs, infos = env.reset(seed=seed)
        while env.agents:
            agents = list(obs)
            actions, _ = model.predict(np.stack([obs[a] for a in agents]), deterministic=True)
            acts = {
                a: int(x) if infos[a]["action_mask"][1] else 0
                for a, x in zip(agents, actions, strict=True)
            }
            obs, _, _, _, infos = env.step(acts)
        m = env.unwrapped.metrics()
        out.append({k: m[k] for k in METRICS})
    return out


def table(results: dict[str, Any]) -> str:
    """Per scenario and variant: the metrics and the paired mission-cost difference to ``base``."""
    lines = [
        "| scenario | observation | mission cost | found (%) | services | vs base (paired) |",
        "|---|---|---|---|---|---|",
    ]

    def cell(values: list[float], digits: int = 0, metric: str = "") -> str:
        iv = Interval.of(values, metric_range(metric))
        return f"{iv.mean:.{digits}f} [{iv.lo:.{digits}f}, {iv.hi:.{digits}f}]"

    for scenario, by_variant in results.items():
        base = by_variant.get("base", {})
        for variant, by_seed in by_variant.items():
            seeds = sorted(by_seed)
            runs = [r for s in seeds for r in by_seed[s]["episodes"]]
            cost = [r["mission_cost"] for r in runs]
            paired = "-"
            if variant != "base" and all(s in base for s in seeds):
                ref = [r["mission_cost"] for s in seeds for r in base[s]["episodes"]]
                paired = cell(list(np.subtract(cost, ref)))
            lines.append(
                f"| `{scenario}` | {variant} | {cell(cost)} | "
                f"{cell([r['objects_found_pct'] for r in runs], 1, 'objects_found_pct')} | "
                f"{cell([r['human_services'] for r in runs], 0, 'human_services')} | {paired} |"
            )
    return "\n".join(lines)


def load_results(path: Path) -> dict[str, Any]:
    """The results saved in ``path`` (empty if it does not exist); anything else is refused.

    Raises:
        SystemExit: If ``path`` is not a results file of this check (named, and left alone).
    """
    if not path.exists():
        return {}

    def refuse(why: str) -> SystemExit:
        return SystemExit(
            f"observation_check.py: error: --out {path} is not this check's results ({why}): "
            "move it away or give another --out"
        )

    try:
        results = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise refuse(f"{type(err).__name__}: {err}") from None
    if not isinstance(results, dict):
        raise refuse("not a JSON object")
    for scenario, by_variant in results.items():
        if scenario not in SCENARIOS or not isinstance(by_variant, dict):
            raise refuse(f"unknown scenario entry {scenario!r}")
        for variant, by_seed in by_variant.items():
            if variant not in VARIANTS or not isinstance(by_seed, dict):
                raise refuse(f"unknown observation {variant!r} under {scenario}")
            for seed, run in by_seed.items():
                where = f"{scenario}/{variant}/{seed}"
                ok = seed.isdigit() and isinstance(run, dict)
                ok = ok and isinstance(run.get("timesteps"), int)
                episodes = run.get("episodes") if ok else None
                ok = ok and isinstance(episodes, list) and bool(episodes)
                for e in episodes if ok else ():
                    ok = ok and isinstance(e, dict) and set(e) == set(METRICS)
                    ok = ok and all(
                        isinstance(e[k], float | int) and math.isfinite(e[k]) for k in METRICS
                    )
                if not ok:
                    raise refuse(f"a malformed run at {where}")
    return results


def main(argv: list[str] | None = None) -> int:
    """Train and evaluate every missing policy, saving after each; print the table."""
    args = parse_args(argv)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    lock = open(args.out.with_name(args.out.name + ".lock"), "a")  # held until the end
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise SystemExit(
            f"observation_check.py: error: --out {args.out}: another check is writing it "
            "(wait for it to finish, or give another --out)"
        ) from None
    results = load_results(args.out)
    seeds = evaluation_seeds(args.eval_seeds)
    for scenario in args.scenario:
        plan = recipe(scenario, args.recipe, args.timesteps)
        for variant in args.variants:
            for seed in range(args.train_seeds):
                done = results.get(scenario, {}).get(variant, {}).get(str(seed))
                if (
                    done
                    and done["timesteps"] == plan["timesteps"]
                    and done.get("recipe") == {**plan, "name": args.recipe}
                    and len(done["episodes"]) == len(seeds)
                ):
                    continue
                start = time.perf_counter()
                model = train(scenario, variant, seed, plan)
                seconds = time.perf_counter() - start
                episodes = evaluate(model, scenario, variant, seeds)
                results.setdefault(scenario, {}).setdefault(variant, {})[str(seed)] = {
                    "timesteps": plan["timesteps"],
                    "recipe": {**plan, "name": args.recipe},
                    "train_seconds": seconds,
                    "episodes": episodes,
                }
                mean = np.mean([e["mission_cost"] for e in episodes])
                print(
                    f"{scenario} {variant} seed {seed}: {model.num_timesteps:,} robot-steps "
                    f"in {seconds:.0f} s, mission cost {mean:.0f}",
                    flush=True,
                )
                write_atomic(args.out, json.dumps(results, indent=1))  # never half a file
    print(table({s: results[s] for s in args.scenario if s in results}))
    lock.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
