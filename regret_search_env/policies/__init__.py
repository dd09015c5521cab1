"""Pretrained policies shipped with the package (data only; see ``README.md`` here).

``ppo_<scenario>/`` holds ``policy.npz`` (the weights of a small PPO policy network) and
``metadata.json`` (what it was trained on, and its layers) for each paper scenario, in
the project's safe format: reading them runs no code from the files, and acting needs
only numpy. The team name ``ppo`` loads the one for the scenario at hand
(:func:`regret_search_env.agents.learned.shipped_policy`).
"""
