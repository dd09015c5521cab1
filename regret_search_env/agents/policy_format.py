"""The project's safe policy format: a saved policy as numbers and JSON, read without running it.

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

This module writes the format (:func:`write_policy`, :func:`policy_metadata`), reads it
(:func:`read_policy`, :func:`read_metadata`; every limit of :data:`MAX_WEIGHTS_BYTES` and
the like checked), checks a policy against an environment (:func:`check_compatible`),
lists and digests its files (:func:`policy_files`, :func:`policy_digest`) and finds the
policies shipped in :mod:`regret_search_env.policies` (:func:`shipped_policy`). The agent
that acts with a policy, the loaders of raw SB3/RLlib files and the conversion from them
are :mod:`regret_search_env.agents.learned`.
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
from regret_search_env.env.observation import (
    OBSERVATION_FIELDS,
    OBSERVATION_VERSION,
    vector_space,
)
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
    obs_space = vector_space(base.observation_space(agent))  # either observation mode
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
    """The ``metadata.json`` of a trained policy (what :class:`.LearnedAgent` checks).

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
    root = policy_dir(path)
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


# -- files ----------------------------------------------------------------------------------
def policy_dir(path: str | Path) -> Path:
    """The policy directory of ``path`` (itself, or a file's directory), with its metadata."""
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
    file = policy_dir(path) / METADATA_FILE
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
    root = policy_dir(path)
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
    root = policy_dir(path)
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
