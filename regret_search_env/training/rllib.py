"""``regret-search train --backend rllib``: shared-policy multi-agent PPO with RLlib.

Read it top to bottom; :func:`train_rllib` is the whole recipe:

1. Ray: a local Ray, or the existing cluster at ``ray_address`` (``ray start --head`` on
   one machine, ``ray start --address HEAD:6379`` on the others; every node needs this
   package installed);
2. the environment: the library's ``ParallelEnv`` through RLlib's PettingZoo wrapper
   (``ParallelPettingZooEnv``), registered under a name so that every env runner builds
   its own copy. As in :mod:`regret_search_env.training.sb3` the signal is the mission cost
   (scaled by ``1 / |c_w|``) or, with ``workload_weight=lambda``, ``found - lambda *
   workload`` from the multi-objective environment; ``credit="team"`` gives every robot
   the team's mean reward in the step, ``"own"`` its own (both written once in
   :mod:`regret_search_env.training.common`);
3. one RLModule, ``"shared"``, that every robot maps to (parameter sharing), PPO on
   ``num_env_runners`` env runners (0: sample in the driver);
4. train until ``timesteps`` robot-steps (whole iterations: RLlib stops at the first
   that reaches it), checkpointing every ``checkpoint_every`` iterations and at the end
   into ``out/checkpoint`` (RLlib's own files, to resume from; the loader ignores them);
   the policy network is written in the project's safe format, ``policy.npz`` and
   ``metadata.json``, which
   :meth:`regret_search_env.agents.learned.LearnedAgent.load` reads back without torch or
   Ray.

Every option is checked before Ray starts (:func:`check_options`); an ``out`` that already
holds a policy is refused unless ``overwrite``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from regret_search_env.training.common import (
    MAX_ENV_RUNNERS,
    TRAIN_SEED_OFFSET,
    check_common,
    check_finite,
    check_out,
    clear_out,
    cpu_count,
    opt,
    require,
    resolve_credit,
    shape_rewards,
    signal_name,
    signal_scale,
    training_env,
)

_EXTRA = "pip install 'regret-search-env[rl,ray]'"
require(("torch", "ray", "ray.rllib"), "regret-search train --backend rllib", _EXTRA)

import ray  # noqa: E402
import torch  # noqa: E402
from ray.rllib.algorithms.ppo import PPOConfig  # noqa: E402
from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec  # noqa: E402
from ray.rllib.core.rl_module.rl_module import RLModule, RLModuleSpec  # noqa: E402
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv  # noqa: E402
from ray.tune.registry import register_env  # noqa: E402

from regret_search_env._validation import check_int, fail  # noqa: E402
from regret_search_env.agents.learned import (  # noqa: E402
    RLLIB_CHECKPOINT_DIR,
    RLLIB_POLICY_ID,
    policy_metadata,
    rllib_layers,
    write_policy,
)
from regret_search_env.regret_search_v0 import parallel_env  # noqa: E402

ENV_NAME = "regret_search_v0"


class TeamRewardPettingZooEnv(ParallelPettingZooEnv):
    """RLlib's PettingZoo wrapper: every robot rewarded the team's mean signal (or its own).

    ``env_config`` holds the arguments of
    :func:`~regret_search_env.training.common.training_env` and ``credit``.
    """

    def __init__(self, env_config: dict[str, Any]) -> None:
        cfg = dict(env_config)
        self.team = cfg.pop("credit", "team") == "team"
        super().__init__(training_env(**cfg))
        self.scale = signal_scale(self.par_env.config, cfg.get("workload_weight"))

    def step(self, action_dict: dict[str, Any]) -> Any:  # noqa: D102
        obs, rewards, terminateds, truncateds, infos = super().step(action_dict)
        if rewards:  # the robots acting in this step, one copy of the environment
            values = [float(r) for r in rewards.values()]
            shaped = shape_rewards(values, len(values), team=self.team, scale=self.scale)
            rewards = {a: float(r) for a, r in zip(rewards, shaped, strict=True)}
        return obs, rewards, terminateds, truncateds, infos


def train_rllib(
    scenario: str = "high_accuracy_low_cost",
    station: str = "regret",
    timesteps: int = 500_000,
    seed: int = 0,
    out: str | Path = "runs/rllib",
    *,
    ray_address: str | None = None,
    num_env_runners: int = 0,
    credit: str = "team",
    workload_weight: float | None = None,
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
    log: Callable[[str], Any] | None = print,
    overwrite: bool = False,
    reward: str | None = None,
) -> Path:
    """Train one RLlib PPO policy shared by every robot; return the ``out`` directory.

    Args:
        scenario: A scenario name.
        station: The station's model during training (recorded; the learned team's station).
        timesteps: Robot-steps of experience to collect, at least 1 (whole iterations:
            training stops after the first that reaches it).
        seed: Seed of RLlib and of the training worlds.
        out: Directory for ``policy.npz``, ``metadata.json`` and ``checkpoint/``; one that
            already holds a policy is refused unless ``overwrite``.
        ray_address: An existing Ray cluster (``"auto"`` or ``HOST:PORT``); ``None`` starts
            a local Ray.
        num_env_runners: Remote env runners sampling in parallel (0: the driver samples).
        credit: Whose reward a robot learns from, ``"team"`` or ``"own"`` (see the module
            docstring).
        workload_weight: ``None`` (the mission cost) or ``lambda >= 0`` (``found - lambda *
            workload``, the workload being the human's services).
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
        overwrite: Replace a policy already in ``out``.
        reward: Deprecated, the old name of ``credit`` (a ``FutureWarning``; removed in the
            next release).
    """
    credit = resolve_credit(credit, reward)
    check_options(
        scenario=scenario,
        station=station,
        timesteps=timesteps,
        seed=seed,
        out=out,
        ray_address=ray_address,
        num_env_runners=num_env_runners,
        credit=credit,
        workload_weight=workload_weight,
        ordering=ordering,
        regret_preset=regret_preset,
        train_batch_size=train_batch_size,
        minibatch_size=minibatch_size,
        num_epochs=num_epochs,
        gamma=gamma,
        lambda_=lambda_,
        lr=lr,
        entropy_coeff=entropy_coeff,
        checkpoint_every=checkpoint_every,
        num_cpus=num_cpus,
        torch_threads=torch_threads,
        overwrite=overwrite,
    )
    out = check_out(out, overwrite).resolve()
    n_robots = parallel_env(scenario).config.n_robots  # every robot acts at every env step
    if log is not None:
        log(
            f"training whole iterations of about {train_batch_size * n_robots:,} robot-steps "
            f"({train_batch_size:,} env steps of {n_robots} robots) until {timesteps:,}"
        )
    clear_out(out)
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
        "workload_weight": workload_weight,
        "credit": credit,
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
            reward=credit,  # the credit under its old key, for one release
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
        meta["timesteps_requested"] = timesteps
        meta["credit"] = credit
        meta["workload_weight"] = workload_weight
        meta["training_signal"] = signal_name(workload_weight)
        meta["config"] = probe.config.to_dict()  # the accounting it learned
        # The policy network, read back from the checkpoint just written (our own file).
        module_dir = checkpoint / "learner_group" / "learner" / "rl_module" / RLLIB_POLICY_ID
        layers, output, source = rllib_layers(RLModule.from_checkpoint(module_dir))
        write_policy(out, layers, output, meta, source=source)
    finally:
        algo.stop()
        if started:
            ray.shutdown()
    return out


def check_options(
    *,
    scenario: Any,
    station: Any,
    timesteps: Any,
    seed: Any,
    out: Any,
    ray_address: Any,
    num_env_runners: Any,
    credit: Any,
    workload_weight: Any,
    ordering: Any,
    regret_preset: Any,
    train_batch_size: Any,
    minibatch_size: Any,
    num_epochs: Any,
    gamma: Any,
    lambda_: Any,
    lr: Any,
    entropy_coeff: Any,
    checkpoint_every: Any,
    num_cpus: Any,
    torch_threads: Any,
    overwrite: Any,
) -> None:
    """Check every option of :func:`train_rllib` (the library's ``ValueError`` if one is bad).

    On a local Ray (no ``ray_address``) the env runners must fit its CPUs, one each, or
    RLlib would wait for them forever.
    """
    check_common(
        scenario=scenario,
        station=station,
        timesteps=timesteps,
        seed=seed,
        credit=credit,
        workload_weight=workload_weight,
        ordering=ordering,
        regret_preset=regret_preset,
        out=out,
        overwrite=overwrite,
        torch_threads=torch_threads,
    )
    if ray_address is not None and (not isinstance(ray_address, str) or not ray_address):
        raise fail(opt("ray_address"), ray_address, "'auto' or HOST:PORT of a Ray cluster")
    if num_cpus is not None:
        check_int("num_cpus", num_cpus, low=1, high=cpu_count())
    local = num_cpus if num_cpus is not None else cpu_count()
    high = MAX_ENV_RUNNERS if ray_address is not None else local
    check_int(opt("num_env_runners"), num_env_runners, low=0, high=high)
    check_int("train_batch_size", train_batch_size, low=1, high=10_000_000)
    check_int("minibatch_size", minibatch_size, low=1, high=train_batch_size)
    check_int("num_epochs", num_epochs, low=1, high=1_000)
    check_finite("gamma", gamma, 0.0, 1.0, low_open=True)
    check_finite("lambda_", lambda_, 0.0, 1.0)
    check_finite("lr", lr, 0.0, 1.0, low_open=True)
    check_finite("entropy_coeff", entropy_coeff, 0.0, 10.0)
    check_int(opt("checkpoint_every"), checkpoint_every, low=0)
