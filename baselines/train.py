"""``regret-search train``: one policy shared by all robots, trained with Stable-Baselines3.

Read it top to bottom like a CleanRL script; :func:`train` is the whole recipe:

1. the environment is the library's PettingZoo ``ParallelEnv``; SuperSuit turns each robot
   into one slot of a vector env (``pettingzoo_env_to_vec_env_v1``) and stacks ``n_envs``
   copies (``concat_vec_envs_v1``, in ``num_cpus`` processes), so every robot's experience
   trains the one shared policy;
2. the learning signal. The environment rewards each robot with its own cost. A robot that
   declares "present" brings the end of the episode nearer for the whole team (the team
   stops at ``K`` declared cells), a saving it shares with nine others while it alone pays
   for a false alarm; trained on its own cost, the shared PPO policy learns to ask the human
   on every reading, the ``always`` team's cost. ``reward="team"`` (the default) gives every
   robot the team's cost in the step (the mean over robots; summed over an episode it is the
   team cost divided by ``R``), the usual signal for a cooperative team. ``reward="own"``
   trains on the environment's rewards as they are. Either way rewards are scaled by ``1 / |c_w|``;
   the environment itself is untouched;
3. the model (``PPO`` or ``DQN``, an ``MlpPolicy``) and ``learn`` with a progress bar,
   periodic checkpoints and, if asked, TensorBoard logs;
4. ``model.zip`` and ``metadata.json`` (scenario, station, observation layout, action
   space, library versions, training time, the command) in ``out``, which
   :meth:`regret_search_env.agents.learned.LearnedAgent.load` reads back.

Training worlds come from seeds ``TRAIN_SEED_OFFSET + seed + i`` (one per env copy), far
from the seeds ``0, 1, ...`` that ``bench`` evaluates on.
"""

from __future__ import annotations

import json
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import stable_baselines3 as sb3
import supersuit as ss
import torch
from stable_baselines3.common.callbacks import CheckpointCallback
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecMonitor

from baselines.cli import train_command_line
from regret_search_env.agents.learned import policy_metadata
from regret_search_env.regret_search_v0 import parallel_env

#: Training worlds start at this seed, so that no bench seed is a training world.
TRAIN_SEED_OFFSET = 1_000_000

#: Hyper-parameters used unless overridden (``hyper`` of :func:`train`).
#: The team's saving from a declaration arrives when the episode ends, tens of steps later:
#: hence ``gamma`` and ``gae_lambda`` near 1 (with ``gae_lambda = 0.9`` PPO first learned to
#: ask the human on most "present" readings, the immediate-cost choice, and a worse team cost
#: than "never").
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
    """Give every robot the team's mean cost in the step (``team=True``) or its own; scale.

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
        if self.team:
            rewards = np.repeat(rewards.reshape(-1, self.n_robots).mean(axis=1), self.n_robots)
        return obs, (rewards * self.scale).astype(np.float32), dones, infos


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
    reward: str = "team",
    ordering: str = "paper",
    regret_preset: str | None = None,
    checkpoint_freq: int = 100_000,
    tensorboard: str | Path | None = None,
    progress_bar: bool = True,
    torch_threads: int = 1,
    hyper: dict[str, Any] | None = None,
    command: str | None = None,
) -> Any:
    """Train one shared policy for every robot of ``scenario``; return the SB3 model.

    ``out`` receives ``model.zip``, ``metadata.json`` and ``checkpoints/``.

    Args:
        algo: ``"ppo"`` or ``"dqn"``.
        scenario: A scenario name.
        station: The station's model during training (``"regret"`` or ``"ev"``); it is
            recorded and becomes the station of the learned team.
        timesteps: Robot-steps of experience (each env step of ``R`` robots counts ``R``).
        seed: Seed of the network, the sampling and the training worlds.
        out: Directory for ``model.zip``, ``metadata.json``, ``checkpoints/``.
        n_envs: Environment copies (each gives ``R`` slots of the vector env).
        num_cpus: Processes stepping the copies (0: in this process).
        reward: ``"team"`` (every robot gets the team's mean cost) or ``"own"``.
        ordering: The station's ordering.
        regret_preset: The preset of a ``"regret"`` station.
        checkpoint_freq: Robot-steps between checkpoints (0: none).
        tensorboard: A directory for TensorBoard logs (needs the ``tensorboard`` package).
        progress_bar: Show SB3's progress bar.
        torch_threads: ``torch.set_num_threads`` for the updates.
        hyper: Overrides of :data:`PPO_DEFAULTS` / :data:`DQN_DEFAULTS`.
        command: The command line recorded in the metadata.
    """
    if algo not in ("ppo", "dqn"):
        raise ValueError(f"algo = {algo!r}: expected 'ppo' or 'dqn'")
    if reward not in ("team", "own"):
        raise ValueError(f"reward = {reward!r}: expected 'team' or 'own'")
    if tensorboard is not None:
        try:
            import tensorboard as _  # noqa: F401  # SB3 logs through torch.utils.tensorboard
        except ImportError as exc:
            raise ImportError(
                "--tensorboard needs the tensorboard package: pip install tensorboard"
            ) from exc
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    torch.set_num_threads(torch_threads)
    set_random_seed(seed)

    # 1. The environment: every robot is one slot of an SB3 vector env.
    env = parallel_env(scenario, station=station, ordering=ordering, regret_preset=regret_preset)
    n_robots = env.config.n_robots
    venv = ss.pettingzoo_env_to_vec_env_v1(env)
    venv = ss.concat_vec_envs_v1(venv, n_envs, num_cpus=num_cpus, base_class="stable_baselines3")
    venv.venv.reset(seed=TRAIN_SEED_OFFSET + seed)  # copy i draws its worlds from seed + i
    with warnings.catch_warnings():
        # SuperSuit's SB3 wrapper cannot report render_mode to SB3, which warns and uses None.
        warnings.filterwarnings("ignore", "The `render_mode` attribute", UserWarning)
        venv = VecMonitor(venv)  # episode statistics (each robot's own cost) for the logs

        # 2. The learning signal: the team's cost (or the robot's own), scaled.
        scale = 1.0 / abs(env.config.c_wrong)
        venv = TeamReward(venv, n_robots, team=reward == "team", scale=scale)

    # 3. The model, and learning with checkpoints and a progress bar.
    params = {**(PPO_DEFAULTS if algo == "ppo" else DQN_DEFAULTS), **(hyper or {})}
    model_cls = sb3.PPO if algo == "ppo" else sb3.DQN
    model = model_cls(
        "MlpPolicy",
        venv,
        **params,
        tensorboard_log=None if tensorboard is None else str(tensorboard),
        device="cpu",
        verbose=0,
    )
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
        total_timesteps=timesteps,
        callback=callbacks,
        progress_bar=progress_bar,
        tb_log_name=f"{algo}_{scenario}_{station}",
    )
    venv.close()
    seconds = time.perf_counter() - start

    # 4. The model and its metadata.
    model.save(out / "model.zip")
    meta = policy_metadata(
        backend="sb3",
        algo=algo,
        env=env,
        scenario=scenario,
        station=station,
        ordering=ordering,
        regret_preset=regret_preset,
        reward=reward,
        timesteps=int(model.num_timesteps),
        seed=seed,
        seconds=seconds,
        hyper={**params, "n_envs": n_envs, "num_cpus": num_cpus},
        command=command,
    )
    (out / "metadata.json").write_text(json.dumps(meta, indent=2) + "\n")
    return model


def cli_main(args: Any, console: Any) -> int:
    """``regret-search train`` (Stable-Baselines3): train, then say where the model went."""
    if args.algo not in ("ppo", "dqn"):  # pragma: no cover - argparse restricts it
        raise ValueError(f"--algo {args.algo!r}: expected ppo or dqn")
    out = Path(args.out)
    train(
        args.algo,
        args.scenario,
        args.station,
        args.timesteps,
        args.seed,
        args.out,
        n_envs=args.n_envs,
        num_cpus=args.num_cpus,
        reward=args.reward,
        ordering=args.ordering,
        regret_preset=args.regret_preset,
        checkpoint_freq=args.checkpoint_freq,
        tensorboard=args.tensorboard,
        progress_bar=not args.no_progress,
        command=command_line(args),
    )
    meta = json.loads((out / "metadata.json").read_text())
    console.print(
        f"{args.algo} trained for {meta['timesteps']:,} robot-steps in "
        f"{meta['training_seconds']:.0f} s: {out / 'model.zip'} (use --team learned:{out})"
    )
    return 0


#: Options :func:`command_line` always writes out, defaults or not.
COMMAND_OPTIONS = ("algo", "scenario", "station", "timesteps", "seed")


def command_line(args: Any) -> str:
    """The ``regret-search train`` command of ``args`` (recorded in the metadata)."""
    return train_command_line(args, always=COMMAND_OPTIONS)
