"""Pretrained policies shipped with the package (data only; see ``README.md`` here).

``ppo_<scenario>/`` holds ``model.zip`` (a Stable-Baselines3 PPO model) and
``metadata.json`` for each paper scenario; the team name ``ppo`` loads the one for the
scenario at hand (:func:`regret_search_env.agents.learned.shipped_policy`).
"""
