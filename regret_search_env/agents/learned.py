"""Learned agents: a saved policy behind the same :class:`Agent` interface as the analytic ones.

A saved policy is a directory in the project's own format, which holds only numbers and
JSON and is read without running anything from the files:

* ``metadata.json``: what the policy was trained on (scenario, station, ordering, reward),
  the observation layout (:data:`~regret_search_env.env.observation.OBSERVATION_VERSION`,
  the field names, the shape and bounds), the action space, the training command, and
  ``network``: the layers of the multilayer perceptron that maps an observation to the
  action's logits (or Q-values), each ``{"inputs", "outputs", "activation"}``;
* ``policy.npz``: that network's weights, ``w0, b0, w1, b1, ...`` (layer ``i`` computes
  ``activation(x @ w_i.T + b_i)``, ``w_i`` of shape ``(outputs, inputs)``), float32, read
  with :mod:`zipfile` and :mod:`numpy.lib.format` (never unpickled; object arrays, other
  members, shapes that differ from ``network`` and non-finite weights are refused).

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

import hashlib
import io
import json
import math
import platform
import tokenize
import zipfile
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from regret_search_env._validation import fail
from regret_search_env.agents.base import Agent
from regret_search_env.env.observation import INDEX, OBSERVATION_FIELDS, OBSERVATION_VERSION
from regret_search_env.files import write_atomic

#: Where the shipped policies live (one directory per scenario: ``ppo_<scenario>``).
POLICIES_DIR = Path(__file__).resolve().parents[1] / "policies"
METADATA_FILE = "metadata.json"
#: ``format`` of a policy in the safe format (``metadata.json`` + ``policy.npz``).
POLICY_FORMAT = "regret-search-policy/2"
#: ``format`` of the metadata beside a raw SB3 model / RLlib checkpoint (version 0.1).
RAW_FORMAT = "regret-search-policy/1"
METADATA_FORMAT = POLICY_FORMAT
WEIGHTS_FILE = "policy.npz"
SB3_MODEL_FILE = "model.zip"
RLLIB_CHECKPOINT_DIR = "checkpoint"
#: The policy id every robot maps to in RLlib training.
RLLIB_POLICY_ID = "shared"
#: The extra that holds torch and Stable-Baselines3 (training, raw SB3 models).
RL_EXTRA = "pip install 'regret-search-env[rl]'"

#: Limits of what the reader accepts (far above any policy this library trains).
MAX_METADATA_BYTES = 1 << 20
MAX_WEIGHTS_BYTES = 64 << 20
MAX_LAYERS = 16
MAX_UNITS = 4096
MAX_PARAMETERS = 4_000_000
#: Activations of the network's layers, by the name ``metadata.json`` gives them.
ACTIVATIONS: dict[str, Callable[[NDArray[np.float64]], NDArray[np.float64]]] = {
    "tanh": np.tanh,
    "relu": lambda x: np.maximum(x, 0.0),
    "identity": lambda x: x,
}
#: What the last layer gives: ``logits`` (a softmax over actions) or ``q_values`` (greedy).
OUTPUTS = ("logits", "q_values")

_PENDING = INDEX["pending"]

#: ``probs(obs) -> (N, n_actions)`` action probabilities for a batch of observations.
Policy = Callable[[NDArray[np.float32]], NDArray[np.float64]]


class MissingExtraError(ImportError, ValueError):
    """An optional dependency is not installed; the message names the extra to install.

    An ``ImportError`` for callers, and a ``ValueError`` so that the ``regret-search``
    command prints it as one line (``regret-search: error: ...``) instead of a traceback.
    """


class PolicyFileError(ValueError):
    """A saved policy's file is unreadable or not what its metadata says (names the file)."""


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
    :func:`write_policy` adds the ``network`` and sets ``format``.
    """
    from regret_search_env.decision import DEFAULT_PRESET, RegretModel

    preset = (regret_preset or DEFAULT_PRESET) if station == "regret" else None
    return {
        "format": RAW_FORMAT,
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
    if not isinstance(have_obs, dict):
        have_obs = {}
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
    text = repr(value)
    return text if len(text) <= 200 else text[:200] + "..."


def _fields_diff(have: Any, want: list[str]) -> str:
    """Where two lists of observation field names part."""
    if not isinstance(have, list):
        return f"{_short(have)} vs {want!r}"
    for i, (a, b) in enumerate(zip(have, want, strict=False)):
        if a != b:
            return f"entry {i} is {_short(a)} vs {b!r}"
    n = min(len(have), len(want))
    extra = (
        f"the policy's only: {_short(have[n:])}"
        if len(have) > n
        else f"this env's only: {want[n:]}"
    )
    return f"{len(have)} vs {len(want)} entries ({extra})"


# -- the safe format: an MLP as numbers ---------------------------------------------------------
class MlpPolicy:
    """A multilayer perceptron read from ``policy.npz``: observations to action probabilities.

    Layer ``i`` computes ``activation_i(x @ weights[i].T + biases[i])``, in float64. With
    ``output="logits"`` the probabilities are the softmax of the last layer (SB3's and
    RLlib's categorical distribution); with ``"q_values"`` (a DQN) the greedy action has
    probability 1.
    """

    def __init__(
        self,
        weights: Sequence[NDArray[np.floating]],
        biases: Sequence[NDArray[np.floating]],
        activations: Sequence[str],
        output: str,
    ) -> None:
        """Keep the layers (shapes are checked by :func:`read_policy`, which builds these)."""
        self.weights = [np.asarray(w, dtype=np.float64) for w in weights]
        self.biases = [np.asarray(b, dtype=np.float64) for b in biases]
        self.activations = [ACTIVATIONS[a] for a in activations]
        self.output = output
        self.n_inputs = int(self.weights[0].shape[1])
        self.n_actions = int(self.weights[-1].shape[0])

    def logits(self, obs: NDArray[np.floating]) -> NDArray[np.float64]:
        """The last layer's outputs for a batch ``(N, n_inputs)`` of observations."""
        x = np.asarray(obs, dtype=np.float64).reshape(-1, self.n_inputs)
        for w, b, act in zip(self.weights, self.biases, self.activations, strict=True):
            x = act(x @ w.T + b)
        return x

    def __call__(self, obs: NDArray[np.floating]) -> NDArray[np.float64]:
        """``(N, n_actions)`` action probabilities."""
        z = self.logits(obs)
        if self.output == "q_values":
            return np.eye(self.n_actions)[np.argmax(z, axis=1)]
        z = z - z.max(axis=1, keepdims=True)
        e = np.exp(z)
        return e / e.sum(axis=1, keepdims=True)


def is_safe_policy(metadata: dict[str, Any]) -> bool:
    """Whether ``metadata`` describes a policy in the safe format (``policy.npz``)."""
    return metadata.get("format") == POLICY_FORMAT


def read_policy(path: str | Path, metadata: dict[str, Any] | None = None) -> MlpPolicy:
    """The network of the safe-format policy at ``path``, read without running any code.

    ``policy.npz`` is opened with :mod:`zipfile`; each member's header is checked against
    the ``network`` of ``metadata.json`` (names, float dtype, shapes) before its data is
    read, so crafted sizes allocate nothing; non-finite weights are refused. Every problem
    raises a :class:`PolicyFileError` (a ``ValueError``) that names the file.
    """
    root = _policy_dir(path)
    meta = read_metadata(root) if metadata is None else metadata
    layers, output = _network_spec(meta, root / METADATA_FILE)
    expected: dict[str, tuple[int, ...]] = {}
    for i, layer in enumerate(layers):
        expected[f"w{i}"] = (layer["outputs"], layer["inputs"])
        expected[f"b{i}"] = (layer["outputs"],)
    arrays = _read_npz(root / WEIGHTS_FILE, expected)
    n = len(layers)
    return MlpPolicy(
        [arrays[f"w{i}"] for i in range(n)],
        [arrays[f"b{i}"] for i in range(n)],
        [layer["activation"] for layer in layers],
        output,
    )


def _network_spec(meta: dict[str, Any], file: Path) -> tuple[list[dict[str, Any]], str]:
    """The validated layers and output of ``meta["network"]`` (see :func:`read_policy`)."""

    def bad(field: str, value: Any, allowed: str) -> PolicyFileError:
        return PolicyFileError(f"{file}: {fail(field, _Shown(value), allowed)}")

    net = meta.get("network")
    if not isinstance(net, dict):
        raise bad("network", net, "an object describing the policy's layers")
    if net.get("weights", WEIGHTS_FILE) != WEIGHTS_FILE:
        raise bad("network.weights", net.get("weights"), repr(WEIGHTS_FILE))
    output = net.get("output")
    if output not in OUTPUTS:
        raise bad("network.output", output, " or ".join(map(repr, OUTPUTS)))
    layers = net.get("layers")
    if not isinstance(layers, list) or not 1 <= len(layers) <= MAX_LAYERS:
        raise bad("network.layers", layers, f"a list of 1 to {MAX_LAYERS} layers")
    size = f"an integer in [1, {MAX_UNITS}]"
    for i, layer in enumerate(layers):
        name = f"network.layers[{i}]"
        if not isinstance(layer, dict) or set(layer) != {"inputs", "outputs", "activation"}:
            raise bad(name, layer, "an object with exactly inputs, outputs, activation")
        for key in ("inputs", "outputs"):
            v = layer[key]
            if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= MAX_UNITS:
                raise bad(f"{name}.{key}", v, size)
        if layer["activation"] not in ACTIVATIONS:
            raise bad(f"{name}.activation", layer["activation"], ", ".join(ACTIVATIONS))
        if i and layer["inputs"] != layers[i - 1]["outputs"]:
            raise bad(
                f"{name}.inputs",
                layer["inputs"],
                f"{layers[i - 1]['outputs']} (outputs of the layer before)",
            )
    if layers[-1]["activation"] != "identity":
        raise bad(
            f"network.layers[{len(layers) - 1}].activation",
            layers[-1]["activation"],
            "'identity' (the last layer gives logits or Q-values)",
        )
    shape = (
        meta.get("observation", {}).get("shape")
        if isinstance(meta.get("observation"), dict)
        else None
    )
    if shape != [layers[0]["inputs"]]:
        raise bad(
            "network.layers[0].inputs",
            layers[0]["inputs"],
            f"the observation's size (observation.shape = {_short(shape)})",
        )
    act = meta.get("action_space")
    n = act.get("n") if isinstance(act, dict) else None
    if n != layers[-1]["outputs"]:
        raise bad(
            f"network.layers[{len(layers) - 1}].outputs",
            layers[-1]["outputs"],
            f"the number of actions (action_space.n = {_short(n)})",
        )
    total = sum(layer["outputs"] * (layer["inputs"] + 1) for layer in layers)
    if total > MAX_PARAMETERS:
        raise bad("network.layers", _Shown(f"{total:,} weights"), f"at most {MAX_PARAMETERS:,}")
    return layers, output


class _Shown:
    """A value shown in a message by a short ``repr`` (crafted files can hold huge values)."""

    def __init__(self, value: Any) -> None:
        self.value = value

    def __repr__(self) -> str:
        return _short(self.value)


def _read_npz(path: Path, expected: dict[str, tuple[int, ...]]) -> dict[str, NDArray[np.float32]]:
    """Read the float arrays ``expected`` (name: shape) from ``path``; nothing else."""
    if not path.is_file():
        raise PolicyFileError(f"{path}: missing (metadata.json describes its weights)")
    size = path.stat().st_size
    if size > MAX_WEIGHTS_BYTES:
        raise PolicyFileError(f"{path}: {size:,} bytes, more than {MAX_WEIGHTS_BYTES:,}")
    out: dict[str, NDArray[np.float32]] = {}
    try:
        with zipfile.ZipFile(path) as zf:
            infos = zf.infolist()
            names = [i.filename for i in infos]
            want = sorted(f"{n}.npy" for n in expected)
            if sorted(names) != want:
                missing = sorted(set(want) - set(names))
                extra = sorted(set(names) - set(want))
                duplicated = sorted({n for n in names if names.count(n) > 1})
                raise PolicyFileError(
                    f"{path}: holds {_short(sorted(names))}, expected exactly {want} "
                    f"(missing {missing}, unexpected {_short(extra)}, duplicated {duplicated})"
                )
            for info in infos:
                name = info.filename.removesuffix(".npy")
                out[name] = _read_member(zf, info, expected[name], path)
    except PolicyFileError:
        raise
    except (
        zipfile.BadZipFile,
        zipfile.LargeZipFile,
        zlib.error,
        EOFError,
        OSError,
        ValueError,
        NotImplementedError,
        RuntimeError,
        KeyError,
        TypeError,
        SyntaxError,
        tokenize.TokenError,
        ArithmeticError,
    ) as exc:
        raise PolicyFileError(
            f"{path}: not a readable weights file ({type(exc).__name__}: {exc})"
        ) from exc
    return out


def _read_member(
    zf: zipfile.ZipFile, info: zipfile.ZipInfo, shape: tuple[int, ...], path: Path
) -> NDArray[np.float32]:
    """One ``.npy`` member, its header checked before its data is read."""
    where = f"{path}: {info.filename}"
    count = math.prod(shape)
    with zf.open(info) as fp:
        version = np.lib.format.read_magic(fp)
        if version == (1, 0):
            header = np.lib.format.read_array_header_1_0(fp)
        elif version == (2, 0):
            header = np.lib.format.read_array_header_2_0(fp)
        else:
            raise PolicyFileError(f"{where}: .npy format version {version}, expected 1.0 or 2.0")
        have_shape, fortran, dtype = header
        if dtype.hasobject or dtype.kind != "f" or dtype.itemsize not in (4, 8):
            raise PolicyFileError(f"{where}: dtype {dtype}, expected float32 (or float64)")
        if tuple(have_shape) != shape:
            raise PolicyFileError(
                f"{where}: shape {_short(list(have_shape))}, expected {list(shape)} "
                "(the layer sizes in metadata.json)"
            )
        nbytes = count * dtype.itemsize
        data = fp.read(nbytes + 1)
    if len(data) != nbytes:
        raise PolicyFileError(f"{where}: {len(data)} bytes of data, expected {nbytes}")
    arr = np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")
    if not np.isfinite(arr).all():
        raise PolicyFileError(
            f"{where}: {int(np.count_nonzero(~np.isfinite(arr)))} non-finite weights "
            "(NaN or infinite)"
        )
    return np.array(arr, dtype=np.float32 if dtype.itemsize == 4 else np.float64)


#: A network as :func:`write_policy` takes it: ``(weight, bias, activation)`` per layer.
Layers = list[tuple[NDArray[np.floating], NDArray[np.floating], str]]


def write_policy(
    out: str | Path,
    layers: Layers,
    output: str,
    metadata: dict[str, Any],
    *,
    source: str,
) -> Path:
    """Write ``policy.npz`` and ``metadata.json`` (the safe format) into ``out``.

    Args:
        out: The policy's directory (created if needed).
        layers: ``(weight (outputs, inputs), bias (outputs,), activation)`` per layer.
        output: ``"logits"`` or ``"q_values"``.
        metadata: The policy's metadata (:func:`policy_metadata`); ``format`` and
            ``network`` are set here.
        source: Which part of which library's model the layers are (recorded).

    Returns:
        ``out``. The written policy is read back with :func:`read_policy` (so a network
        this module cannot read is never written).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, NDArray[np.float32]] = {}
    spec = []
    for i, (w, b, act) in enumerate(layers):
        w = np.asarray(w, dtype=np.float32)
        b = np.asarray(b, dtype=np.float32)
        arrays[f"w{i}"], arrays[f"b{i}"] = w, b
        spec.append({"inputs": int(w.shape[1]), "outputs": int(w.shape[0]), "activation": act})
    meta = {
        **metadata,
        "format": POLICY_FORMAT,
        "network": {"weights": WEIGHTS_FILE, "layers": spec, "output": output, "source": source},
    }
    # Each file replaces the old one whole (a reader never sees half a file), weights first.
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    write_atomic(out / WEIGHTS_FILE, buf.getvalue())
    write_atomic(out / METADATA_FILE, (json.dumps(meta, indent=2) + "\n").encode())
    read_policy(out)
    return out


def _torch_layers(modules: Sequence[Any], what: str) -> Layers:
    """``(weight, bias, activation)`` of a chain of torch ``Linear`` and activation modules."""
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
    return _torch_layers(modules, f"the {algo} model's policy"), output, source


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
    return _torch_layers(modules, "the RLlib module"), "logits", source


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
    root = _policy_dir(src)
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
        root = _policy_dir(path)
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
        want_shape = tuple(base.observation_space(agent).shape)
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


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number JSON allows")


def read_metadata(path: str | Path) -> dict[str, Any]:
    """The ``metadata.json`` of the saved policy at ``path``, checked as far as it is used.

    A file that is not UTF-8 JSON (NaN and Infinity included), not an object, larger than
    :data:`MAX_METADATA_BYTES`, or whose ``observation``, ``action_space``, ``station``,
    ``regret_preset`` or ``backend`` has the wrong type raises a :class:`PolicyFileError`
    naming the file.
    """
    file = _policy_dir(path) / METADATA_FILE
    size = file.stat().st_size
    if size > MAX_METADATA_BYTES:
        raise PolicyFileError(f"{file}: {size:,} bytes, more than {MAX_METADATA_BYTES:,}")
    try:
        data = json.loads(file.read_bytes().decode("utf-8"), parse_constant=_refuse_constant)
    except (ValueError, RecursionError) as exc:
        raise PolicyFileError(f"{file}: not valid JSON ({type(exc).__name__}: {exc})") from exc
    if not isinstance(data, dict):
        raise PolicyFileError(f"{file}: {type(data).__name__}, expected a JSON object")
    for key, types, allowed in (
        ("observation", dict, "an object"),
        ("action_space", dict, "an object"),
        ("station", str, "'regret' or 'ev'"),
        ("regret_preset", (str, type(None)), "a preset name or null"),
        ("backend", str, "'sb3' or 'rllib'"),
        ("algo", str, "'ppo' or 'dqn'"),
    ):
        if key in data and not isinstance(data[key], types):
            raise PolicyFileError(f"{file}: {fail(key, _Shown(data[key]), allowed)}")
    stations = "'regret' or 'ev'"
    if data.get("station", "regret") not in ("regret", "ev"):
        raise PolicyFileError(f"{file}: {fail('station', _Shown(data['station']), stations)}")
    return data


def policy_files(path: str | Path) -> list[Path]:
    """The files that make the saved policy at ``path`` (what :func:`policy_digest` hashes).

    For the safe format ``metadata.json`` and ``policy.npz`` (a raw model kept beside them
    is not part of the policy); for a raw model every file of the directory.
    """
    root = _policy_dir(path)
    if is_safe_policy(read_metadata(root)):
        return [root / METADATA_FILE, root / WEIGHTS_FILE]
    return sorted(
        f for f in root.rglob("*") if f.is_file() and "__pycache__" not in f.relative_to(root).parts
    )


def policy_digest(path: str | Path) -> str:
    """SHA-256 of the files of the saved policy at ``path`` (names and contents).

    Benchmarks record it, so that results of a policy retrained into the same directory
    are never mixed with the old one's. See :func:`policy_files` for which files count.
    """
    root = _policy_dir(path)
    digest = hashlib.sha256()
    for file in policy_files(root):
        digest.update(file.relative_to(root).as_posix().encode() + b"\0")
        digest.update(hashlib.sha256(file.read_bytes() if file.is_file() else b"").digest())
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


__all__ = [
    "POLICIES_DIR",
    "POLICY_FORMAT",
    "LearnedAgent",
    "MissingExtraError",
    "MlpPolicy",
    "PolicyFileError",
    "check_compatible",
    "export_policy",
    "make_learned_team",
    "policy_digest",
    "policy_files",
    "policy_metadata",
    "policy_signature",
    "read_metadata",
    "read_policy",
    "shipped_policy",
    "write_policy",
]
