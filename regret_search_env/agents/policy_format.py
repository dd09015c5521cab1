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
  with ``zipfile`` and ``numpy.lib.format`` (never unpickled; object arrays, other
  members, shapes that differ from ``network`` and non-finite weights are refused).

This module holds the format's names and limits (:data:`MAX_WEIGHTS_BYTES` and the like),
the metadata (:func:`policy_metadata`, :func:`read_metadata`), the check of a policy against
an environment (:func:`check_compatible`), the listing and digest of its files
(:func:`policy_files`, :func:`policy_digest`) and the policies shipped in
:mod:`regret_search_env.policies` (:func:`shipped_policy`). The network itself, its reader
and its writer (:func:`~regret_search_env.agents.policy_network.read_policy`,
:func:`~regret_search_env.agents.policy_network.write_policy`) are
:mod:`regret_search_env.agents.policy_network`; the agent that acts with a policy, the
loaders of raw SB3/RLlib files and the conversion from them are
:mod:`regret_search_env.agents.learned`.
"""

from __future__ import annotations

import hashlib
import json
import platform
from pathlib import Path
from typing import Any

from regret_search_env._validation import fail
from regret_search_env.env.observation import (
    OBSERVATION_FIELDS,
    OBSERVATION_VERSION,
    vector_space,
)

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
    :func:`~regret_search_env.agents.policy_network.write_policy`
    adds the ``network`` and sets ``format``.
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
    names += {"sb3": ["stable-baselines3", "supersuit"], "rllib": ["ray"]}.get(backend, [])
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
            problems.append(
                f"{label}: {short_repr(have_obs.get(key))} vs {short_repr(want_obs[key])}"
            )
    if metadata.get("action_space") != want["action_space"]:
        problems.append(
            f"action space: {short_repr(metadata.get('action_space'))} vs "
            f"{short_repr(want['action_space'])}"
        )
    if problems:
        raise ValueError(
            f"{source} does not match this environment ({'; '.join(problems)}; "
            "first the policy's, then the environment's): retrain it for this layout"
        )


def short_repr(value: Any) -> str:
    """A value for a message; a long list of numbers is cut to its first entries."""
    if isinstance(value, list) and len(value) > 6 and not all(isinstance(v, str) for v in value):
        return f"[{', '.join(map(repr, value[:3]))}, ... ({len(value)} entries)]"
    text = repr(value)
    return text if len(text) <= 200 else text[:200] + "..."


def _fields_diff(have: Any, want: list[str]) -> str:
    """Where two lists of observation field names part."""
    if not isinstance(have, list):
        return f"{short_repr(have)} vs {want!r}"
    for i, (a, b) in enumerate(zip(have, want, strict=False)):
        if a != b:
            return f"entry {i} is {short_repr(a)} vs {b!r}"
    n = min(len(have), len(want))
    extra = (
        f"the policy's only: {short_repr(have[n:])}"
        if len(have) > n
        else f"this env's only: {want[n:]}"
    )
    return f"{len(have)} vs {len(want)} entries ({extra})"


def is_safe_policy(metadata: dict[str, Any]) -> bool:
    """Whether ``metadata`` describes a policy in the safe format (``policy.npz``)."""
    return metadata.get("format") == POLICY_FORMAT


class Shown:
    """A value shown in a message by a short ``repr`` (crafted files can hold huge values)."""

    def __init__(self, value: Any) -> None:
        self.value = value

    def __repr__(self) -> str:
        return short_repr(self.value)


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
        ("backend", str, "'sb3', 'rllib' or 'torch'"),
        ("algo", str, "'ppo' or 'dqn'"),
    ):
        if key in data and not isinstance(data[key], types):
            raise PolicyFileError(f"{file}: {fail(key, Shown(data[key]), allowed)}")
    stations = "'regret' or 'ev'"
    if data.get("station", "regret") not in ("regret", "ev"):
        raise PolicyFileError(f"{file}: {fail('station', Shown(data['station']), stations)}")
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
