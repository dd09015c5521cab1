"""``regret_search_v0``: the PettingZoo entry points of the environment.

Follows PettingZoo's convention for environments written in the parallel API:

* :func:`parallel_env` builds the :class:`~regret_search_env.env.regret_search.RegretSearchEnv`
  (a ``ParallelEnv``);
* :func:`raw_env` is its AEC form through PettingZoo's ``parallel_to_aec``;
* :func:`env` is the AEC form with PettingZoo's standard wrappers
  (``AssertOutOfBoundsWrapper``, ``OrderEnforcingWrapper``);
* :func:`mo_parallel_env` is the multi-objective variant
  (:class:`~regret_search_env.env.multi_objective.MORegretSearchEnv`: a reward vector per
  robot, MOMAland's ``MOParallelEnv`` API; its AEC form is MOMAland's
  ``mo_parallel_to_aec``).

Example::

    from regret_search_env import regret_search_v0

    env = regret_search_v0.parallel_env("low_accuracy_high_cost", station="ev")
    observations, infos = env.reset(seed=0)
"""

from __future__ import annotations

from typing import Any, TypeVar

from pettingzoo.utils import wrappers
from pettingzoo.utils.conversions import parallel_to_aec
from pettingzoo.utils.env import AECEnv

from regret_search_env.decision.models import DecisionModel
from regret_search_env.env.config import SCENARIOS, ScenarioConfig
from regret_search_env.env.multi_objective import MORegretSearchEnv
from regret_search_env.env.regret_search import RegretSearchEnv
from regret_search_env.world import World

metadata = RegretSearchEnv.metadata
Env = TypeVar("Env", bound=RegretSearchEnv)


def parallel_env(
    scenario: str = "high_accuracy_low_cost",
    station: str | DecisionModel = "regret",
    ordering: str = "paper",
    render_mode: str | None = None,
    *,
    regret_preset: str | None = None,
    world: World | None = None,
    observation_mode: str = "box",
    **overrides: Any,
) -> RegretSearchEnv:
    """Build the environment as a PettingZoo ``ParallelEnv``.

    Args:
        scenario: A name of :data:`~regret_search_env.env.config.SCENARIOS`.
        station: The station's model: ``"regret"``, ``"ev"`` or a ``DecisionModel``.
        ordering: ``"paper"``, ``"optimal"``, ``"sorted"``, ``"brute_force"`` (at most 8
            robots) or ``"fifo"``.
        render_mode: ``None``, ``"ansi"``, ``"rgb_array"`` or ``"human"``.
        regret_preset: Preset of a ``"regret"`` station (default: the library's default).
        world: An explicit world used at every reset instead of drawing one from the seed.
        observation_mode: ``"box"`` (the observation vectors, for SB3, SuperSuit and RLlib)
            or ``"dict"`` (``{"observation": vector, "action_mask": int8 mask}``, PettingZoo
            Classic's form, for clients that read masks from the observation).
        **overrides: Any field of :class:`~regret_search_env.env.config.ScenarioConfig`;
            ``max_cycles`` (PettingZoo's name) is an alias of ``max_steps``.
    """
    return _build(
        RegretSearchEnv,
        scenario,
        station,
        ordering,
        render_mode,
        regret_preset=regret_preset,
        world=world,
        observation_mode=observation_mode,
        **overrides,
    )


def mo_parallel_env(*args: Any, **kwargs: Any) -> MORegretSearchEnv:
    """The multi-objective environment: :func:`parallel_env` with a reward vector per robot.

    Same arguments as :func:`parallel_env`; the rewards are the ``float32`` vectors of
    :mod:`regret_search_env.env.multi_objective` and ``reward_space(agent)`` their ``Box``.
    """
    return _build(MORegretSearchEnv, *args, **kwargs)


def _build(
    cls: type[Env],
    scenario: str = "high_accuracy_low_cost",
    station: str | DecisionModel = "regret",
    ordering: str = "paper",
    render_mode: str | None = None,
    *,
    regret_preset: str | None = None,
    world: World | None = None,
    observation_mode: str = "box",
    **overrides: Any,
) -> Env:
    """The environment of class ``cls`` for :func:`parallel_env`'s arguments."""
    return cls(
        ScenarioConfig.from_scenario(scenario, **overrides),
        station=station,
        ordering=ordering,
        render_mode=render_mode,
        regret_preset=regret_preset,
        world=world,
        observation_mode=observation_mode,
    )


def raw_env(*args: Any, **kwargs: Any) -> AECEnv:
    """The AEC form of :func:`parallel_env` (PettingZoo's ``parallel_to_aec``), unwrapped."""
    return parallel_to_aec(parallel_env(*args, **kwargs))


def env(*args: Any, **kwargs: Any) -> AECEnv:
    """The AEC form with PettingZoo's standard wrappers; same arguments as :func:`parallel_env`."""
    aec = raw_env(*args, **kwargs)
    aec = wrappers.AssertOutOfBoundsWrapper(aec)
    return wrappers.OrderEnforcingWrapper(aec)


__all__ = ["SCENARIOS", "env", "metadata", "mo_parallel_env", "parallel_env", "raw_env"]
