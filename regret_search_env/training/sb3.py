"""``regret-search train``: one policy shared by all robots, trained with Stable-Baselines3.

Read it top to bottom like a CleanRL script; :func:`train` is the whole recipe:

1. the environment: each robot is one slot of a vector env of ``n_envs`` copies, so every
   robot's experience trains the one shared policy. By default the copies are the
   episodes of the batched simulator
   (:class:`~regret_search_env.training.slots.RobotSlots`, one compiled step per vector
   step); with ``engine="supersuit"`` SuperSuit
   turns the library's PettingZoo ``ParallelEnv`` into slots
   (``pettingzoo_env_to_vec_env_v1``) and stacks copies of it (``concat_vec_envs_v1``,
   in ``num_cpus`` processes). Both give the same experience, bit for bit;
2. the learning signal, two separate choices written once in
   :mod:`regret_search_env.training.common`. What a robot's reward is: by default the
   environment's own, each robot's cost, which sums to the mission cost, scaled by
   ``1 / |c_w|``; with ``workload_weight=lambda`` the trade-off ``found - lambda *
   workload`` (objects found minus lambda times the human's services), read from the
   multi-objective environment's reward vector (``training_env``, ``TradeoffRewards``).
   Whose reward a robot learns from (``credit``): a robot that declares "present" brings
   the end of the episode nearer for the whole team (the team stops at ``K`` declared
   cells), a saving it shares with nine others while it alone pays for a false alarm;
   trained on its own cost, the shared PPO policy learns to ask the human on every
   reading, the ``always`` team's cost. ``credit="team"`` (the default) gives every robot
   the team's mean reward in the step, the usual signal for a cooperative team;
   ``credit="own"`` trains on each robot's own. The environment itself is untouched;
3. the model (``PPO`` or ``DQN``, an ``MlpPolicy``) and ``learn`` with a progress bar,
   periodic checkpoints and, if asked, TensorBoard logs;
4. the policy in the project's safe format in ``out``: ``policy.npz`` (the policy
   network's weights) and ``metadata.json`` (scenario, station, observation layout, action
   space, the network's layers, library versions, training time, the command), which
   :meth:`regret_search_env.agents.learned.LearnedAgent.load` reads back without torch;
   beside them SB3's own ``model.zip`` (and ``checkpoints/``), to resume training from,
   which the loader ignores.

Every option is checked before any work (:func:`check_options`); an ``out`` that already
holds a policy is refused unless ``overwrite``. PPO collects whole rollouts of
``n_steps`` steps of every robot slot, so ``timesteps`` is rounded up to a whole number
of them (:func:`planned_timesteps`; the CLI says so when it rounds) and the progress bar
counts to that number.

Training worlds come from seeds ``TRAIN_SEED_OFFSET + seed + i`` (one per env copy), far
from the seeds ``0, 1, ...`` that ``bench`` evaluates on.
"""

from __future__ import annotations

import inspect
import math
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from regret_search_env.training.common import (
    MAX_N_ENVS,
    TRAIN_SEED_OFFSET,
    check_common,
    check_out,
    check_progress_bar,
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

require(("stable_baselines3", "supersuit", "torch"), "regret-search train (Stable-Baselines3)")

import numpy as np  # noqa: E402
import stable_baselines3 as sb3  # noqa: E402
import supersuit as ss  # noqa: E402
import torch  # noqa: E402
from stable_baselines3.common.callbacks import CheckpointCallback  # noqa: E402
from stable_baselines3.common.utils import set_random_seed  # noqa: E402
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecMonitor  # noqa: E402

from regret_search_env._validation import check_choice, check_int, fail  # noqa: E402
from regret_search_env.agents.learned import (  # noqa: E402
    SB3_MODEL_FILE,
    policy_metadata,
    sb3_layers,
    write_policy,
)
from regret_search_env.training.conditioned import conditioned_metadata  # noqa: E402
from regret_search_env.training.slots import RobotSlots, check_range  # noqa: E402
from regret_search_env.vector import VectorSearch  # noqa: E402

#: What steps the environment copies (``engine`` of :func:`train`).
ENGINES = ("vector", "supersuit")
#: Hyper-parameters used unless overridden (``hyper`` of :func:`train`).
#: The team's saving from a declaration arrives when the episode ends, tens of steps later:
#: hence ``gamma`` and ``gae_lambda`` near 1 (with ``gae_lambda = 0.9`` PPO first learned to
#: ask the human on most "present" readings, the immediate-cost choice, and a worse incurred cost
#: than "never"). The shipped policies override three of them (``gamma=0.999``,
#: ``gae_lambda=1.0``, ``n_steps=1024``, 4,000,000 robot-steps: the best analytic team in both
#: paper scenarios; these defaults reached -5140 in ``high_accuracy_low_cost``, 1402 behind
#: ``always``; regret_search_env/policies/README.md). The defaults stay small so that short
#: trainings (tests, ``--quick``) run whole rollouts of 256 steps.
PPO_DEFAULTS: dict[str, Any] = {
    "learning_rate": 1e-3,
    "n_steps": 256,
    "batch_size": 512,
    "n_epochs": 5,
    "gamma": 0.999,
    "gae_lambda": 0.98,
    "ent_coef": 0.01,
    "clip_range": 0.2,
}
#: Measured at 2,000,000 robot-steps, station ``ev``, 30 paired evaluation seeds (the table in
#: docs/guide/learned.md, "DQN"): against the shipped PPO, mission cost DQN - PPO -373
#: [-416, -329] (training seed 0) and -1 [-2, +1] (seed 1) in ``high_accuracy_low_cost``,
#: -29 [-59, +2] and -136 [-184, -88] in ``low_accuracy_high_cost``. Each single change tried
#: (``target_update_interval=20000``, ``learning_rate=3e-4``, ``gradient_steps=4``,
#: ``exploration_fraction=0.1`` with ``exploration_final_eps=0.01``) cost 350-700 more.
DQN_DEFAULTS: dict[str, Any] = {
    "learning_rate": 1e-3,
    "buffer_size": 100_000,
    "learning_starts": 1_000,
    "batch_size": 256,
    "gamma": 0.999,
    "train_freq": 4,
    "target_update_interval": 2_000,
    "exploration_fraction": 0.3,
    "exploration_final_eps": 0.02,
}


class TeamReward(VecEnvWrapper):
    """Give every robot the team's mean reward in the step (``team=True``) or its own; scale.

    SuperSuit's slots are env-major: robots ``0..R-1`` of copy 0, then of copy 1, ...
    """

    def __init__(self, venv: VecEnv, n_robots: int, team: bool, scale: float) -> None:
        super().__init__(venv)
        self.n_robots, self.team, self.scale = n_robots, team, scale

    def reset(self) -> Any:  # noqa: D102
        return self.venv.reset()

    def step_wait(self) -> Any:  # noqa: D102
        obs, rewards, dones, infos = self.venv.step_wait()
        rewards = np.asarray(rewards, dtype=np.float32)
        rewards = shape_rewards(rewards, self.n_robots, team=self.team, scale=self.scale)
        return obs, rewards.astype(np.float32), dones, infos


def planned_timesteps(algo: str, timesteps: int, slots: int, params: dict[str, Any]) -> int:
    """The robot-steps SB3 will train for ``timesteps``: whole rollouts (PPO) or env steps.

    PPO collects ``n_steps`` steps of all ``slots`` robot slots before each update and
    stops after the first update that reaches ``timesteps``; DQN steps all slots at once.
    """
    chunk = int(params["n_steps"]) * slots if algo == "ppo" else slots
    return math.ceil(timesteps / chunk) * chunk


def check_options(
    algo: Any,
    scenario: Any,
    station: Any,
    timesteps: Any,
    seed: Any,
    out: Any,
    *,
    n_envs: Any,
    num_cpus: Any,
    credit: Any,
    workload_weight: Any,
    ordering: Any,
    regret_preset: Any,
    checkpoint_freq: Any,
    progress_bar: Any,
    torch_threads: Any,
    hyper: Any,
    overwrite: Any,
) -> dict[str, Any]:
    """Check every option of :func:`train`; return the hyper-parameters it will use."""
    check_choice(opt("algo"), algo, ("ppo", "dqn"))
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
    check_int(opt("n_envs"), n_envs, low=1, high=MAX_N_ENVS)
    check_int(opt("num_cpus"), num_cpus, low=0, high=min(cpu_count(), n_envs))
    check_int(opt("checkpoint_freq"), checkpoint_freq, low=0)
    check_progress_bar(progress_bar)
    model_cls = sb3.PPO if algo == "ppo" else sb3.DQN
    accepted = set(inspect.signature(model_cls.__init__).parameters) - {
        "self", "policy", "env", "tensorboard_log", "device", "verbose", "_init_setup_model",
    }  # fmt: skip
    if hyper is not None and not isinstance(hyper, dict):
        raise fail("hyper", hyper, "a dict of hyper-parameters")
    unknown = sorted(set(hyper or {}) - accepted)
    if unknown:
        raise fail("hyper", unknown, f"keyword arguments of {model_cls.__name__}")
    params = {**(PPO_DEFAULTS if algo == "ppo" else DQN_DEFAULTS), **(hyper or {})}
    if algo == "ppo":
        check_int("hyper['n_steps']", params["n_steps"], low=1)
    return params


def train(
    algo: str = "ppo",
    scenario: str = "high_accuracy_low_cost",
    station: str = "regret",
    timesteps: int = 500_000,
    seed: int = 0,
    out: str | Path = "runs/ppo",
    *,
    n_envs: int = 8,
    num_cpus: int = 0,
    credit: str = "team",
    workload_weight: float | None = None,
    ordering: str = "paper",
    regret_preset: str | None = None,
    checkpoint_freq: int = 100_000,
    tensorboard: str | Path | None = None,
    progress_bar: bool = True,
    torch_threads: int = 1,
    hyper: dict[str, Any] | None = None,
    command: str | None = None,
    overwrite: bool = False,
    log: Callable[[str], Any] | None = None,
    reward: str | None = None,
    engine: str = "vector",
    weight_range: tuple[float, float] | None = None,
) -> Any:
    """Train one shared policy for every robot of ``scenario``; return the SB3 model.

    ``out`` receives ``policy.npz`` and ``metadata.json`` (the policy, in the safe format),
    SB3's ``model.zip`` and ``checkpoints/``.

    Args:
        algo: ``"ppo"`` or ``"dqn"``.
        scenario: A scenario name.
        station: The station's model during training (``"regret"`` or ``"ev"``); it is
            recorded and becomes the station of the learned team.
        timesteps: Robot-steps of experience (each env step of ``R`` robots counts ``R``),
            at least 1; rounded up to whole PPO rollouts (:func:`planned_timesteps`).
        seed: Seed of the network, the sampling and the training worlds.
        out: Directory for the policy; one that already holds a policy is refused unless
            ``overwrite``.
        n_envs: Environment copies (each gives ``R`` slots of the vector env), 1 to 1024.
        num_cpus: Processes stepping the copies (0: in this process), at most the CPUs
            and ``n_envs``.
        credit: Whose reward a robot learns from: ``"team"`` (every robot gets the team's
            mean reward in the step) or ``"own"``.
        workload_weight: ``None`` (train on the mission cost, the environment's rewards) or
            ``lambda >= 0``: train on ``found - lambda * workload``, the workload being the
            human's services (:func:`~regret_search_env.training.common.tradeoff_rewards`).
        ordering: The station's ordering.
        regret_preset: The preset of a ``"regret"`` station.
        checkpoint_freq: Robot-steps between checkpoints (0: none).
        tensorboard: A directory for TensorBoard logs (needs the ``tensorboard`` package).
        progress_bar: Show SB3's progress bar (needs tqdm and rich: the ``rl`` extra).
        torch_threads: ``torch.set_num_threads`` for the updates.
        hyper: Overrides of :data:`PPO_DEFAULTS` / :data:`DQN_DEFAULTS`.
        command: The command line recorded in the metadata.
        overwrite: Replace a policy already in ``out`` (what an earlier run wrote there is
            removed first).
        log: Where a note on the rounding of ``timesteps`` goes (``None``: nowhere).
        reward: Deprecated, the old name of ``credit`` (a ``FutureWarning``; removed in the
            next release).
        engine: What steps the ``n_envs`` copies: ``"vector"`` (the batched simulator,
            :class:`~regret_search_env.training.slots.RobotSlots`, in this process) or
            ``"supersuit"`` (SuperSuit's copies of the PettingZoo env, in ``num_cpus``
            processes). Both give the same experience, so the same policy.
        weight_range: ``(lo, hi)``, ``0 <= lo < hi``, instead of ``workload_weight``: train
            one weight-conditioned policy (``engine="vector"`` only). Each episode draws its
            ``lambda`` uniformly in the range, rewards ``found - lambda * services``, and
            the observations carry one more entry,
            :data:`~regret_search_env.training.slots.WEIGHT_FIELD`. The policy written into
            ``out`` records the range and the entry (``metadata.json``: ``conditioned``);
            it needs the weight, so it is not played as it is:
            :func:`~regret_search_env.training.conditioned.fold_weight` writes the policy of
            one weight, in the environment's layout, from it.
    """
    credit = resolve_credit(credit, reward)
    params = check_options(
        algo,
        scenario,
        station,
        timesteps,
        seed,
        out,
        n_envs=n_envs,
        num_cpus=num_cpus,
        credit=credit,
        workload_weight=workload_weight,
        ordering=ordering,
        regret_preset=regret_preset,
        checkpoint_freq=checkpoint_freq,
        progress_bar=progress_bar,
        torch_threads=torch_threads,
        hyper=hyper,
        overwrite=overwrite,
    )
    check_choice(opt("engine"), engine, ENGINES)
    if weight_range is not None:
        weight_range = check_range(weight_range)
        if workload_weight is not None:
            raise fail(
                opt("workload_weight"),
                workload_weight,
                "None with weight_range (each episode draws its weight in the range)",
            )
        if engine != "vector":
            raise fail(opt("engine"), engine, "'vector' with weight_range (the batch draws them)")
    if engine == "vector" and num_cpus:
        raise fail(opt("num_cpus"), num_cpus, "0 with --engine vector (the batch steps here)")
    if tensorboard is not None:
        require(("tensorboard",), "--tensorboard", "pip install tensorboard")
    out = check_out(out, overwrite)
    env = training_env(
        scenario,
        station=station,
        ordering=ordering,
        regret_preset=regret_preset,
        workload_weight=workload_weight if weight_range is None else weight_range[0],
    )
    n_robots = env.config.n_robots
    total = planned_timesteps(algo, timesteps, n_envs * n_robots, params)
    if total != timesteps and log is not None:
        unit = (
            f"whole PPO rollouts of {params['n_steps']} steps x {n_envs * n_robots} robot "
            f"slots = {params['n_steps'] * n_envs * n_robots:,} robot-steps"
            if algo == "ppo"
            else f"whole steps of {n_envs * n_robots} robot slots"
        )
        log(f"training {total:,} robot-steps: --timesteps {timesteps:,} rounded up to {unit}")
    clear_out(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    torch.set_num_threads(torch_threads)
    set_random_seed(seed)

    # 1. The environment: every robot is one slot of an SB3 vector env, copy i drawing its
    #    worlds from seed + i: the batched simulator's episodes in one compiled step, or
    #    SuperSuit's copies of the PettingZoo env (the same experience, bit for bit).
    if engine == "vector":
        base = getattr(env, "unwrapped", env)
        venv = RobotSlots(
            VectorSearch(base, n_envs), workload_weight=workload_weight, weight_range=weight_range
        )
        venv.seed(TRAIN_SEED_OFFSET + seed)
        venv.reset()
    else:
        venv = ss.pettingzoo_env_to_vec_env_v1(env)
        venv = ss.concat_vec_envs_v1(
            venv, n_envs, num_cpus=num_cpus, base_class="stable_baselines3"
        )
        venv.venv.reset(seed=TRAIN_SEED_OFFSET + seed)
    with warnings.catch_warnings():
        # SuperSuit's SB3 wrapper cannot report render_mode to SB3, which warns and uses None.
        warnings.filterwarnings("ignore", "The `render_mode` attribute", UserWarning)
        venv = VecMonitor(venv)  # episode statistics (each robot's own cost) for the logs

        # 2. The learning signal: the team's reward (or the robot's own), scaled.
        scale = signal_scale(env.config, workload_weight if weight_range is None else 0.0)
        venv = TeamReward(venv, n_robots, team=credit == "team", scale=scale)

    # 3. The model, and learning with checkpoints and a progress bar.
    model_cls = sb3.PPO if algo == "ppo" else sb3.DQN
    model = model_cls(
        "MlpPolicy",
        venv,
        **params,
        tensorboard_log=None if tensorboard is None else str(tensorboard),
        device="cpu",
        verbose=0,
    )
    # DQN explores with action_space.sample(): seeded here, so that its training is
    # reproducible too (set_random_seed does not reach the space's own generator).
    model.action_space.seed(seed)
    callbacks = []
    if checkpoint_freq > 0:
        callbacks.append(
            CheckpointCallback(
                save_freq=max(checkpoint_freq // venv.num_envs, 1),  # counted in vec steps
                save_path=str(out / "checkpoints"),
                name_prefix=algo,
            )
        )
    model.learn(
        total_timesteps=total,
        callback=callbacks,
        progress_bar=progress_bar,
        tb_log_name=f"{algo}_{scenario}_{station}",
    )
    venv.close()
    seconds = time.perf_counter() - start

    # 4. The policy (safe format) and SB3's own file for resuming training.
    model.save(out / SB3_MODEL_FILE)
    meta = policy_metadata(
        backend="sb3",
        algo=algo,
        env=env,
        scenario=scenario,
        station=station,
        ordering=ordering,
        regret_preset=regret_preset,
        reward=credit,  # the credit under its old key, for one release
        timesteps=int(model.num_timesteps),
        seed=seed,
        seconds=seconds,
        hyper={**params, "n_envs": n_envs, "num_cpus": num_cpus, "engine": engine},
        command=command,
    )
    meta["timesteps_requested"] = timesteps
    meta["credit"] = credit
    meta["workload_weight"] = workload_weight
    meta["training_signal"] = signal_name(workload_weight)
    if weight_range is not None:
        conditioned_metadata(meta, weight_range)
    meta["config"] = env.config.to_dict()  # the accounting it learned (reward, stop rule, ...)
    layers, output, source = sb3_layers(model, algo)
    write_policy(out, layers, output, meta, source=source)
    return model
