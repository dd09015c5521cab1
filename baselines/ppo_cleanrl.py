"""PPO in one file, CleanRL style, on the batched simulator: one policy for every robot.

Run from the repository root (needs torch, from the ``rl`` extra: ``pip install -e ".[rl]"``)::

    python baselines/ppo_cleanrl.py --timesteps 500000 --out runs/ppo_cleanrl
    python baselines/ppo_cleanrl.py --timesteps 4096 --n-envs 2 --eval-seeds 2   # a smoke run
    python baselines/ppo_cleanrl.py --engine supersuit --out runs/ppo_cleanrl_ss  # SuperSuit

CleanRL's ``ppo.py`` recipe, with no RL library: the environment is a Gymnasium
``VectorEnv`` (:class:`regret_search_env.vector.RobotVectorEnv`) whose sub-environments are
the robots of ``--n-envs`` episodes, stepped together by the batched simulator's compiled
step (each episode bit-identical to the PettingZoo environment on its seed). With
``--engine supersuit`` the same slots come from SuperSuit's copies of the PettingZoo
environment instead (``pettingzoo_env_to_vec_env_v1``, ``concat_vec_envs_v1``): the same
observations, rewards and ends, so the same seed trains the same weights, and the two runs
show what the batched simulator saves. It prints each update's mean reward per robot-step
and the episodes that ended (with their mean mission cost on the batched simulator), the
robot-steps per second, then a table over paired
evaluation seeds: the trained policy next to the ``ev`` and ``regret`` teams (mean and 95%
interval) and its paired difference to ``ev``. The policy is saved in the project's safe
format (``OUT/policy.npz`` + ``OUT/metadata.json``), so ``--team learned:OUT`` plays it.

The recipe, top to bottom:

1. the vector env of robot slots; its worlds are seeds ``TRAIN_SEED_OFFSET + seed + b``,
   never a seed the evaluation plays;
2. the learning signal: every robot gets the team's mean reward in the step, scaled by
   ``1 / |c_w|`` (:func:`regret_search_env.training.common.shape_rewards`), as in
   ``regret-search train``;
3. an actor (two tanh layers of 64, logits) and a critic of the same shape;
4. rollouts of ``--n-steps`` steps of every slot, GAE, and clipped-objective updates over
   shuffled minibatches;
5. the actor's layers written in the safe format, and the paired evaluation.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

from regret_search_env import regret_search_v0
from regret_search_env.agents.learned import policy_metadata, torch_layers, write_policy
from regret_search_env.experiments.evaluate import paired_cost_table
from regret_search_env.training.common import TRAIN_SEED_OFFSET, reward_scale, shape_rewards
from regret_search_env.vector import RobotVectorEnv


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The script's options (a smoke run: ``--timesteps 4096 --n-envs 2 --eval-seeds 2``)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="high_accuracy_low_cost", help="scenario name")
    parser.add_argument("--station", default="ev", choices=["ev", "regret"], help="the station")
    parser.add_argument("--timesteps", type=int, default=500_000, help="robot-steps to train")
    parser.add_argument("--n-envs", type=int, default=16, help="episodes stepped together")
    parser.add_argument(
        "--engine", default="vector", choices=["vector", "supersuit"], help="what steps them"
    )
    parser.add_argument("--n-steps", type=int, default=128, help="steps per rollout")
    parser.add_argument("--learning-rate", type=float, default=1e-3)
    parser.add_argument("--gamma", type=float, default=0.999)
    parser.add_argument("--gae-lambda", type=float, default=0.98)
    parser.add_argument("--n-minibatches", type=int, default=8)
    parser.add_argument("--update-epochs", type=int, default=4)
    parser.add_argument("--clip-coef", type=float, default=0.2)
    parser.add_argument("--ent-coef", type=float, default=0.01)
    parser.add_argument("--vf-coef", type=float, default=0.5)
    parser.add_argument("--max-grad-norm", type=float, default=0.5)
    parser.add_argument("--seed", type=int, default=0, help="seed of training")
    parser.add_argument("--eval-seeds", type=int, default=30, help="paired evaluation seeds")
    parser.add_argument("--out", type=Path, default=Path("runs/ppo_cleanrl"), help="policy dir")
    return parser.parse_args(argv)


def mlp(n_in: int, n_out: int, out_std: float) -> nn.Sequential:
    """Two tanh layers of 64 and a linear head, orthogonally initialised (CleanRL's)."""

    def layer(a: int, b: int, std: float) -> nn.Linear:
        lin = nn.Linear(a, b)
        nn.init.orthogonal_(lin.weight, std)
        nn.init.constant_(lin.bias, 0.0)
        return lin

    return nn.Sequential(
        layer(n_in, 64, np.sqrt(2)), nn.Tanh(), layer(64, 64, np.sqrt(2)), nn.Tanh(),
        layer(64, n_out, out_std),
    )  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """Train, save, evaluate (the module docstring's recipe); the exit status."""
    args = parse_args(argv)
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)
    torch.distributions.Distribution.set_default_validate_args(False)  # checks cost per step

    # 1. The vector env: slot b R + r is robot r of episode b.
    env = regret_search_v0.parallel_env(args.scenario, station=args.station)
    n_robots = env.config.n_robots
    if args.engine == "vector":
        envs = RobotVectorEnv(env, args.n_envs)
    else:  # SuperSuit: the same slots, the same seeds (copy b from seed + b)
        import supersuit as ss

        envs = ss.pettingzoo_env_to_vec_env_v1(env)
        envs = ss.concat_vec_envs_v1(envs, args.n_envs, num_cpus=0, base_class="gymnasium")
    n_slots = envs.num_envs
    n_obs = env.observation_space(env.possible_agents[0]).shape[0]
    scale = reward_scale(env.config)
    obs_np, _ = envs.reset(seed=TRAIN_SEED_OFFSET + args.seed)
    batch_size = args.n_steps * n_slots
    updates = max(1, -(-args.timesteps // batch_size))
    print(f"PPO on {n_slots} robot slots ({args.n_envs} episodes x {n_robots} robots): "
          f"{updates} updates of {batch_size:,} robot-steps")  # fmt: skip

    # 3. Actor and critic.
    actor, critic = mlp(n_obs, 2, 0.01), mlp(n_obs, 1, 1.0)
    params = [*actor.parameters(), *critic.parameters()]
    optimizer = torch.optim.Adam(params, lr=args.learning_rate, eps=1e-5)

    obs = torch.zeros((args.n_steps, n_slots, n_obs))
    actions = torch.zeros((args.n_steps, n_slots), dtype=torch.long)
    logprobs = torch.zeros((args.n_steps, n_slots))
    rewards = torch.zeros((args.n_steps, n_slots))
    dones = torch.zeros((args.n_steps, n_slots))
    values = torch.zeros((args.n_steps, n_slots))
    next_obs, next_done = torch.as_tensor(obs_np), torch.zeros(n_slots)
    start = time.perf_counter()
    stepping = updating = 0.0  # seconds in envs.step() and in the gradient updates
    for update in range(1, updates + 1):
        # 4a. A rollout of every slot; the team's reward (2.), scaled.
        ended, n_ended = [], 0
        for step in range(args.n_steps):
            obs[step], dones[step] = next_obs, next_done
            with torch.no_grad():
                dist = torch.distributions.Categorical(logits=actor(next_obs))
                action = dist.sample()
                logprobs[step], values[step] = dist.log_prob(action), critic(next_obs).flatten()
            actions[step] = action
            t0 = time.perf_counter()
            obs_np, reward, terminated, truncated, infos = envs.step(action.numpy())
            stepping += time.perf_counter() - t0
            team = shape_rewards(reward.astype(np.float32), n_robots, team=True, scale=scale)
            rewards[step] = torch.as_tensor(team)
            next_obs = torch.as_tensor(obs_np)
            next_done = torch.as_tensor((terminated | truncated).astype(np.float32))
            n_ended += int(next_done.sum()) // n_robots
            if isinstance(infos, dict):  # the batched simulator's metrics of ended episodes
                for metrics in infos.get("episode_metrics", {}).values():
                    ended.append(metrics["mission_cost"])
        # 4b. GAE, bootstrapped from the critic; an ended episode's slots are not.
        with torch.no_grad():
            advantages = torch.zeros_like(rewards)
            last, next_value = 0.0, critic(next_obs).flatten()
            for t in reversed(range(args.n_steps)):
                if t == args.n_steps - 1:
                    live, nxt = 1.0 - next_done, next_value
                else:
                    live, nxt = 1.0 - dones[t + 1], values[t + 1]
                delta = rewards[t] + args.gamma * nxt * live - values[t]
                last = delta + args.gamma * args.gae_lambda * live * last
                advantages[t] = last
            returns = advantages + values
        # 4c. Clipped-objective updates over shuffled minibatches.
        t0 = time.perf_counter()
        b_obs, b_actions = obs.reshape(-1, n_obs), actions.reshape(-1)
        b_logprobs, b_adv, b_ret = logprobs.reshape(-1), advantages.reshape(-1), returns.reshape(-1)
        size = batch_size // args.n_minibatches
        for _ in range(args.update_epochs):
            for mb in torch.randperm(batch_size).split(size):
                dist = torch.distributions.Categorical(logits=actor(b_obs[mb]))
                ratio = (dist.log_prob(b_actions[mb]) - b_logprobs[mb]).exp()
                adv = (b_adv[mb] - b_adv[mb].mean()) / (b_adv[mb].std() + 1e-8)
                clipped = ratio.clamp(1 - args.clip_coef, 1 + args.clip_coef)
                pg_loss = -torch.min(ratio * adv, clipped * adv).mean()
                v_loss = 0.5 * ((critic(b_obs[mb]).flatten() - b_ret[mb]) ** 2).mean()
                loss = pg_loss - args.ent_coef * dist.entropy().mean() + args.vf_coef * v_loss
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(params, args.max_grad_norm)
                optimizer.step()
        updating += time.perf_counter() - t0
        cost = f", mission cost {np.mean(ended):,.0f}" if ended else ""
        print(
            f"update {update}/{updates}: reward per robot-step {rewards.mean():.5f}, "
            f"{n_ended} episodes ended{cost}"
        )
    seconds = time.perf_counter() - start

    # 5. The actor in the safe format, then the paired evaluation.
    steps = updates * batch_size
    meta = policy_metadata(
        backend="torch", algo="ppo", env=env, scenario=args.scenario, station=args.station,
        ordering="paper", regret_preset=None, reward="team", timesteps=steps, seed=args.seed,
        seconds=seconds, hyper={k: v for k, v in vars(args).items() if k != "out"},
        command=shlex.join(["python", "baselines/ppo_cleanrl.py", *sys.argv[1:]]),
    )  # fmt: skip
    write_policy(args.out, torch_layers([actor]), "logits", meta, source="baselines/ppo_cleanrl.py")
    print(
        f"trained {steps:,} robot-steps in {seconds:.1f} s ({steps / seconds:,.0f}/s): "
        f"stepping the environments {stepping:.1f} s, updates {updating:.1f} s, "
        f"the rest (acting, advantages) {seconds - stepping - updating:.1f} s"
    )
    print(f"policy written to {args.out} (play it with --team learned:{args.out})")
    teams = {"ppo (this run)": f"learned:{args.out}", "ev": "ev", "regret": "regret"}
    print(paired_cost_table(args.scenario, teams, args.eval_seeds))
    return 0


if __name__ == "__main__":
    sys.exit(main())
