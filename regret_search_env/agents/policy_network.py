"""The network of a safe-format policy: an MLP as numbers, its reader and its writer.

:class:`MlpPolicy` maps observations to action probabilities; :func:`read_policy` reads
one from ``policy.npz`` with :mod:`zipfile` and :mod:`numpy.lib.format`, checking every
member's header against the ``network`` of ``metadata.json`` before reading its data
(never unpickled); :func:`write_policy` writes the weights and the metadata. The format,
its limits and the metadata are :mod:`regret_search_env.agents.policy_format`.
"""

from __future__ import annotations

import io
import json
import math
import tokenize
import zipfile
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from regret_search_env._validation import fail
from regret_search_env.agents.policy_format import (
    MAX_LAYERS,
    MAX_PARAMETERS,
    MAX_UNITS,
    MAX_WEIGHTS_BYTES,
    METADATA_FILE,
    POLICY_FORMAT,
    WEIGHTS_FILE,
    PolicyFileError,
    Shown,
    policy_dir,
    read_metadata,
    short_repr,
)
from regret_search_env.files import write_atomic

__all__ = ["ACTIVATIONS", "OUTPUTS", "Layers", "MlpPolicy", "read_policy", "write_policy"]


#: Activations of the network's layers, by the name ``metadata.json`` gives them.
ACTIVATIONS: dict[str, Callable[[NDArray[np.float64]], NDArray[np.float64]]] = {
    "tanh": np.tanh,
    "relu": lambda x: np.maximum(x, 0.0),
    "identity": lambda x: x,
}


#: What the last layer gives: ``logits`` (a softmax over actions) or ``q_values`` (greedy).
OUTPUTS = ("logits", "q_values")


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
        return PolicyFileError(f"{file}: {fail(field, Shown(value), allowed)}")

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
            f"the observation's size (observation.shape = {short_repr(shape)})",
        )
    act = meta.get("action_space")
    n = act.get("n") if isinstance(act, dict) else None
    if n != layers[-1]["outputs"]:
        raise bad(
            f"network.layers[{len(layers) - 1}].outputs",
            layers[-1]["outputs"],
            f"the number of actions (action_space.n = {short_repr(n)})",
        )
    total = sum(layer["outputs"] * (layer["inputs"] + 1) for layer in layers)
    if total > MAX_PARAMETERS:
        raise bad("network.layers", Shown(f"{total:,} weights"), f"at most {MAX_PARAMETERS:,}")
    return layers, output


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
                    f"{path}: holds {short_repr(sorted(names))}, expected exactly {want} "
                    f"(missing {missing}, unexpected {short_repr(extra)}, duplicated {duplicated})"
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
                f"{where}: shape {short_repr(list(have_shape))}, expected {list(shape)} "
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
        metadata: The policy's metadata
            (:func:`~regret_search_env.agents.policy_format.policy_metadata`); ``format``
            and ``network`` are set here.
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
