"""PPO with RLlib: one policy shared by all ten robots, trained on the team's cost.

Run from the repository root (needs the ``rl`` and ``ray`` extras:
``pip install -e ".[rl,ray]"``)::

    python baselines/ppo_rllib.py --timesteps 500000 --out runs/ppo_rllib
    python baselines/ppo_rllib.py --timesteps 100 --train-batch-size 50 --eval-seeds 2  # smoke

It prints one line per training iteration, then a table over paired evaluation seeds: the
mission cost of the trained policy next to the ``ev`` and ``regret`` teams on the same worlds
(mean and 95% interval), and the paired difference of the policy to ``ev``. The policy is
saved in the project's safe format (``OUT/policy.npz`` + ``OUT/metadata.json``, loaded
without torch or Ray by ``--team learned:OUT``) beside RLlib's checkpoint.

The recipe, top to bottom (``regret-search train --backend rllib`` runs the same one, with
more options, checks and a Ray cluster, from :mod:`regret_search_env.training.rllib`):

1. a local Ray;
2. the environment: the library's ``ParallelEnv`` through RLlib's PettingZoo wrapper,
   every robot rewarded the *team's* mean cost in the step, scaled by ``1 / |c_w|``
   (:mod:`regret_search_env.training.common`), registered by name for the env runners;
3. one RLModule, ``"shared"``, that every robot maps to (parameter sharing), and PPO;
4. training until ``--timesteps`` robot-steps (whole iterations), then the checkpoint and
   the policy network in the safe format;
5. evaluation: the policy and the analytic teams on seeds ``0 .. N-1``, paired.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path
from typing import Any

import ray
from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
from ray.rllib.core.rl_module.rl_module import RLModule, RLModuleSpec
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
from ray.tune.registry import register_env

from regret_search_env import regret_search_v0
from regret_search_env.agents.learned import (
    RLLIB_POLICY_ID,
    policy_metadata,
    rllib_layers,
    write_policy,
)
from regret_search_env.experiments.evaluate import paired_cost_table
from regret_search_env.training.common import TRAIN_SEED_OFFSET, reward_scale, shape_rewards


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The script's options (a smoke run: ``--timesteps 100 --train-batch-size 50``)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="high_accuracy_low_cost", help="scenario name")
    parser.add_argument("--station", default="ev", choices=["ev", "regret"], help="the station")
    parser.add_argument("--timesteps", type=int, default=500_000, help="robot-steps to train")
    parser.add_argument("--train-batch-size", type=int, default=2000, help="env steps/iteration")
    parser.add_argument("--seed", type=int, default=0, help="seed of training")
    parser.add_argument("--eval-seeds", type=int, default=30, help="paired evaluation seeds")
    parser.add_argument("--out", type=Path, default=Path("runs/ppo_rllib"), help="policy directory")
    return parser.parse_args(argv)


class TeamRewardEnv(ParallelPettingZooEnv):
    """RLlib's PettingZoo wrapper, every robot rewarded the team's mean cost in the step."""

    def __init__(self, env_config: dict[str, Any]) -> None:
        super().__init__(regret_search_v0.parallel_env(**env_config))
        self.scale = reward_scale(self.par_env.config)

    def step(self, action_dict: dict[str, Any]) -> Any:  # noqa: D102
        obs, rewards, terminateds, truncateds, infos = super().step(action_dict)
        if rewards:  # the robots acting in this step
            values = [float(r) for r in rewards.values()]
            team = shape_rewards(values, len(values), team=True, scale=self.scale)
            rewards = {a: float(r) for a, r in zip(rewards, team, strict=True)}
        return obs, rewards, terminateds, truncateds, infos


def main(argv: list[str] | None = None) -> int:
    """Train, save, evaluate on paired seeds, print the table."""
    args = parse_args(argv)
    out = args.out.resolve()
    start = time.perf_counter()

    # 1. A local Ray.
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)

    # 2. The environment, registered by name for the env runners.
    env_config = {"scenario": args.scenario, "station": args.station}
    register_env("regret_search_v0", TeamRewardEnv)
    n_robots = regret_search_v0.parallel_env(args.scenario).config.n_robots

    # 3. One shared RLModule for every robot; PPO (hyper-parameters of regret-search train).
    config = (
        PPOConfig()
        .environment("regret_search_v0", env_config=env_config)
        .multi_agent(
            policies={RLLIB_POLICY_ID},
            policy_mapping_fn=lambda agent_id, episode, **kwargs: RLLIB_POLICY_ID,
        )
        .rl_module(
            rl_module_spec=MultiRLModuleSpec(rl_module_specs={RLLIB_POLICY_ID: RLModuleSpec()})
        )
        .env_runners(num_env_runners=0)  # the driver samples
        .training(
            train_batch_size_per_learner=args.train_batch_size,
            minibatch_size=min(512, args.train_batch_size),
            num_epochs=5,
            gamma=0.999,
            lambda_=0.98,
            lr=1e-3,
            entropy_coeff=0.01,
        )
        .debugging(seed=TRAIN_SEED_OFFSET + args.seed)  # never a seed the evaluation plays
    )
    algo = config.build_algo()

    # 4. Train in whole iterations; checkpoint; the policy network in the safe format.
    done, iteration = 0, 0
    try:
        while iteration == 0 or done < args.timesteps:
            result = algo.train()
            iteration += 1
            done = n_robots * int(result.get("num_env_steps_sampled_lifetime", 0))
            ret = result.get("env_runners", {}).get("episode_return_mean")
            print(f"iteration {iteration}: {done:,} robot-steps, episode return {ret}")
        checkpoint = out / "checkpoint"
        algo.save_to_path(str(checkpoint))
    finally:
        algo.stop()
        ray.shutdown()
    meta = policy_metadata(
        backend="rllib",
        algo="ppo",
        env=regret_search_v0.parallel_env(args.scenario, station=args.station),
        scenario=args.scenario,
        station=args.station,
        ordering="paper",
        regret_preset=None,
        reward="team",  # the credit, under its old key
        timesteps=done,
        seed=args.seed,
        seconds=time.perf_counter() - start,
        hyper={"train_batch_size": args.train_batch_size, "iterations": iteration},
        command=shlex.join(
            ["python", "baselines/ppo_rllib.py", *(sys.argv[1:] if argv is None else argv)]
        ),
    )
    # The signal it learned: the mission cost, every robot credited the team's mean.
    meta |= {"credit": "team", "workload_weight": None, "training_signal": "mission cost"}
    module_dir = checkpoint / "learner_group" / "learner" / "rl_module" / RLLIB_POLICY_ID
    layers, output, source = rllib_layers(RLModule.from_checkpoint(module_dir))
    write_policy(out, layers, output, meta, source=source)
    print(f"policy written to {out} (play it with --team learned:{out})")

    # 5. Evaluation on paired seeds: every team plays the same worlds.
    teams = {"ppo (this run)": f"learned:{out}", "ev": "ev", "regret": "regret"}
    print(paired_cost_table(args.scenario, teams, args.eval_seeds))
    return 0


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except ValueError as err:  # a bad option: one line naming it, no traceback
        raise SystemExit(f"{Path(__file__).name}: error: {err}") from None
