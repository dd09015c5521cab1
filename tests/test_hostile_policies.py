"""Crafted policy files: loading one never runs code from it, and never ends in a traceback.

The two attacks of the issue, built as described: an SB3 ``model.zip`` whose ``data``
member carries a pickle (in ``ep_success_buffer``) that writes a marker file, and an RLlib
checkpoint whose ``class_and_ctor_args.pkl`` is such a pickle. Then truncated and crafted
``policy.npz`` / ``metadata.json`` files of the safe format.
"""

from __future__ import annotations

import base64
import io
import itertools
import json
import os
import pickle
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from regret_search_env.agents.learned import (
    MAX_METADATA_BYTES,
    MAX_UNITS,
    RAW_FORMAT,
    LearnedAgent,
    PolicyFileError,
    make_learned_team,
    policy_digest,
    read_metadata,
    read_policy,
    shipped_policy,
)

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "high_accuracy_low_cost"
RAW_ZIP = ROOT / "tests" / "data" / "sb3" / f"ppo_{SCENARIO}.zip"


class _Payload:
    """Unpickles as ``eval(code)``: writes ``marker``, then returns a deque (loading goes on)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        code = (
            f"(__import__('pathlib').Path({str(self.marker)!r}).write_text('ran'), "
            "__import__('collections').deque(maxlen=100))[1]"
        )
        return (eval, (code,))


def _raw_metadata(backend: str = "sb3") -> dict:
    """The shipped policy's metadata as a 0.1 raw policy had it (no network)."""
    meta = read_metadata(shipped_policy(SCENARIO))
    for key in ("network", "converted_from"):
        meta.pop(key, None)
    meta.update(format=RAW_FORMAT, backend=backend)
    return meta


def crafted_sb3(directory: Path, marker: Path) -> Path:
    """The shipped model.zip with ``ep_success_buffer`` replaced by the payload."""
    directory.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(RAW_ZIP) as src, zipfile.ZipFile(directory / "model.zip", "w") as dst:
        for info in src.infolist():
            content = src.read(info)
            if info.filename == "data":
                data = json.loads(content)
                assert ":serialized:" in data["ep_success_buffer"]
                payload = base64.b64encode(pickle.dumps(_Payload(marker))).decode()
                data["ep_success_buffer"][":serialized:"] = payload
                content = json.dumps(data).encode()
            dst.writestr(info, content)
    (directory / "metadata.json").write_text(json.dumps(_raw_metadata()))
    return directory


def crafted_rllib(directory: Path, marker: Path) -> Path:
    """An RLlib checkpoint whose module's ``class_and_ctor_args.pkl`` is the payload."""
    module = directory / "checkpoint" / "learner_group" / "learner" / "rl_module" / "shared"
    module.mkdir(parents=True)
    (module / "class_and_ctor_args.pkl").write_bytes(pickle.dumps(_Payload(marker)))
    (directory / "metadata.json").write_text(json.dumps(_raw_metadata("rllib")))
    return directory


def _cli(*argv: str, prelude: str = "") -> subprocess.CompletedProcess:
    """``regret-search ARGV`` in a fresh interpreter (``prelude`` runs first)."""
    entry = (
        f"from regret_search_env.cli import cli_entry\nraise SystemExit(cli_entry({list(argv)!r}))"
    )
    code = f"{prelude}\n{entry}"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("REGRET_SEARCH_TRACEBACK", None)
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
    )


def _one_line_error(proc: subprocess.CompletedProcess, *fragments: str, quiet: bool = True) -> str:
    """Exit 2 and one ``regret-search: error:`` line holding ``fragments`` (no traceback)."""
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("regret-search: error: "), proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    assert proc.stdout == "" or not quiet, proc.stdout
    for fragment in fragments:
        assert fragment in lines[0]
    return lines[0]


# -- the two attacks -----------------------------------------------------------------------
@pytest.mark.parametrize("craft", [crafted_sb3, crafted_rllib], ids=["sb3", "rllib"])
def test_a_crafted_raw_policy_is_refused_without_running_it(craft, tmp_path):
    marker = tmp_path / "marker"
    policy = craft(tmp_path / "policy", marker)
    with pytest.raises(ValueError, match=r"execute code.*convert-policy --trust-policy-file"):
        LearnedAgent.load(policy)
    with pytest.raises(ValueError, match="trust-policy-file"):
        make_learned_team(f"learned:{policy}", SCENARIO)
    policy_digest(policy)  # the bench fingerprints it: reads bytes, unpickles nothing
    assert not marker.exists()


@pytest.mark.parametrize("craft", [crafted_sb3, crafted_rllib], ids=["sb3", "rllib"])
def test_the_cli_refuses_a_crafted_raw_policy_in_one_line(craft, tmp_path):
    marker = tmp_path / "marker"
    policy = craft(tmp_path / "policy", marker)
    _one_line_error(_cli("run", "--team", f"learned:{policy}"), "--trust-policy-file")
    assert not marker.exists()
    bench = _cli(
        "bench", "--teams", f"learned:{policy}", "--seeds", "1", "--jobs", "1",
        "--out", str(tmp_path / "bench"),
    )  # fmt: skip
    _one_line_error(bench, "--trust-policy-file")  # at validation, before any episode
    assert not (tmp_path / "bench").exists()
    _one_line_error(
        _cli("convert-policy", str(policy), "--out", str(tmp_path / "safe")),
        "--trust-policy-file",
    )
    assert not marker.exists() and not (tmp_path / "safe").exists()


def test_the_crafted_sb3_file_is_a_real_attack_that_only_the_opt_in_runs(tmp_path):
    """The payload does run when the user opts in: the refusal above is what stops it."""
    pytest.importorskip("stable_baselines3")
    marker = tmp_path / "marker"
    policy = crafted_sb3(tmp_path / "policy", marker)
    agent = LearnedAgent.load(policy, trusted=True)  # loads normally, as the issue says
    assert marker.read_text() == "ran"
    assert agent.action_probabilities(np.zeros((3, 16), np.float32)).shape == (3, 2)


def test_a_crafted_raw_file_beside_safe_files_is_ignored_even_when_trusted(tmp_path):
    marker = tmp_path / "marker"
    policy = tmp_path / "policy"
    shutil.copytree(shipped_policy(SCENARIO), policy)
    crafted = crafted_sb3(tmp_path / "crafted", marker)
    shutil.copy(crafted / "model.zip", policy / "model.zip")
    (policy / "checkpoints").mkdir()
    shutil.copy(crafted / "model.zip", policy / "checkpoints" / "ppo_1_steps.zip")
    digest = policy_digest(policy)
    for trusted in (False, True):
        agent = LearnedAgent.load(policy / "model.zip", trusted=trusted)
        obs = np.zeros((1, 16), np.float32)
        assert np.allclose(agent.action_probabilities(obs).sum(axis=1), 1.0)
    assert digest == policy_digest(shipped_policy(SCENARIO))  # the raw files are not the policy
    assert not marker.exists()


# -- crafted files of the safe format -------------------------------------------------------
@pytest.fixture()
def safe(tmp_path):
    policy = tmp_path / "policy"
    shutil.copytree(shipped_policy(SCENARIO), policy)
    return policy


def _weights(policy: Path) -> dict[str, np.ndarray]:
    with np.load(policy / "policy.npz", allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _refused(policy: Path, *fragments: str) -> str:
    with pytest.raises(PolicyFileError) as err:
        LearnedAgent.load(policy)
    message = str(err.value)
    for fragment in fragments:
        assert fragment in message, message
    return message


def test_truncated_and_garbage_weights_are_refused_naming_the_file(safe):
    npz = safe / "policy.npz"
    data = npz.read_bytes()
    npz.write_bytes(data[: len(data) // 2])
    _refused(safe, str(npz), "not a readable weights file")
    npz.write_bytes(b"not a zip at all")
    _refused(safe, str(npz), "not a readable weights file")
    npz.unlink()
    _refused(safe, str(npz), "missing")
    npz.mkdir()
    _refused(safe, str(npz), "missing")


@given(cut=st.integers(min_value=0, max_value=22_000), flip=st.integers(0, 255))
def test_any_truncation_or_corrupted_byte_is_refused_cleanly(tmp_path_factory, cut, flip):
    policy = tmp_path_factory.mktemp("p") / "policy"
    shutil.copytree(shipped_policy(SCENARIO), policy)
    npz = policy / "policy.npz"
    data = bytearray(npz.read_bytes())
    if cut < len(data):
        data[cut] ^= flip or 0xFF
    npz.write_bytes(bytes(data[: cut + 1 + (cut * 7) % 5000]))
    try:
        read_policy(policy)
    except PolicyFileError as err:
        assert str(npz) in str(err)


def test_object_arrays_are_refused_and_their_pickle_never_runs(safe, tmp_path):
    marker = tmp_path / "marker"
    arrays = _weights(safe)
    evil = np.empty(arrays["b0"].shape, dtype=object)
    evil[0] = _Payload(marker)
    np.savez(safe / "policy.npz", **{**arrays, "b0": evil})
    _refused(safe, "b0.npy: dtype object", "expected float32")
    assert not marker.exists()


def test_wrong_members_shapes_dtypes_and_nan_are_refused(safe):
    arrays = _weights(safe)
    cases = [
        ({**arrays, "extra": np.zeros(1, np.float32)}, "unexpected ['extra.npy']"),
        ({k: v for k, v in arrays.items() if k != "w1"}, "missing ['w1.npy']"),
        ({**arrays, "w0": np.zeros((64, 17), np.float32)}, "w0.npy: shape [64, 17]"),
        ({**arrays, "w2": arrays["w2"].astype(np.int32)}, "w2.npy: dtype int32"),
        ({**arrays, "b1": arrays["b1"].astype(np.float16)}, "b1.npy: dtype float16"),
        ({**arrays, "w2": np.full_like(arrays["w2"], np.nan)}, "w2.npy: 128 non-finite"),
        ({**arrays, "b2": np.array([np.inf, 0], np.float32)}, "b2.npy: 1 non-finite"),
    ]
    for members, fragment in cases:
        np.savez(safe / "policy.npz", **members)
        _refused(safe, str(safe / "policy.npz"), fragment)


def _npy(header: dict, data: bytes, version: tuple[int, int] = (1, 0)) -> bytes:
    """A ``.npy`` file with any header (numpy's writer would refuse the crafted ones)."""
    text = repr(header).encode("latin1")
    size = 2 if version == (1, 0) else 4
    pad = -(6 + 2 + size + len(text) + 1) % 64
    text += b" " * pad + b"\n"
    magic = b"\x93NUMPY" + bytes(version) + len(text).to_bytes(size, "little")
    return magic + text + data


def _replace_member(policy: Path, name: str, content: bytes, **kw) -> None:
    with np.load(policy / "policy.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files if k != name}
    with zipfile.ZipFile(policy / "policy.npz", "w", **kw) as z:
        for key, value in arrays.items():
            if key != name:
                buf = io.BytesIO()
                np.save(buf, value)
                z.writestr(f"{key}.npy", buf.getvalue())
        z.writestr(f"{name}.npy", content)


def test_a_huge_declared_shape_allocates_nothing_and_is_refused(safe):
    huge = {"descr": "<f4", "fortran_order": False, "shape": (10**9, 10**9)}
    _replace_member(safe, "w0", _npy(huge, b"\0" * 64))
    _refused(safe, "w0.npy: shape [1000000000, 1000000000], expected [64, 16]")


def test_short_data_trailing_data_and_a_decompression_bomb_are_refused(safe):
    header = {"descr": "<f4", "fortran_order": False, "shape": (2,)}
    _replace_member(safe, "b2", _npy(header, b"\0" * 7))
    _refused(safe, "b2.npy: 7 bytes of data, expected 8")
    _replace_member(safe, "b2", _npy(header, b"\0" * 9))
    _refused(safe, "b2.npy: 9 bytes of data, expected 8")
    bomb = _npy(header, b"\0" * (32 << 20))  # 32 MiB that deflate to a few kB
    _replace_member(safe, "b2", bomb, compression=zipfile.ZIP_DEFLATED)
    assert (safe / "policy.npz").stat().st_size < 1 << 20
    _refused(safe, "b2.npy: 9 bytes of data, expected 8")


def test_an_unknown_npy_version_and_a_crafted_header_are_refused(safe):
    header = {"descr": "<f4", "fortran_order": False, "shape": (2,)}
    _replace_member(safe, "b2", _npy(header, b"\0" * 8, version=(3, 0)))
    _refused(safe, "b2.npy: .npy format version (3, 0)")
    _replace_member(safe, "b2", b"\x93NUMPY\x01\x00\x10\x00{'descr': __import__('os')}")
    _refused(safe, "not a readable weights file")


def _edit_metadata(policy: Path, edit) -> None:
    meta = json.loads((policy / "metadata.json").read_text())
    edit(meta)
    (policy / "metadata.json").write_text(json.dumps(meta))


def test_crafted_networks_in_the_metadata_are_refused(safe):
    def layer(i, **kw):
        return lambda m: m["network"]["layers"][i].update(kw)

    cases = [
        (lambda m: m.pop("network"), "network = None"),
        (lambda m: m["network"].update(weights="../../../etc/passwd"), "network.weights"),
        (lambda m: m["network"].update(output="eval"), "network.output = 'eval'"),
        (lambda m: m["network"].update(layers=[]), "a list of 1 to 16 layers"),
        (lambda m: m["network"].update(layers=m["network"]["layers"] * 6), "1 to 16 layers"),
        (layer(0, activation="__import__('os')"), "network.layers[0].activation"),
        (layer(1, outputs=10**12), f"an integer in [1, {MAX_UNITS}]"),
        (layer(1, outputs=True), "network.layers[1].outputs = True"),
        (layer(1, inputs="64"), "network.layers[1].inputs = '64'"),
        (layer(1, inputs=32), "outputs of the layer before"),
        (layer(2, activation="tanh"), "'identity' (the last layer"),
        (layer(0, extra=1), "exactly inputs, outputs, activation"),
        (lambda m: m["action_space"].update(n=3), "the number of actions"),
        (lambda m: m["network"].update(layers=_wide()), "'16,859,138 weights'"),
    ]
    original = (safe / "metadata.json").read_text()
    for edit, fragment in cases:
        (safe / "metadata.json").write_text(original)
        _edit_metadata(safe, edit)
        _refused(safe, str(safe / "metadata.json"), fragment)


def _wide():
    """Layers of 4,096 units: each size allowed, the total (16.9 M weights) too large."""
    sizes = [16, 4096, 4096, 2]
    return [
        {"inputs": i, "outputs": o, "activation": "tanh" if o != 2 else "identity"}
        for i, o in itertools.pairwise(sizes)
    ]


def test_trusted_must_be_a_bool_and_writing_leaves_no_temporary_file(safe, tmp_path):
    marker = tmp_path / "marker"
    raw = crafted_sb3(tmp_path / "raw", marker)
    with pytest.raises(TypeError, match="trusted = 'yes'"):
        LearnedAgent.load(raw, trusted="yes")
    assert not marker.exists()
    assert sorted(p.name for p in safe.iterdir()) == ["metadata.json", "policy.npz"]


def test_unreadable_metadata_is_refused_naming_the_file(safe):
    meta = safe / "metadata.json"
    original = meta.read_text()
    cases = [
        (original[: len(original) // 2], "not valid JSON"),
        (original.replace('"seed": 0', '"seed": NaN'), "NaN is not a number JSON allows"),
        ("[1, 2]", "list, expected a JSON object"),
        ("[" * 100_000 + "]" * 100_000, "not valid JSON"),
        (original.replace('"station": "ev"', '"station": {"a": 1}'), "station = {'a': 1}"),
        (original.replace('"station": "ev"', '"station": "mind"'), "station = 'mind'"),
        (" " * (MAX_METADATA_BYTES + 1) + "{}", "more than 1,048,576"),
    ]
    for text, fragment in cases:
        meta.write_text(text)
        _refused(safe, str(meta), fragment)
    meta.write_bytes(b'{"station": "\xff"}')
    _refused(safe, str(meta), "not valid JSON")


def test_a_crafted_policy_ends_in_one_line_on_the_cli(safe):
    (safe / "policy.npz").write_bytes(b"PK\x03\x04 truncated")
    _one_line_error(_cli("run", "--team", f"learned:{safe}"), str(safe / "policy.npz"))
