"""The built wheel installs on its own, outside the checkout, and its command works.

A wheel (not an editable install) is built from a copy of the checkout and installed into
a fresh venv in a temporary directory. The venv sees this test's installed dependencies
through a ``.pth`` line (a path line is only appended to ``sys.path``: the editable
install's own ``.pth`` finder in that directory is not run), so ``regret_search_env``
can only come from the wheel. From a working directory outside the checkout the venv's
``regret-search`` console script then runs ``reproduce --seeds 2`` and a tiny ``train``.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
#: Not part of the source a wheel is built from.
IGNORED = (".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", ".*_cache", "runs")


def _clean_env() -> dict[str, str]:
    """The environment without anything that would put the checkout on ``sys.path``."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    return {**env, "PYTHONWARNINGS": "error", "COLUMNS": "100"}


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("wheel")
    source = tmp / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(*IGNORED))
    cmd = [sys.executable, "-m", "pip", "wheel", str(source), "--no-deps", "-q"]
    if importlib.util.find_spec("setuptools") is not None:  # build offline with it
        cmd += ["--no-build-isolation", "--no-index"]
    cmd += ["-w", str(tmp / "dist")]
    subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=tmp, timeout=120)
    (found,) = (tmp / "dist").glob("regret_search_env-*.whl")
    return found


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("venv") / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(root)], check=True)
    python = root / "bin" / "python"
    purelib = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    # this test's dependencies: the site-packages directories it imports from
    ours = [sysconfig.get_paths()["purelib"]]
    ours += [p for p in sys.path if Path(p).name == "site-packages" and p not in ours]
    (Path(purelib) / "test_dependencies.pth").write_text("".join(f"{p}\n" for p in ours))
    cmd = [sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps"]
    cmd += ["--no-index", "-q", str(wheel)]
    subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=120)
    return root


def test_wheel_holds_only_the_package_and_its_data(wheel):
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        info = next(n for n in names if n.endswith(".dist-info/top_level.txt"))
        top_level = z.read(info).decode().split()
        entry_points = z.read(info.replace("top_level.txt", "entry_points.txt")).decode()
    assert top_level == ["regret_search_env"]
    assert {n.split("/")[0] for n in names if ".dist-info/" not in n} == {"regret_search_env"}
    assert not any(n.startswith(("baselines", "tests")) for n in names)
    assert "regret-search = regret_search_env.cli:cli_entry" in entry_points
    for data in (
        "regret_search_env/py.typed",
        "regret_search_env/decision/calibration.json",
        "regret_search_env/policies/README.md",
        "regret_search_env/policies/ppo_high_accuracy_low_cost/policy.npz",
        "regret_search_env/policies/ppo_high_accuracy_low_cost/metadata.json",
        "regret_search_env/policies/ppo_low_accuracy_high_cost/policy.npz",
    ):
        assert data in names, data


def test_the_package_comes_from_the_wheel(venv, tmp_path):
    code = "import regret_search_env, sys; print(regret_search_env.__file__)"
    proc = subprocess.run(
        [str(venv / "bin" / "python"), "-c", code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=_clean_env(),
        check=True,
    )
    where = Path(proc.stdout.strip()).resolve()
    assert where.is_relative_to(venv.resolve()) and "site-packages" in where.parts
    assert not where.is_relative_to(ROOT)
    # the repository's scripts folder is no importable package of the install
    proc = subprocess.run(
        [str(venv / "bin" / "python"), "-c", "import baselines.cli"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=_clean_env(),
    )
    assert proc.returncode != 0 and "ModuleNotFoundError" in proc.stderr


def _command(venv: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    proc = subprocess.run(
        [str(venv / "bin" / "regret-search"), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=_clean_env(),
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr, proc.stderr
    return proc


def test_reproduce_and_train_from_the_installed_command(venv, tmp_path):
    _command(venv, "reproduce", "--seeds", "2", "--jobs", "1", "--out", "rep", cwd=tmp_path)
    for name in ("summary.json", "table.md"):
        assert (tmp_path / "rep" / name).is_file(), name
    for rule in ("declared", "all_cells"):
        for name in ("summary.json", "runs.jsonl", "table.md", "pareto.png"):
            assert (tmp_path / "rep" / rule / name).is_file(), f"{rule}/{name}"
    train = ["train", "--timesteps", "256", "--n-envs", "1", "--checkpoint-freq", "0"]
    proc = _command(venv, *train, "--no-progress", "--out", "policy", cwd=tmp_path)
    assert "trained for" in proc.stdout
    code = (
        "from regret_search_env.agents.learned import LearnedAgent, read_metadata; "
        "LearnedAgent.load('policy'); print(read_metadata('policy')['command'])"
    )
    proc = subprocess.run(
        [str(venv / "bin" / "python"), "-c", code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=_clean_env(),
        check=True,
    )
    assert proc.stdout.startswith("regret-search train --algo ppo")
