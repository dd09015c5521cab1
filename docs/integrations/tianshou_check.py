"""Check the environment with Tianshou (a separate venv: Tianshou conflicts with our pins).

Run from the repository root, in a venv of its own (see docs/integrations/tianshou.md)::

    python -m venv .venv-tianshou
    .venv-tianshou/bin/pip install torch==2.13.0 tianshou
    .venv-tianshou/bin/pip install -e .
    .venv-tianshou/bin/python docs/integrations/tianshou_check.py

It wraps the AEC env in Tianshou's ``PettingZooEnv``, vectorises two copies with
``DummyVectorEnv`` and collects two whole episodes through Tianshou's ``Collector`` with
one masked random policy per robot (``MultiAgentPolicy`` of
``MARLRandomDiscreteMaskedOffPolicyAlgorithm``), in both observation modes. It counts the
actions given against the environment's own masks: in the ``"dict"`` mode Tianshou reads
the masks and never picks a masked action; in the default ``"box"`` mode it sees all-True
masks (the environment then ignores the action of a robot that does not decide). Exit
status 0 when the dict mode obeyed every mask and both modes ran whole episodes.
"""

from __future__ import annotations

import sys
from typing import Any, ClassVar

import numpy as np
from pettingzoo.utils.wrappers import BaseWrapper
from tianshou.algorithm import MARLRandomDiscreteMaskedOffPolicyAlgorithm
from tianshou.algorithm.multiagent.marl import MultiAgentPolicy
from tianshou.data import Collector
from tianshou.env import DummyVectorEnv, PettingZooEnv

from regret_search_env import regret_search_v0

SMALL = {"n_robots": 4, "region_shape": (3, 4), "n_objects": 4}


class MaskAudit(BaseWrapper):
    """Counts the actions given against the environment's mask (in its infos)."""

    #: mode -> [legal, illegal], over every copy.
    counts: ClassVar[dict[str, list[int]]] = {}

    def __init__(self, env: Any, mode: str) -> None:
        """Wrap ``env``; its counts go to ``MaskAudit.counts[mode]``."""
        super().__init__(env)
        self.tally = MaskAudit.counts.setdefault(mode, [0, 0])

    def step(self, action: Any) -> None:
        """Count ``action`` as legal or not, then step."""
        if action is not None:
            ok = bool(self.infos[self.agent_selection]["action_mask"][int(action)])
            self.tally[0 if ok else 1] += 1
        super().step(action)


def make_env(mode: str) -> PettingZooEnv:
    """Tianshou's wrapper of the AEC env in ``mode``, audited."""
    return PettingZooEnv(MaskAudit(regret_search_v0.env(observation_mode=mode, **SMALL), mode))


def run(mode: str, episodes: int = 2) -> int:
    """Collect ``episodes`` whole episodes with masked random policies; the episodes done."""
    env = make_env(mode)
    random = MARLRandomDiscreteMaskedOffPolicyAlgorithm(env.action_space)
    policy = MultiAgentPolicy({agent: random.policy for agent in env.agents})
    envs = DummyVectorEnv([lambda: make_env(mode) for _ in range(2)])
    envs.seed(0)
    np.random.seed(0)  # noqa: NPY002 - Tianshou's random policy draws from numpy's global one
    collector = Collector(policy, envs)
    stats = collector.collect(n_episode=episodes, reset_before_collect=True)
    envs.close()
    return int(stats.n_collected_episodes)


def main() -> int:
    """Both modes; print the counts; 0 if the dict mode obeyed every mask."""
    done = {mode: run(mode) for mode in ("box", "dict")}
    for mode in ("box", "dict"):
        legal, illegal = MaskAudit.counts[mode]
        print(f"{mode}: {done[mode]} episodes, {legal} actions allowed, {illegal} masked")
    ok = all(n >= 2 for n in done.values()) and MaskAudit.counts["dict"][1] == 0
    print("tianshou check:", "ok" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
