"""Layer 5, training: one policy shared by all robots, with Stable-Baselines3 or RLlib.

* :mod:`~regret_search_env.training.common`: what both backends share (the team reward,
  its scale, the training seeds, option checks, the output directory), free of torch;
* :mod:`~regret_search_env.training.sb3`: PPO / DQN through SuperSuit (the ``rl`` extra);
* :mod:`~regret_search_env.training.rllib`: PPO with RLlib (the ``ray`` extra);
* :mod:`~regret_search_env.training.slots`: the batched simulator's robots as SB3 slots
  (with a range of workload weights, each episode's weight as one more observation entry);
* :mod:`~regret_search_env.training.conditioned`: a weight-conditioned policy's metadata
  and its policy at one weight (``fold_weight``), numpy only.

The backends import their libraries when imported themselves, never on
``import regret_search_env``. The readable scripts are ``baselines/ppo_sb3.py`` and
``baselines/ppo_rllib.py`` in the repository.
"""
