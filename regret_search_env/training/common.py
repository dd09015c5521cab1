"""What both ``regret-search train`` backends share: the learning signal, seeds, checks, output.

The learning signal is written here once for both trainers. Two separate choices make it:

* what a robot's reward is (``workload_weight``): ``None`` (the default) trains on the
  environment's rewards, each robot's cost, which sum to the mission cost
  (``ScenarioConfig.reward``, docs/model.md section 3), scaled by :func:`reward_scale`
  (divided by ``|c_w|``, the cost of a wrong declaration); a weight ``lambda >= 0`` trains
  on the trade-off ``found - lambda * workload`` (:func:`tradeoff_rewards`), read from the
  reward vector of the multi-objective environment
  (:mod:`regret_search_env.env.multi_objective`) by :class:`TradeoffRewards`, unscaled
  (its units are objects); :func:`training_env` builds either environment;
* whose reward a robot learns from (``credit``, :data:`CREDITS`): :func:`shape_rewards`
  gives every robot the team's mean reward in the step (``"team"``) or its own (``"own"``).

The training worlds start at :data:`TRAIN_SEED_OFFSET`.

Kept free of torch, Stable-Baselines3 and Ray, so that every option is checked (and a
missing extra reported) before anything heavy is imported or any work is done. Every bad
option raises the library's ``ValueError`` naming the option (the Python argument and the
CLI flag), the value and the allowed range.
"""

from __future__ import annotations

import importlib
import os
import shutil
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pettingzoo import ParallelEnv
from pettingzoo.utils import BaseParallelWrapper

from regret_search_env._validation import check_choice, check_int, check_real, fail
from regret_search_env.agents.learned import (
    METADATA_FILE,
    RL_EXTRA,
    RLLIB_CHECKPOINT_DIR,
    SB3_MODEL_FILE,
    WEIGHTS_FILE,
    MissingExtraError,
)
from regret_search_env.env.multi_objective import OBJECTIVE_INDEX
from regret_search_env.experiments.seeds import TRAINING_SEEDS
from regret_search_env.regret_search_v0 import mo_parallel_env, parallel_env

#: Training environments are reset with this seed plus ``--seed`` plus the copy's index:
#: the start of the training seeds, disjoint from every evaluation seed
#: (:mod:`regret_search_env.experiments.seeds`).
TRAIN_SEED_OFFSET = TRAINING_SEEDS.start
#: Most environment copies (``--n-envs``) and remote env runners (``--num-env-runners``).
MAX_N_ENVS = 1024
MAX_ENV_RUNNERS = 1024
#: Seeds up to this keep ``TRAIN_SEED_OFFSET + seed + copy`` a valid 31-bit seed.
MAX_SEED = 2**31 - 1 - TRAIN_SEED_OFFSET - MAX_N_ENVS
#: What a training run writes into ``--out`` (replaced only with ``--overwrite``).
OUTPUT_ENTRIES = (METADATA_FILE, WEIGHTS_FILE, SB3_MODEL_FILE, "checkpoints", RLLIB_CHECKPOINT_DIR)


#: Whose reward a robot learns from (``credit``, ``--credit``): the team's mean or its own.
CREDITS = ("team", "own")
#: The workload of the trade-off signal: the entry of the reward vector that counts the
#: human's services (``-1`` per service a robot received). Services, not the ``c_H`` paid:
#: a service is one check of the operator, the unit the benchmark's workload axis counts
#: (``metrics()["human_services"]``), while ``c_H(n)`` also prices the robot's place in the
#: line, which the station sets, and differs between scenarios; so ``lambda`` reads the same
#: everywhere, the objects a team should give up to spare the human one check.
WORKLOAD_OBJECTIVE = "services"


def reward_scale(config: Any) -> float:
    """The factor every training reward is multiplied by: ``1 / |c_w|`` of ``config``.

    It keeps a wrong declaration's cost at -1 whatever the scenario, so that the
    hyper-parameters suit every scenario; the environment's own rewards are untouched.
    """
    return 1.0 / abs(config.c_wrong)


def shape_rewards(rewards: Any, n_robots: int, *, team: bool, scale: float) -> np.ndarray:
    """The training rewards of one step: each robot's own, or its team's mean; then scaled.

    ``rewards`` are the environment's (the mission cost) or :func:`tradeoff_rewards`.

    Args:
        rewards: The environment's rewards, robot-major within each copy of the
            environment: robots ``0..n_robots-1`` of copy 0, then of copy 1, ... (SuperSuit's
            slot order; one copy for RLlib). Their dtype is kept.
        n_robots: Robots per copy.
        team: Give every robot of a copy the mean of its copy's rewards (the team's reward
            in the step; for the mission cost, summed over an episode, it is the mission cost
            divided by ``R``), the usual signal of a cooperative team (``credit="team"``).
            ``False``: each robot's own reward (``credit="own"``).
        scale: The factor of :func:`reward_scale`.
    """
    values = np.asarray(rewards)
    if team:
        values = np.repeat(values.reshape(-1, n_robots).mean(axis=1), n_robots)
    return values * values.dtype.type(scale)


def signal_scale(config: Any, workload_weight: float | None) -> float:
    """The factor of the training signal: :func:`reward_scale` for the mission cost, else 1.

    The trade-off ``found - lambda * workload`` is counted in objects and services, already
    of order 1 per step whatever the scenario.
    """
    return reward_scale(config) if workload_weight is None else 1.0


def tradeoff_rewards(vectors: Any, workload_weight: float) -> NDArray[np.float64]:
    """``found - workload_weight * workload`` of reward vectors (the last axis).

    Args:
        vectors: Reward vectors of the multi-objective environment, ``(..., len(OBJECTIVES))``.
        workload_weight: ``lambda >= 0``: the objects one service of the human is worth.

    Returns:
        The signal, ``vectors.shape[:-1]``, in float64: ``found`` (+1 per object declared)
        minus ``lambda`` times the services received (the vector holds ``-1`` per service).
    """
    values = np.asarray(vectors, dtype=np.float64)
    found = values[..., OBJECTIVE_INDEX["found"]]
    workload = -values[..., OBJECTIVE_INDEX[WORKLOAD_OBJECTIVE]]
    return found - float(workload_weight) * workload


class TradeoffRewards(BaseParallelWrapper):
    """The multi-objective environment with each robot rewarded ``found - lambda * workload``.

    The rewards are :func:`tradeoff_rewards` of the environment's reward vectors (floats);
    everything else (observations, infos, inspection methods) is the wrapped environment's.
    """

    def __init__(self, env: ParallelEnv, workload_weight: float) -> None:
        """Wrap ``env`` (a ``MORegretSearchEnv``); ``workload_weight`` is ``lambda``."""
        super().__init__(env)
        self.workload_weight = float(workload_weight)

    def step(self, actions: dict[str, Any]) -> Any:  # noqa: D102
        obs, vectors, term, trunc, infos = self.env.step(actions)
        rewards = {a: float(tradeoff_rewards(v, self.workload_weight)) for a, v in vectors.items()}
        return obs, rewards, term, trunc, infos


def training_env(
    scenario: str,
    *,
    station: str = "regret",
    ordering: str = "paper",
    regret_preset: str | None = None,
    workload_weight: float | None = None,
) -> ParallelEnv:
    """The environment a trainer steps: rewards the mission cost, or the trade-off signal.

    ``workload_weight=None``: :func:`~regret_search_env.regret_search_v0.parallel_env` as it
    is. A weight: :class:`TradeoffRewards` around
    :func:`~regret_search_env.regret_search_v0.mo_parallel_env`.
    """
    kw = {"station": station, "ordering": ordering, "regret_preset": regret_preset}
    if workload_weight is None:
        return parallel_env(scenario, **kw)
    return TradeoffRewards(mo_parallel_env(scenario, **kw), workload_weight)


def signal_name(workload_weight: float | None) -> str:
    """What the policy learned, as recorded in its metadata (``"training_signal"``)."""
    if workload_weight is None:
        return "mission cost"
    return f"found - {workload_weight:g} * {WORKLOAD_OBJECTIVE}"


def resolve_credit(credit: Any, reward: Any) -> Any:
    """``credit``, or the deprecated ``reward`` (its old name) with a ``FutureWarning``.

    ``reward=`` is accepted for one release; given with a different ``credit`` it is refused.
    """
    if reward is None:
        return credit
    warnings.warn(
        "reward= of the trainers is deprecated and removed in the next release: it is "
        "credit= (whose reward a robot learns from, 'team' or 'own')",
        FutureWarning,
        stacklevel=3,
    )
    if credit != "team" and credit != reward:
        raise fail("reward", reward, f"the same as credit = {credit!r} (reward is its old name)")
    return reward


def opt(name: str) -> str:
    """``"n_envs (--n-envs)"``: an option as the Python argument and the CLI flag."""
    return f"{name} (--{name.replace('_', '-')})"


def cpu_count() -> int:
    """The CPUs this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def check_common(
    *,
    scenario: Any,
    station: Any,
    timesteps: Any,
    seed: Any,
    credit: Any,
    workload_weight: Any,
    ordering: Any,
    regret_preset: Any,
    out: Any,
    overwrite: Any,
    torch_threads: Any,
) -> None:
    """Check the options both backends take (raises the library's ``ValueError``)."""
    from regret_search_env.decision import PRESETS
    from regret_search_env.env.config import SCENARIOS
    from regret_search_env.station import METHODS

    check_choice(opt("scenario"), scenario, tuple(SCENARIOS))
    check_choice(opt("station"), station, ("regret", "ev"))
    check_int(opt("timesteps"), timesteps, low=1)
    check_int(opt("seed"), seed, low=0, high=MAX_SEED)
    check_choice(opt("credit"), credit, CREDITS)
    if workload_weight is not None:
        check_real(opt("workload_weight"), workload_weight, low=0.0)
    check_choice(opt("ordering"), ordering, METHODS)
    if regret_preset is not None:
        check_choice(opt("regret_preset"), regret_preset, tuple(PRESETS))
    check_int("torch_threads", torch_threads, low=1, high=max(cpu_count(), 1) * 4)
    if not isinstance(overwrite, bool):
        raise fail(opt("overwrite"), overwrite, "True or False")
    check_out(out, overwrite)


def check_out(out: Any, overwrite: bool) -> Path:
    """``out`` as a path; refused if it is a file, or holds a policy and not ``overwrite``."""
    if not isinstance(out, (str, os.PathLike)) or not str(out):
        raise fail(opt("out"), out, "a directory path")
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise fail(opt("out"), str(out), "a directory (this is a file)")
    found = [
        name for name in OUTPUT_ENTRIES if (path / name).exists() or (path / name).is_symlink()
    ]
    if found and not overwrite:
        raise fail(
            opt("out"),
            str(out),
            f"a directory without a trained policy (it holds {', '.join(found)}; "
            "pass --overwrite, overwrite=True, to replace them)",
        )
    return path


def clear_out(out: Path) -> None:
    """Remove what an earlier run wrote into ``out`` (only :data:`OUTPUT_ENTRIES`)."""
    for name in OUTPUT_ENTRIES:
        entry = out / name
        if entry.is_symlink() or entry.is_file():
            entry.unlink()
        elif entry.is_dir():
            shutil.rmtree(entry)


def require(modules: tuple[str, ...], what: str, extra: str = RL_EXTRA) -> None:
    """Import ``modules`` or raise a :class:`MissingExtraError` naming ``extra``."""
    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError as exc:
            missing = exc.name or name  # the module missing: ``name`` or one it imports
            raise MissingExtraError(
                f"{what} needs {missing}, which is not installed: {extra}", name=missing
            ) from exc


def check_progress_bar(progress_bar: Any) -> None:
    """SB3's progress bar needs tqdm and rich: say so before training, not after."""
    if not isinstance(progress_bar, bool):
        raise fail("progress_bar", progress_bar, "True or False")
    if progress_bar:
        require(("tqdm", "rich"), "the progress bar (pass --no-progress to go without)")


def check_finite(name: str, value: Any, low: float, high: float, **kw: bool) -> float:
    """A real option of the Python API (no CLI flag) in an interval."""
    return check_real(name, value, low=low, high=high, **kw)
