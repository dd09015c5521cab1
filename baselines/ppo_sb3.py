"""PPO with Stable-Baselines3: one policy shared by all ten robots, trained on the team's cost.

Run from the repository root (needs the ``rl`` extra: ``pip install -e ".[rl]"``)::

    python baselines/ppo_sb3.py --timesteps 500000 --out runs/ppo_sb3
    python baselines/ppo_sb3.py --timesteps 2560 --n-envs 1 --eval-seeds 2   # a smoke run

It prints what it trains, then a table over paired evaluation seeds: the mission cost of the
trained policy next to the ``ev`` and ``regret`` teams on the same worlds (mean and 95%
interval), and the paired difference of the policy to ``ev``. The policy is saved in the
project's safe format (``OUT/policy.npz`` + ``OUT/metadata.json``, loaded without torch by
``--team learned:OUT``) beside SB3's own ``model.zip``.

The recipe, top to bottom (``regret-search train`` runs the same one, with more options
and checks, from :mod:`regret_search_env.training.sb3`):

1. the environment is the library's PettingZoo ``ParallelEnv``; SuperSuit turns every robot
   into one slot of a vector env and stacks ``--n-envs`` copies, so all robots' experience
   trains the one shared policy; the training worlds are seeds ``TRAIN_SEED_OFFSET + seed
   + copy``, never a seed the evaluation plays;
2. the learning signal: the environment rewards each robot with its own cost; every robot
   gets the *team's* mean cost in the step instead (a robot that declares "present" ends
   the episode sooner for everyone, a saving it would not see in its own cost), scaled by
   ``1 / |c_w|`` (:mod:`regret_search_env.training.common`);
3. PPO with an MLP policy, the hyper-parameters of ``regret-search train``;
4. the policy network's weights written in the safe format;
5. evaluation: the policy and the analytic teams on seeds ``0 .. N-1``, paired.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import stable_baselines3 as sb3
import supersuit as ss
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecEnvWrapper, VecMonitor

from regret_search_env import regret_search_v0
from regret_search_env.agents.learned import policy_metadata, sb3_layers, write_policy
from regret_search_env.experiments.evaluate import paired_cost_table
from regret_search_env.training.common import TRAIN_SEED_OFFSET, reward_scale, shape_rewards
from regret_search_env.training.sb3 import PPO_DEFAULTS


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The script's options (a smoke run: ``--timesteps 2560 --n-envs 1 --eval-seeds 2``)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="high_accuracy_low_cost", help="scenario name")
    parser.add_argument("--station", default="ev", choices=["ev", "regret"], help="the station")
    parser.add_argument("--timesteps", type=int, default=500_000, help="robot-steps to train")
    parser.add_argument("--n-envs", type=int, default=8, help="environment copies")
    parser.add_argument("--n-steps", type=int, default=PPO_DEFAULTS["n_steps"], help="PPO rollout")
    parser.add_argument("--seed", type=int, default=0, help="seed of training")
    parser.add_argument("--eval-seeds", type=int, default=30, help="paired evaluation seeds")
    parser.add_argument("--out", type=Path, default=Path("runs/ppo_sb3"), help="policy directory")
    return parser.parse_args(argv)


class TeamReward(VecEnvWrapper):
    """Every robot's reward becomes its team's mean cost in the step, scaled by ``1 / |c_w|``.

    SuperSuit's slots are env-major (robots ``0..R-1`` of copy 0, then of copy 1, ...), the
    order :func:`~regret_search_env.training.common.shape_rewards` expects.
    """

    def __init__(self, venv: VecEnvWrapper, n_robots: int, scale: float) -> None:
        super().__init__(venv)
        self.n_robots, self.scale = n_robots, scale

    def reset(self) -> np.ndarray:  # noqa: D102
        return self.venv.reset()

    def step_wait(self) -> tuple:  # noqa: D102
        obs, rewards, dones, infos = self.venv.step_wait()
        rewards = np.asarray(rewards, dtype=np.float32)
        team = shape_rewards(rewards, self.n_robots, team=True, scale=self.scale)
        return obs, team.astype(np.float32), dones, infos


def main(argv: list[str] | None = None) -> int:
    """Train, save, evaluate on paired seeds, print the table."""
    args = parse_args(argv)
    hyper = {**PPO_DEFAULTS, "n_steps": args.n_steps}
    hyper["batch_size"] = min(hyper["batch_size"], args.n_steps * args.n_envs * 10)
    start = time.perf_counter()

    # 1. The environment: every robot is one slot of an SB3 vector env.
    env = regret_search_v0.parallel_env(args.scenario, station=args.station)
    n_robots = env.config.n_robots
    venv = ss.pettingzoo_env_to_vec_env_v1(env)
    venv = ss.concat_vec_envs_v1(venv, args.n_envs, num_cpus=0, base_class="stable_baselines3")
    venv.venv.reset(seed=TRAIN_SEED_OFFSET + args.seed)  # copy i draws worlds from seed + i
    with warnings.catch_warnings():
        # SuperSuit's SB3 wrapper cannot report render_mode to SB3, which warns and uses None.
        warnings.filterwarnings("ignore", "The `render_mode` attribute", UserWarning)
        venv = VecMonitor(venv)

        # 2. The learning signal: the team's mean cost, scaled.
        venv = TeamReward(venv, n_robots, scale=reward_scale(env.config))

    # 3. PPO, one MLP shared by every robot.
    print(
        f"training PPO on {args.scenario} ({args.station} station): {args.timesteps:,} robot-steps"
    )
    set_random_seed(args.seed)  # the network and the sampling
    model = sb3.PPO("MlpPolicy", venv, **hyper, device="cpu", verbose=0)
    model.learn(total_timesteps=args.timesteps)
    venv.close()

    # 4. The policy in the safe format (and SB3's model.zip, to resume training from).
    args.out.mkdir(parents=True, exist_ok=True)
    model.save(args.out / "model.zip")
    meta = policy_metadata(
        backend="sb3",
        algo="ppo",
        env=env,
        scenario=args.scenario,
        station=args.station,
        ordering="paper",
        regret_preset=None,
        reward="team",  # the credit, under its old key
        timesteps=int(model.num_timesteps),
        seed=args.seed,
        seconds=time.perf_counter() - start,
        hyper={**hyper, "n_envs": args.n_envs},
        command=shlex.join(
            ["python", "baselines/ppo_sb3.py", *(sys.argv[1:] if argv is None else argv)]
        ),
    )
    # The signal it learned: the mission cost, every robot credited the team's mean.
    meta |= {"credit": "team", "workload_weight": None, "training_signal": "mission cost"}
    layers, output, source = sb3_layers(model, "ppo")
    write_policy(args.out, layers, output, meta, source=source)
    print(f"trained {model.num_timesteps:,} robot-steps in {time.perf_counter() - start:.0f} s")
    print(f"policy written to {args.out} (play it with --team learned:{args.out})")

    # 5. Evaluation on paired seeds: every team plays the same worlds.
    teams = {"ppo (this run)": f"learned:{args.out}", "ev": "ev", "regret": "regret"}
    print(paired_cost_table(args.scenario, teams, args.eval_seeds))
    return 0


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except ValueError as err:  # a bad option: one line naming it, no traceback
        raise SystemExit(f"{Path(__file__).name}: error: {err}") from None
