"""Learned agents: a saved policy behind the same :class:`Agent` interface as the analytic ones.

A saved policy is a directory with ``metadata.json`` beside the model:

* a Stable-Baselines3 model (``model.zip``, PPO or DQN), written by ``regret-search train``;
* an RLlib checkpoint (``checkpoint/``), written by ``regret-search train --backend rllib``.

:meth:`LearnedAgent.load` reads either. One policy acts for every robot (the robots share
it, as in training), deterministically by default. Nothing is downloaded; torch,
Stable-Baselines3 and Ray are imported only when a policy is loaded, so the rest of the
library works without them.

``metadata.json`` records what the policy was trained on (scenario, station, ordering,
reward), the observation layout (:data:`~regret_search_env.env.observation.OBSERVATION_VERSION`,
the field names, the shape and bounds) and the action space. Loading against an environment
whose layout or action space differs is refused with a ``ValueError`` that says what differs;
the model's own saved spaces are checked too.

Team names (see :func:`regret_search_env.agents.make_team`):

* ``ppo``: the PPO policy shipped in :mod:`regret_search_env.policies` for the scenario;
* ``learned:PATH``: any saved policy (a directory, its ``model.zip`` or its
  ``metadata.json``).

The station of a learned team is the one recorded in the metadata (the station it was
trained with).
"""

from __future__ import annotations

import functools
import hashlib
import json
import platform
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from regret_search_env._validation import fail
from regret_search_env.agents.base import Agent
from regret_search_env.env.observation import INDEX, OBSERVATION_FIELDS, OBSERVATION_VERSION

#: Where the shipped policies live (one directory per scenario: ``ppo_<scenario>``).
POLICIES_DIR = Path(__file__).resolve().parents[1] / "policies"
METADATA_FILE = "metadata.json"
METADATA_FORMAT = "regret-search-policy/1"
SB3_MODEL_FILE = "model.zip"
RLLIB_CHECKPOINT_DIR = "checkpoint"
#: The policy id every robot maps to in RLlib training.
RLLIB_POLICY_ID = "shared"

_PENDING = INDEX["pending"]

#: ``probs(obs) -> (N, n_actions)`` action probabilities for a batch of observations.
Policy = Callable[[NDArray[np.float32]], NDArray[np.float64]]


def policy_signature(env: Any) -> dict[str, Any]:
    """The observation layout and action space of ``env``, as recorded with a policy."""
    base = getattr(env, "unwrapped", env)
    agent = base.possible_agents[0]
    obs_space = base.observation_space(agent)
    act_space = base.action_space(agent)
    layout = getattr(base, "layout", None)  # with a fatigue model it has one more field
    fields = OBSERVATION_FIELDS if layout is None else layout.fields
    return {
        "observation": {
            "version": OBSERVATION_VERSION,
            "fields": [f[0] for f in fields],
            "shape": list(obs_space.shape),
            "dtype": str(obs_space.dtype),
            "low": [float(x) for x in obs_space.low],
            "high": [float(x) for x in obs_space.high],
        },
        "action_space": _describe_action_space(act_space),
    }


def policy_metadata(
    *,
    backend: str,
    algo: str,
    env: Any,
    scenario: str,
    station: str,
    ordering: str,
    regret_preset: str | None,
    reward: str,
    timesteps: int,
    seed: int,
    seconds: float,
    hyper: dict[str, Any],
    command: str | None,
) -> dict[str, Any]:
    """The ``metadata.json`` of a trained policy (what :class:`LearnedAgent` checks).

    A ``"regret"`` station's preset is recorded resolved (the library's default preset at
    training time when ``regret_preset`` is ``None``), with its parameters, so the learned
    team keeps the station it was trained with if the default changes. ``command`` is the
    command line that trained it (``None`` when trained through the Python API).
    """
    from regret_search_env.decision import DEFAULT_PRESET, RegretModel

    preset = (regret_preset or DEFAULT_PRESET) if station == "regret" else None
    return {
        "format": METADATA_FORMAT,
        "backend": backend,
        "algo": algo,
        "scenario": scenario,
        "station": station,
        "ordering": ordering,
        "regret_preset": preset,
        "regret_params": RegretModel.preset(preset).params() if preset else None,
        "reward": reward,
        **policy_signature(env),
        "timesteps": timesteps,
        "seed": seed,
        "training_seconds": round(seconds, 1),
        "hyperparameters": hyper,
        "libraries": library_versions(backend),
        "command": command,
    }


def library_versions(backend: str) -> dict[str, str]:
    """Versions of the libraries that made (and can read) the model."""
    from importlib.metadata import PackageNotFoundError, version

    names = ["regret-search-env", "numpy", "gymnasium", "pettingzoo", "torch"]
    names += ["stable-baselines3", "supersuit"] if backend == "sb3" else ["ray"]
    found = {"python": platform.python_version()}
    for name in names:
        try:
            found[name] = version(name)
        except PackageNotFoundError:  # pragma: no cover - depends on the installation
            found[name] = "not installed"
    return found


def _describe_action_space(space: Any) -> dict[str, Any]:
    n = getattr(space, "n", None)
    if n is None:
        return {"type": type(space).__name__}
    return {"type": type(space).__name__, "n": int(n)}


def check_compatible(metadata: dict[str, Any], env: Any, source: str = "the policy") -> None:
    """Raise ``ValueError`` saying what differs if ``metadata`` does not fit ``env``."""
    want = policy_signature(env)
    have_obs = metadata.get("observation", {})
    want_obs = want["observation"]
    problems = []
    for key, label in (
        ("version", "observation layout version (OBSERVATION_VERSION)"),
        ("shape", "observation shape"),
        ("fields", "observation fields"),
        ("dtype", "observation dtype"),
        ("low", "observation lower bounds"),
        ("high", "observation upper bounds"),
    ):
        if have_obs.get(key) == want_obs[key]:
            continue
        if key == "fields":
            problems.append(f"{label}: {_fields_diff(have_obs.get(key), want_obs[key])}")
        else:
            problems.append(f"{label}: {_short(have_obs.get(key))} vs {_short(want_obs[key])}")
    if metadata.get("action_space") != want["action_space"]:
        problems.append(
            f"action space: {_short(metadata.get('action_space'))} vs "
            f"{_short(want['action_space'])}"
        )
    if problems:
        raise ValueError(
            f"{source} does not match this environment ({'; '.join(problems)}; "
            "first the policy's, then the environment's): retrain it for this layout"
        )


def _short(value: Any) -> str:
    """A value for a message; a long list of numbers is cut to its first entries."""
    if isinstance(value, list) and len(value) > 6 and not all(isinstance(v, str) for v in value):
        return f"[{', '.join(map(repr, value[:3]))}, ... ({len(value)} entries)]"
    return repr(value)


def _fields_diff(have: Any, want: list[str]) -> str:
    """Where two lists of observation field names part."""
    if not isinstance(have, list):
        return f"{have!r} vs {want!r}"
    for i, (a, b) in enumerate(zip(have, want, strict=False)):
        if a != b:
            return f"entry {i} is {a!r} vs {b!r}"
    n = min(len(have), len(want))
    extra = f"the policy's only: {have[n:]}" if len(have) > n else f"this env's only: {want[n:]}"
    return f"{len(have)} vs {len(want)} entries ({extra})"


class LearnedAgent(Agent):
    """A saved policy, shared by every robot; deterministic (the most likely action) by default.

    Build one with :meth:`load`. Robots without a pending detection get action 0 (the
    environment ignores their action anyway, as for the analytic agents).
    """

    name = "learned"

    def __init__(
        self,
        probs: Policy,
        metadata: dict[str, Any],
        path: Path | None = None,
        deterministic: bool = True,
        seed: int | None = None,
    ) -> None:
        """Wrap ``probs`` (observations to action probabilities) described by ``metadata``."""
        self._probs = probs
        self.metadata = metadata
        self.path = path
        self.deterministic = deterministic
        self.name = str(metadata.get("algo", "learned"))
        self._rng = np.random.default_rng(seed)

    # -- loading ----------------------------------------------------------------------------
    @classmethod
    def load(
        cls,
        path: str | Path,
        env: Any = None,
        *,
        deterministic: bool = True,
        seed: int | None = None,
    ) -> LearnedAgent:
        """Load a saved policy (SB3 ``model.zip`` or RLlib checkpoint) from ``path``.

        Args:
            path: The policy's directory, its ``model.zip`` or its ``metadata.json``.
            env: If given, the environment the agent will act in: a policy whose
                observation layout or action space differs is refused (``ValueError``).
            deterministic: Take the most likely action (``False``: sample it from the
                policy's distribution; a DQN has none and always acts greedily).
            seed: Seed of the sampling when ``deterministic`` is ``False``.
        """
        root = _policy_dir(path)
        metadata = read_metadata(root)
        if env is not None:
            check_compatible(metadata, env, source=f"the policy in {root}")
        backend = metadata.get("backend")
        if backend == "sb3":
            probs = _load_sb3(str(root / SB3_MODEL_FILE), metadata.get("algo", "ppo"))
        elif backend == "rllib":
            probs = _load_rllib(str(root / RLLIB_CHECKPOINT_DIR))
        else:
            raise fail("metadata.backend", backend, "'sb3' or 'rllib'")
        agent = cls(probs, metadata, root, deterministic=deterministic, seed=seed)
        if env is not None:
            agent._check_model_spaces(env)
        return agent

    # -- acting -----------------------------------------------------------------------------
    def act(self, observations: dict[str, NDArray[np.float32]]) -> dict[str, int]:
        """One action per robot in ``observations``, from the shared policy."""
        if not observations:
            return {}
        names = list(observations)
        obs = np.stack([observations[a] for a in names]).astype(np.float32)
        p = self._probs(obs)
        if self.deterministic:
            actions = np.argmax(p, axis=1)
        else:
            u = self._rng.random(len(names))[:, None]
            actions = (u > np.cumsum(p, axis=1)).sum(axis=1).clip(0, p.shape[1] - 1)
        actions = np.where(obs[:, _PENDING] > 0.5, actions, 0)
        return {a: int(x) for a, x in zip(names, actions, strict=True)}

    def action_probabilities(self, observations: NDArray[np.float32]) -> NDArray[np.float64]:
        """``(N, 2)`` probabilities of the actions for a batch of observations."""
        return self._probs(np.asarray(observations, dtype=np.float32).reshape(-1, len(INDEX)))

    def reset(self, seed: int | None = None) -> None:
        """Reseed the sampling (it matters only when ``deterministic`` is ``False``)."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)

    def _check_model_spaces(self, env: Any) -> None:
        spaces = getattr(self._probs, "spaces", None)
        if spaces is None:
            return
        obs_space, act_space = spaces
        base = getattr(env, "unwrapped", env)
        agent = base.possible_agents[0]
        problems = []
        if obs_space.shape != base.observation_space(agent).shape:
            problems.append(
                f"observation shape: {obs_space.shape} vs {base.observation_space(agent).shape}"
            )
        if getattr(act_space, "n", None) != getattr(base.action_space(agent), "n", None):
            problems.append(f"action space: {act_space} vs {base.action_space(agent)}")
        if problems:
            raise ValueError(
                f"the model in {self.path} does not match this environment "
                f"({'; '.join(problems)}; first the model's, then the environment's)"
            )


# -- files ----------------------------------------------------------------------------------
def _policy_dir(path: str | Path) -> Path:
    p = Path(path).expanduser()
    if p.is_file():
        p = p.parent
    if not p.is_dir():
        raise fail("path", str(path), "a saved policy: a directory with metadata.json")
    if not (p / METADATA_FILE).is_file():
        raise fail("path", str(path), f"a saved policy directory holding {METADATA_FILE}")
    return p.resolve()


def read_metadata(path: str | Path) -> dict[str, Any]:
    """The ``metadata.json`` of the saved policy at ``path``."""
    data = json.loads((_policy_dir(path) / METADATA_FILE).read_text())
    if not isinstance(data, dict):
        raise fail("metadata.json", type(data).__name__, "a JSON object")
    return data


def policy_digest(path: str | Path) -> str:
    """SHA-256 of every file of the saved policy at ``path`` (names and contents).

    Benchmarks record it, so that results of a policy retrained into the same directory
    are never mixed with the old one's.
    """
    root = _policy_dir(path)
    digest = hashlib.sha256()
    for file in sorted(f for f in root.rglob("*") if f.is_file()):
        if "__pycache__" in file.parts:
            continue
        digest.update(file.relative_to(root).as_posix().encode() + b"\0")
        digest.update(hashlib.sha256(file.read_bytes()).digest())
    return digest.hexdigest()


def shipped_policy(scenario: str, algo: str = "ppo") -> Path:
    """The directory of the policy shipped for ``scenario``; ``ValueError`` if there is none."""
    path = POLICIES_DIR / f"{algo}_{scenario}"
    if not (path / METADATA_FILE).is_file():
        have = sorted(
            p.name.removeprefix(f"{algo}_")
            for p in POLICIES_DIR.glob(f"{algo}_*")
            if (p / METADATA_FILE).is_file()
        )
        raise fail(
            "scenario",
            scenario,
            f"a scenario with a shipped {algo} policy ({', '.join(have) or 'none shipped'}); "
            "train one with `regret-search train` and use learned:PATH",
        )
    return path


# -- backends (imported lazily; cached per file so a bench loads each model once) -------------
@functools.lru_cache(maxsize=16)
def _load_sb3(model_path: str, algo: str) -> Policy:
    try:
        import stable_baselines3 as sb3
        import torch
    except ImportError as exc:
        raise ImportError(
            f"{model_path} is a Stable-Baselines3 model: pip install 'regret-search-env[rl]'"
        ) from exc

    model_cls = {"ppo": sb3.PPO, "dqn": sb3.DQN}.get(algo)
    if model_cls is None:
        raise fail("metadata.algo", algo, "'ppo' or 'dqn' for a Stable-Baselines3 model")
    model = model_cls.load(model_path, device="cpu")
    policy = model.policy
    policy.set_training_mode(False)

    def probs(obs: NDArray[np.float32]) -> NDArray[np.float64]:
        with torch.no_grad():
            x = torch.as_tensor(obs, dtype=torch.float32)
            if algo == "dqn":
                q = policy.q_net(x)
                return torch.nn.functional.one_hot(q.argmax(dim=1), q.shape[1]).double().numpy()
            dist = policy.get_distribution(x).distribution
            return dist.probs.double().numpy()

    probs.spaces = (model.observation_space, model.action_space)  # type: ignore[attr-defined]
    return probs


@functools.lru_cache(maxsize=16)
def _load_rllib(checkpoint: str) -> Policy:
    try:
        import torch
        from ray.rllib.core.rl_module.rl_module import RLModule
    except ImportError as exc:
        raise ImportError(
            f"{checkpoint} is an RLlib checkpoint: pip install 'regret-search-env[rl,ray]'"
        ) from exc

    module_dir = Path(checkpoint) / "learner_group" / "learner" / "rl_module" / RLLIB_POLICY_ID
    if not module_dir.is_dir():
        raise fail("path", checkpoint, f"an RLlib checkpoint with the module {RLLIB_POLICY_ID!r}")
    module = RLModule.from_checkpoint(module_dir)

    def probs(obs: NDArray[np.float32]) -> NDArray[np.float64]:
        with torch.no_grad():
            out = module.forward_inference({"obs": torch.as_tensor(obs, dtype=torch.float32)})
            return torch.softmax(out["action_dist_inputs"], dim=-1).double().numpy()

    probs.spaces = (module.observation_space, module.action_space)  # type: ignore[attr-defined]
    return probs


# -- teams ----------------------------------------------------------------------------------
def make_learned_team(
    team: str,
    scenario: str = "high_accuracy_low_cost",
    *,
    ordering: str = "paper",
    regret_preset: str | None = None,
    render_mode: str | None = None,
    **overrides: Any,
) -> tuple[Any, LearnedAgent]:
    """The environment and agent of a ``ppo`` or ``learned:PATH`` team.

    The station is the one the policy was trained with (its metadata); ``regret_preset``
    defaults to the one it was trained with.
    """
    from regret_search_env.regret_search_v0 import parallel_env

    if team == "ppo":
        path: Path = shipped_policy(scenario)
    elif team.startswith("learned:") and team.removeprefix("learned:"):
        path = Path(team.removeprefix("learned:"))
    else:
        raise fail("team", team, "'ppo' or 'learned:PATH'")
    metadata = read_metadata(path)
    env = parallel_env(
        scenario,
        station=metadata.get("station", "regret"),
        ordering=ordering,
        render_mode=render_mode,
        regret_preset=regret_preset if regret_preset is not None else metadata.get("regret_preset"),
        **overrides,
    )
    agent = LearnedAgent.load(path, env)
    agent.name = team
    return env, agent


__all__ = [
    "POLICIES_DIR",
    "LearnedAgent",
    "check_compatible",
    "make_learned_team",
    "policy_metadata",
    "policy_signature",
    "read_metadata",
    "shipped_policy",
]
