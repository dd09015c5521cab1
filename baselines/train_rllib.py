"""``regret-search train --backend rllib``: shared-policy multi-agent PPO with RLlib.

Read it top to bottom; :func:`train_rllib` is the whole recipe:

1. Ray: a local Ray, or the existing cluster at ``ray_address`` (``ray start --head`` on
   one machine, ``ray start --address HEAD:6379`` on the others; every node needs this
   package installed);
2. the environment: the library's ``ParallelEnv`` through RLlib's PettingZoo wrapper
   (``ParallelPettingZooEnv``), registered under a name so that every env runner builds
   its own copy. As in :mod:`baselines.train`, ``reward="team"`` gives every robot the
   team's mean cost in the step, ``"own"`` the environment's reward; both scaled by
   ``1 / |c_w|``;
3. one RLModule, ``"shared"``, that every robot maps to (parameter sharing), PPO on
   ``num_env_runners`` env runners (0: sample in the driver);
4. train until ``timesteps`` robot-steps, checkpointing every ``checkpoint_every``
   iterations and at the end into ``out/checkpoint``, beside ``metadata.json``, which
   :meth:`regret_search_env.agents.learned.LearnedAgent.load` reads back.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import ray
import torch
from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
from ray.rllib.core.rl_module.rl_module import RLModuleSpec
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
from ray.tune.registry import register_env

from baselines.cli import train_command_line
from regret_search_env.agents.learned import (
    RLLIB_CHECKPOINT_DIR,
    RLLIB_POLICY_ID,
    policy_metadata,
)
from regret_search_env.regret_search_v0 import parallel_env

ENV_NAME = "regret_search_v0"
#: Training worlds start at this seed (as in :mod:`baselines.train`), far from bench seeds.
TRAIN_SEED_OFFSET = 1_000_000


class TeamRewardPettingZooEnv(ParallelPettingZooEnv):
    """RLlib's PettingZoo wrapper, with every robot rewarded the team's mean cost (or its own)."""

    def __init__(self, env_config: dict[str, Any]) -> None:
        cfg = dict(env_config)
        self.team = cfg.pop("reward", "team") == "team"
        super().__init__(parallel_env(**cfg))
        self.scale = 1.0 / abs(self.par_env.config.c_wrong)

    def step(self, action_dict: dict[str, Any]) -> Any:  # noqa: D102
        obs, rewards, terminateds, truncateds, infos = super().step(action_dict)
        if self.team and rewards:
            mean = sum(rewards.values()) / len(rewards)
            rewards = dict.fromkeys(rewards, mean)
        return obs, {a: r * self.scale for a, r in rewards.items()}, terminateds, truncateds, infos


def train_rllib(
    scenario: str = "high_accuracy_low_cost",
    station: str = "regret",
    timesteps: int = 500_000,
    seed: int = 0,
    out: str | Path = "runs/rllib",
    *,
    ray_address: str | None = None,
    num_env_runners: int = 0,
    reward: str = "team",
    ordering: str = "paper",
    regret_preset: str | None = None,
    train_batch_size: int = 2000,
    minibatch_size: int = 512,
    num_epochs: int = 5,
    gamma: float = 0.999,
    lambda_: float = 0.98,
    lr: float = 1e-3,
    entropy_coeff: float = 0.01,
    checkpoint_every: int = 10,
    num_cpus: int | None = None,
    torch_threads: int = 1,
    command: str | None = None,
    log: Any = print,
) -> Path:
    """Train one RLlib PPO policy shared by every robot; return the ``out`` directory.

    Args:
        scenario: A scenario name.
        station: The station's model during training (recorded; the learned team's station).
        timesteps: Robot-steps of experience to collect (at least one iteration runs).
        seed: Seed of RLlib and of the training worlds.
        out: Directory for ``checkpoint/`` and ``metadata.json``.
        ray_address: An existing Ray cluster (``"auto"`` or ``HOST:PORT``); ``None`` starts
            a local Ray.
        num_env_runners: Remote env runners sampling in parallel (0: the driver samples).
        reward: ``"team"`` or ``"own"`` (see the module docstring).
        ordering: The station's ordering.
        regret_preset: The preset of a ``"regret"`` station.
        train_batch_size: Env steps per training iteration (RLlib's unit; each env step is
            ``R`` robot-steps, all of them trained on).
        minibatch_size: SGD minibatch.
        num_epochs: SGD passes over each batch.
        gamma: Discount.
        lambda_: GAE lambda.
        lr: Learning rate.
        entropy_coeff: Entropy bonus.
        checkpoint_every: Iterations between checkpoints (0: only at the end).
        num_cpus: CPUs of a local Ray (``None``: the machine's).
        torch_threads: ``torch.set_num_threads`` in this process (its env runner and learner);
            more threads than free cores make every small forward pass wait for the others.
        command: The command line recorded in the metadata.
        log: Where progress lines go (``None``: nowhere).
    """
    if reward not in ("team", "own"):
        raise ValueError(f"reward = {reward!r}: expected 'team' or 'own'")
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    torch.set_num_threads(torch_threads)

    # 1. Ray: local, or an existing cluster.
    started = not ray.is_initialized()
    if started:
        if ray_address is None:
            ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=ray_address, log_to_driver=False)

    # 2. The environment, registered for the env runners.
    env_config = {
        "scenario": scenario,
        "station": station,
        "ordering": ordering,
        "regret_preset": regret_preset,
        "reward": reward,
    }
    register_env(ENV_NAME, TeamRewardPettingZooEnv)

    # 3. One shared RLModule for every robot; PPO.
    config = (
        PPOConfig()
        .environment(ENV_NAME, env_config=env_config)
        .multi_agent(
            policies={RLLIB_POLICY_ID},
            policy_mapping_fn=lambda agent_id, episode, **kwargs: RLLIB_POLICY_ID,
        )
        .rl_module(
            rl_module_spec=MultiRLModuleSpec(rl_module_specs={RLLIB_POLICY_ID: RLModuleSpec()})
        )
        .env_runners(num_env_runners=num_env_runners)
        .training(
            train_batch_size_per_learner=train_batch_size,
            minibatch_size=minibatch_size,
            num_epochs=num_epochs,
            gamma=gamma,
            lambda_=lambda_,
            lr=lr,
            entropy_coeff=entropy_coeff,
        )
        .debugging(seed=TRAIN_SEED_OFFSET + seed)
    )
    algo = config.build_algo()

    # 4. Train and checkpoint.
    checkpoint = out / RLLIB_CHECKPOINT_DIR
    n_robots = parallel_env(scenario).config.n_robots  # every robot acts at every env step
    done, iteration = 0, 0
    try:
        while iteration == 0 or done < timesteps:
            result = algo.train()
            iteration += 1
            before, done = done, n_robots * int(result.get("num_env_steps_sampled_lifetime", 0))
            if done == before:
                raise RuntimeError(
                    f"iteration {iteration} sampled nothing: the env runners returned no "
                    "samples in time (are they starting on the cluster? is a smaller "
                    "train_batch_size or more --num-env-runners needed?)"
                )
            if log is not None:
                ret = result.get("env_runners", {}).get("episode_return_mean")
                log(f"iteration {iteration}: {done:,} robot-steps, episode return {ret}")
            if checkpoint_every and iteration % checkpoint_every == 0:
                algo.save_to_path(str(checkpoint))
        algo.save_to_path(str(checkpoint))
        probe = parallel_env(scenario, station=station, ordering=ordering)
        meta = policy_metadata(
            backend="rllib",
            algo="ppo",
            env=probe,
            scenario=scenario,
            station=station,
            ordering=ordering,
            regret_preset=regret_preset,
            reward=reward,
            timesteps=done,
            seed=seed,
            seconds=time.perf_counter() - start,
            hyper={
                "train_batch_size": train_batch_size,
                "minibatch_size": minibatch_size,
                "num_epochs": num_epochs,
                "gamma": gamma,
                "lambda": lambda_,
                "lr": lr,
                "entropy_coeff": entropy_coeff,
                "num_env_runners": num_env_runners,
                "iterations": iteration,
            },
            command=command,
        )
        (out / "metadata.json").write_text(json.dumps(meta, indent=2) + "\n")
    finally:
        algo.stop()
        if started:
            ray.shutdown()
    return out


def cli_main(args: Any, console: Any) -> int:
    """``regret-search train --backend rllib``: train, then say where the checkpoint went."""
    if args.algo != "ppo":
        raise ValueError(f"--algo {args.algo!r}: the rllib backend trains ppo only")
    out = train_rllib(
        args.scenario,
        args.station,
        args.timesteps,
        args.seed,
        args.out,
        ray_address=args.ray_address,
        num_env_runners=args.num_env_runners,
        reward=args.reward,
        ordering=args.ordering,
        regret_preset=args.regret_preset,
        checkpoint_every=args.checkpoint_every,
        log=lambda line: console.print(line, markup=False, highlight=False),
        command=command_line(args),
    )
    meta = json.loads((out / "metadata.json").read_text())
    console.print(
        f"rllib ppo trained for {meta['timesteps']:,} robot-steps in "
        f"{meta['training_seconds']:.0f} s: {out / RLLIB_CHECKPOINT_DIR} "
        f"(use --team learned:{out})"
    )
    return 0


#: Options :func:`command_line` always writes out, defaults or not.
COMMAND_OPTIONS = ("backend", "scenario", "station", "timesteps", "seed")


def command_line(args: Any) -> str:
    """The ``regret-search train --backend rllib`` command of ``args``."""
    return train_command_line(args, always=COMMAND_OPTIONS)
