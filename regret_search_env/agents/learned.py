"""Learned agents: a saved policy behind the same :class:`Agent` interface as the analytic ones.

A saved policy is a directory in the project's own format (``metadata.json`` and
``policy.npz``: numbers and JSON, read without running anything from the files; the files,
their limits, the reader and the writer are :mod:`regret_search_env.agents.policy_format`).

Inference is a numpy forward pass: the ``ppo`` team and any policy in this format need
neither torch nor Stable-Baselines3. ``regret-search train`` (SB3 or RLlib) writes this
format, and beside it the library's own file (``model.zip``, ``checkpoint/``) for
resuming training, which the loader ignores.

A raw Stable-Baselines3 ``model.zip`` or RLlib checkpoint is a pickle: reading it runs
code from the file. :meth:`LearnedAgent.load` refuses a directory that holds only one of
those unless asked with ``trusted=True`` (CLI: ``--trust-policy-file``), and
:func:`export_policy` (``regret-search convert-policy``) converts one you trust into the
safe format once. See ``regret_search_env/policies/README.md``.

:meth:`LearnedAgent.load` checks the policy against the environment: a different
observation layout or action space is refused with a ``ValueError`` that says what
differs. One policy acts for every robot (the robots share it, as in training),
deterministically by default.

Team names (see :func:`regret_search_env.agents.make_team`):

* ``ppo``: the PPO policy shipped in :mod:`regret_search_env.policies` for the scenario;
* ``learned:PATH``: any saved policy (a directory, or a file in it such as its
  ``metadata.json``).

The station of a learned team is the one recorded in the metadata (the station it was
trained with).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from regret_search_env._validation import fail
from regret_search_env.agents.base import Agent, stack_observations
from regret_search_env.agents.policy_format import (
    MAX_LAYERS,
    MAX_METADATA_BYTES,
    MAX_PARAMETERS,
    MAX_UNITS,
    MAX_WEIGHTS_BYTES,
    METADATA_FILE,
    METADATA_FORMAT,
    POLICIES_DIR,
    POLICY_FORMAT,
    RAW_FORMAT,
    RL_EXTRA,
    RLLIB_CHECKPOINT_DIR,
    RLLIB_POLICY_ID,
    SB3_MODEL_FILE,
    WEIGHTS_FILE,
    MissingExtraError,
    PolicyFileError,
    check_compatible,
    is_safe_policy,
    library_versions,
    policy_digest,
    policy_dir,
    policy_files,
    policy_metadata,
    policy_signature,
    read_metadata,
    shipped_policy,
)
from regret_search_env.agents.policy_network import (
    ACTIVATIONS,
    OUTPUTS,
    Layers,
    MlpPolicy,
    read_policy,
    write_policy,
)
from regret_search_env.env.observation import INDEX, OBSERVATION_FIELDS, vector_space

#: The format's names are re-exported: ``from regret_search_env.agents.learned import X``
#: keeps working for every name it had.
__all__ = [
    "ACTIVATIONS",
    "MAX_LAYERS",
    "MAX_METADATA_BYTES",
    "MAX_PARAMETERS",
    "MAX_UNITS",
    "MAX_WEIGHTS_BYTES",
    "METADATA_FILE",
    "METADATA_FORMAT",
    "OUTPUTS",
    "POLICIES_DIR",
    "POLICY_FORMAT",
    "RAW_FORMAT",
    "RLLIB_CHECKPOINT_DIR",
    "RLLIB_POLICY_ID",
    "RL_EXTRA",
    "SB3_MODEL_FILE",
    "WEIGHTS_FILE",
    "Layers",
    "LearnedAgent",
    "MissingExtraError",
    "MlpPolicy",
    "Policy",
    "PolicyFileError",
    "check_compatible",
    "export_policy",
    "is_safe_policy",
    "library_versions",
    "make_learned_team",
    "policy_digest",
    "policy_files",
    "policy_metadata",
    "policy_signature",
    "read_metadata",
    "read_policy",
    "rllib_layers",
    "sb3_layers",
    "shipped_policy",
    "write_policy",
]


_PENDING = INDEX["pending"]


#: ``probs(obs) -> (N, n_actions)`` action probabilities for a batch of observations.
Policy = Callable[[NDArray[np.float32]], NDArray[np.float64]]


def torch_layers(modules: Sequence[Any], what: str = "the network") -> Layers:
    """``(weight, bias, activation)`` of a chain of torch ``Linear`` and activation modules.

    For :func:`write_policy`: an MLP of ``Linear`` layers with ``Tanh`` or ``ReLU``
    activations (``Sequential`` chains are flattened); anything else is refused, naming
    ``what``.
    """
    import torch

    names = {torch.nn.Tanh: "tanh", torch.nn.ReLU: "relu"}
    flat: list[Any] = []
    for m in modules:
        flat.extend(m if isinstance(m, torch.nn.Sequential) else [m])
    layers: Layers = []
    for m in flat:
        if isinstance(m, torch.nn.Linear):
            w = m.weight.detach().cpu().numpy()
            b = np.zeros(w.shape[0]) if m.bias is None else m.bias.detach().cpu().numpy()
            layers.append((w, b, "identity"))
        elif type(m) in names and layers and layers[-1][2] == "identity":
            layers[-1] = (*layers[-1][:2], names[type(m)])
        elif not isinstance(m, (torch.nn.Identity, torch.nn.Flatten)):
            raise ValueError(
                f"{what}: a {type(m).__name__} layer; the policy format holds an MLP of "
                "Linear layers with Tanh or ReLU activations"
            )
    if not layers or layers[-1][2] != "identity":
        raise ValueError(f"{what}: not an MLP ending in a Linear layer")
    return layers


def sb3_layers(model: Any, algo: str) -> tuple[Layers, str, str]:
    """The policy network of a Stable-Baselines3 ``PPO`` or ``DQN`` model with an ``MlpPolicy``.

    Returns ``(layers, output, source)`` for :func:`write_policy`: PPO's
    ``mlp_extractor.policy_net`` and ``action_net`` (logits), DQN's ``q_net`` (Q-values).
    """
    from stable_baselines3.common.torch_layers import FlattenExtractor

    policy = model.policy
    space = model.observation_space
    if len(getattr(space, "shape", ()) or ()) != 1:
        raise ValueError(f"a {algo} model with observation space {space}: expected a 1-D Box")
    if algo == "ppo":
        extractor = policy.pi_features_extractor
        modules = [policy.mlp_extractor.policy_net, policy.action_net]
        output, source = "logits", "stable-baselines3 PPO: mlp_extractor.policy_net, action_net"
    elif algo == "dqn":
        extractor = policy.q_net.features_extractor
        modules = [policy.q_net.q_net]
        output, source = "q_values", "stable-baselines3 DQN: q_net"
    else:
        raise fail("algo", algo, "'ppo' or 'dqn' for a Stable-Baselines3 model")
    if not isinstance(extractor, FlattenExtractor):
        raise ValueError(f"a {algo} model with a {type(extractor).__name__}: expected an MlpPolicy")
    return torch_layers(modules, f"the {algo} model's policy"), output, source


def rllib_layers(module: Any) -> tuple[Layers, str, str]:
    """The policy network (actor encoder and ``pi`` head) of RLlib's default PPO RLModule."""
    encoder = getattr(module, "encoder", None)
    actor = getattr(encoder, "actor_encoder", encoder)
    try:
        modules = [actor.net.mlp, module.pi.net.mlp]
    except AttributeError as exc:
        raise ValueError(
            f"an RLlib module of type {type(module).__name__}: expected the default PPO "
            "module with an MLP encoder"
        ) from exc
    source = "rllib PPO RLModule: encoder.actor_encoder, pi"
    return torch_layers(modules, "the RLlib module"), "logits", source


def export_policy(
    src: str | Path, out: str | Path, *, trusted: bool = False, overwrite: bool = False
) -> Path:
    """Convert a raw SB3 ``model.zip`` or RLlib checkpoint into the safe format.

    **This reads ``src`` with its library, which executes code from the file**: convert only
    files you trust (hence ``trusted=True`` is required). ``out`` then holds
    ``metadata.json`` (``src``'s, with the ``network``, and ``converted_from``: the raw
    file and the source's :func:`policy_digest`) and ``policy.npz``, which load without
    running anything. CLI:
    ``regret-search convert-policy --trust-policy-file SRC --out DST``.

    Args:
        src: The raw policy's directory (with its ``metadata.json``) or a file in it.
        out: The new policy's directory (may be ``src`` itself).
        trusted: Must be ``True``: you trust ``src`` to run code on this machine.
        overwrite: Replace a policy already in ``out``.
    """
    if trusted is not True:
        raise fail(
            "trusted",
            trusted,
            "True: converting reads the file with its library (pickle), which executes "
            "code from it; convert only files you trust",
        )
    root = policy_dir(src)
    meta = read_metadata(root)
    out = Path(out)
    if (out / METADATA_FILE).exists() and not overwrite and out.resolve() != root:
        raise fail("out", str(out), "a directory without a saved policy (or overwrite=True)")
    backend = meta.get("backend")
    if backend == "sb3":
        algo = meta.get("algo", "ppo")
        model_cls = _sb3_classes().get(algo)
        if model_cls is None:
            raise fail("metadata.algo", algo, "'ppo' or 'dqn' for a Stable-Baselines3 model")
        model = _sb3_read(model_cls, root / SB3_MODEL_FILE)
        layers, output, source = sb3_layers(model, algo)
    elif backend == "rllib":
        module = _rllib_module(str(root / RLLIB_CHECKPOINT_DIR))
        layers, output, source = rllib_layers(module)
    else:
        raise fail("metadata.backend", backend, "'sb3' or 'rllib'")
    digest = policy_digest(root)
    meta = {k: v for k, v in meta.items() if k != "network"}
    raw = SB3_MODEL_FILE if backend == "sb3" else RLLIB_CHECKPOINT_DIR + "/"
    meta["converted_from"] = {"file": raw, "policy_digest": digest}
    return write_policy(out, layers, output, meta, source=source)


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
        trusted: bool = False,
    ) -> LearnedAgent:
        """Load a saved policy from ``path``.

        A policy in the safe format (``metadata.json`` + ``policy.npz``) is read as numbers
        and runs as a numpy forward pass; a raw model beside it (``model.zip``,
        ``checkpoint/``) is ignored. A directory with only a raw Stable-Baselines3 model or
        RLlib checkpoint is refused unless ``trusted`` is ``True``.

        Args:
            path: The policy's directory or a file in it (e.g. its ``metadata.json``).
            env: If given, the environment the agent will act in: a policy whose
                observation layout or action space differs is refused (``ValueError``).
            deterministic: Take the most likely action (``False``: sample it from the
                policy's distribution; a DQN has none and always acts greedily).
            seed: Seed of the sampling when ``deterministic`` is ``False``.
            trusted: Read a raw SB3 ``model.zip`` / RLlib checkpoint with its library.
                **That executes code from the file** (they are pickles): use it only for
                files you trust, or convert them once with :func:`export_policy`.
        """
        if not isinstance(trusted, bool):
            raise TypeError(f"trusted = {trusted!r}: expected True or False")
        root = policy_dir(path)
        metadata = read_metadata(root)
        if env is not None:
            check_compatible(metadata, env, source=f"the policy in {root}")
        backend = metadata.get("backend")
        probs: Policy
        if is_safe_policy(metadata):
            probs = read_policy(root, metadata)
        elif metadata.get("format", RAW_FORMAT) != RAW_FORMAT:
            raise fail(
                f"{root / METADATA_FILE}: format",
                metadata.get("format"),
                f"{POLICY_FORMAT!r} (or {RAW_FORMAT!r} beside a raw model)",
            )
        elif not trusted:
            raise ValueError(_untrusted_message(root, backend))
        elif backend == "sb3":
            probs = _load_sb3(root / SB3_MODEL_FILE, metadata.get("algo", "ppo"))
        elif backend == "rllib":
            probs = _load_rllib(root / RLLIB_CHECKPOINT_DIR)
        else:
            raise fail(f"{root / METADATA_FILE}: backend", backend, "'sb3' or 'rllib'")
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
        obs = stack_observations(observations, names).astype(np.float32)
        p = self._probs(obs)
        if self.deterministic:
            actions = np.argmax(p, axis=1)
        else:
            u = self._rng.random(len(names))[:, None]
            actions = (u > np.cumsum(p, axis=1)).sum(axis=1).clip(0, p.shape[1] - 1)
        actions = np.where(obs[:, _PENDING] > 0.5, actions, 0)
        return {a: int(x) for a, x in zip(names, actions, strict=True)}

    def action_probabilities(self, observations: NDArray[np.float32]) -> NDArray[np.float64]:
        """``(N, n_actions)`` probabilities of the actions for a batch of observations."""
        if isinstance(self._probs, MlpPolicy):
            n = self._probs.n_inputs
        else:
            shape = self.metadata.get("observation", {}).get("shape")
            n = shape[0] if isinstance(shape, list) and shape else len(OBSERVATION_FIELDS)
        return self._probs(np.asarray(observations, dtype=np.float32).reshape(-1, n))

    def reset(self, seed: int | None = None) -> None:
        """Reseed the sampling (it matters only when ``deterministic`` is ``False``)."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)

    def _check_model_spaces(self, env: Any) -> None:
        base = getattr(env, "unwrapped", env)
        agent = base.possible_agents[0]
        want_shape = tuple(vector_space(base.observation_space(agent)).shape)
        want_n = getattr(base.action_space(agent), "n", None)
        if isinstance(self._probs, MlpPolicy):
            have_shape, have_n = (self._probs.n_inputs,), self._probs.n_actions
        else:
            spaces = getattr(self._probs, "spaces", None)
            if spaces is None:
                return
            have_shape, have_n = tuple(spaces[0].shape), getattr(spaces[1], "n", None)
        problems = []
        if have_shape != want_shape:
            problems.append(f"observation shape: {have_shape} vs {want_shape}")
        if have_n != want_n:
            problems.append(f"actions: {have_n} vs {want_n}")
        if problems:
            raise ValueError(
                f"the model in {self.path} does not match this environment "
                f"({'; '.join(problems)}; first the model's, then the environment's)"
            )


def _untrusted_message(root: Path, backend: Any) -> str:
    what = {
        "sb3": f"a raw Stable-Baselines3 model ({SB3_MODEL_FILE})",
        "rllib": f"a raw RLlib checkpoint ({RLLIB_CHECKPOINT_DIR}/)",
    }.get(backend, "no policy.npz")
    return (
        f"path = '{root}' holds {what} and no {WEIGHTS_FILE}: reading it would execute code "
        "from the file (a pickle), so it is refused. If you trust the file, convert it "
        "once: regret-search convert-policy --trust-policy-file SRC --out DST "
        "(Python: export_policy(SRC, DST, trusted=True)), or load it as it is with "
        "--trust-policy-file (LearnedAgent.load(path, trusted=True))"
    )


# -- raw backends (trusted only; imported lazily; executes code from the file) ---------------
def _sb3_classes() -> dict[str, Any]:
    try:
        import stable_baselines3 as sb3
        import torch  # noqa: F401
    except ImportError as exc:
        raise MissingExtraError(
            f"a raw Stable-Baselines3 model needs the rl extra ({exc.name} is missing): {RL_EXTRA}",
            name=exc.name,
        ) from exc
    return {"ppo": sb3.PPO, "dqn": sb3.DQN}


def _load_sb3(model_path: Path, algo: str) -> Policy:
    """The probabilities of a raw SB3 model (**unpickles the file**: trusted only)."""
    model_cls = _sb3_classes().get(algo)
    if model_cls is None:
        raise fail("metadata.algo", algo, "'ppo' or 'dqn' for a Stable-Baselines3 model")
    import torch

    model = _sb3_read(model_cls, model_path)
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


def _rllib_module(checkpoint: str) -> Any:
    """The shared RLModule of a raw RLlib checkpoint (**unpickles files**: trusted only)."""
    try:
        import torch  # noqa: F401
        from ray.rllib.core.rl_module.rl_module import RLModule
    except ImportError as exc:
        raise MissingExtraError(
            f"a raw RLlib checkpoint needs the rl and ray extras ({exc.name} is missing): "
            "pip install 'regret-search-env[rl,ray]'",
            name=exc.name,
        ) from exc
    module_dir = Path(checkpoint) / "learner_group" / "learner" / "rl_module" / RLLIB_POLICY_ID
    if not module_dir.is_dir():
        raise fail("path", checkpoint, f"an RLlib checkpoint with the module {RLLIB_POLICY_ID!r}")
    try:
        return RLModule.from_checkpoint(module_dir)
    except Exception as exc:  # any failure of the library on a bad file: one clear line
        raise ValueError(
            f"{module_dir}: RLlib could not read this checkpoint ({type(exc).__name__}: {exc})"
        ) from exc


def _sb3_read(model_cls: Any, model_path: Path) -> Any:
    """``model_cls.load(model_path)`` (**unpickles the file**), its failures as a ValueError."""
    if not model_path.is_file():
        raise fail("path", str(model_path.parent), f"a directory holding {SB3_MODEL_FILE}")
    try:
        return model_cls.load(str(model_path), device="cpu")
    except Exception as exc:  # any failure of the library on a bad file: one clear line
        raise ValueError(
            f"{model_path}: Stable-Baselines3 could not read it ({type(exc).__name__}: {exc})"
        ) from exc


def _load_rllib(checkpoint: Path) -> Policy:
    """The probabilities of a raw RLlib checkpoint (**unpickles files**: trusted only)."""
    module = _rllib_module(str(checkpoint))
    import torch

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
    trusted: bool = False,
    **overrides: Any,
) -> tuple[Any, LearnedAgent]:
    """The environment and agent of a ``ppo`` or ``learned:PATH`` team.

    The station is the one the policy was trained with (its metadata); ``regret_preset``
    defaults to the one it was trained with. ``trusted`` lets a raw SB3/RLlib file load
    (see :meth:`LearnedAgent.load`: that executes code from the file).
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
    agent = LearnedAgent.load(path, env, trusted=trusted)
    agent.name = team
    return env, agent
