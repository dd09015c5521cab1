"""Check the environment with AgileRL (a separate venv: AgileRL conflicts with our pins).

Run from the repository root, in a venv of its own (see docs/integrations/agilerl.md)::

    python -m venv .venv-agilerl
    .venv-agilerl/bin/pip install torch==2.13.0 agilerl peft
    .venv-agilerl/bin/pip install -e .
    .venv-agilerl/bin/python docs/integrations/agilerl_check.py

It plays one whole episode of the parallel env with AgileRL's ``IPPO`` and one with
``MADDPG`` (untrained networks; ``get_action(obs, infos)`` as AgileRL's own training loops
call it), and counts the actions given against the environment's masks: both read
``infos[agent]["action_mask"]``, so neither may pick a masked action. IPPO needs one
workaround: its mask check (``if None in group_masks``) fails on numpy masks (AgileRL's
bug, numpy's ``==`` against ``None``), so the masks go to it as lists
(:func:`list_masks`). Exit status 0 when both episodes ran to the end with every mask
obeyed.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
import torch
from agilerl.algorithms import IPPO, MADDPG

from regret_search_env import regret_search_v0

SMALL = {"n_robots": 4, "region_shape": (3, 4), "n_objects": 4}


def list_masks(infos: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """The infos with each ``action_mask`` as a list (IPPO fails on numpy masks)."""
    return {a: {**i, "action_mask": i["action_mask"].tolist()} for a, i in infos.items()}


def play(name: str, seed: int = 0) -> tuple[int, int, int]:
    """One episode with AgileRL's ``name``; ``(steps, actions allowed, actions masked)``."""
    env = regret_search_v0.parallel_env(**SMALL)
    agents = env.possible_agents
    spaces = {
        "observation_spaces": [env.observation_space(a) for a in agents],
        "action_spaces": [env.action_space(a) for a in agents],
        "agent_ids": agents,
    }
    algo = IPPO(**spaces) if name == "ippo" else MADDPG(**spaces)
    obs, infos = env.reset(seed=seed)
    steps = legal = masked = 0
    while env.agents:
        batch = {a: o[None, :] for a, o in obs.items()}  # AgileRL acts on batches
        out = algo.get_action(batch, list_masks(infos) if name == "ippo" else infos)
        actions = out[0] if isinstance(out, tuple) else out
        chosen = {a: int(np.asarray(actions[a]).reshape(-1)[0]) for a in env.agents}
        for a, act in chosen.items():
            ok = bool(infos[a]["action_mask"][act])
            legal, masked = legal + ok, masked + (not ok)
        obs, _, _, _, infos = env.step(chosen)
        steps += 1
    return steps, legal, masked


def main() -> int:
    """IPPO and MADDPG; print the counts; 0 if both obeyed every mask."""
    torch.manual_seed(0)
    ok = True
    for name in ("ippo", "maddpg"):
        steps, legal, masked = play(name)
        print(f"{name}: {steps} steps, {legal} actions allowed, {masked} masked")
        ok = ok and steps > 0 and masked == 0
    print("agilerl check:", "ok" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
