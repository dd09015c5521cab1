"""The repository stands on its own: it describes its model itself and points nowhere outside.

A clone or an installed package cannot see files kept beside the project, so no tracked file
may refer to an external model description (a path into the parent directory's
``shared`` folder, or the description's file name); the model is described in
``docs/model.md``, whose ten numbered sections are what "docs/model.md section N" in the
code refers to.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# Built from parts so that this file does not match its own patterns.
FORBIDDEN = ("../" + "shared", "SPEC" + ".md")

#: Directories never part of a checkout's sources (used when walking a tree without git).
SKIP_DIRS = frozenset(
    {
        ".git",
        ".venv",
        "venv",
        "__pycache__",
        ".pytest_cache",
        ".ruff_cache",
        ".hypothesis",
        ".ipynb_checkpoints",
        "build",
        "dist",
        "node_modules",
    }
)

#: The ten sections of docs/model.md, in order: a word each title must contain.
MODEL_SECTIONS = (
    "task",
    "beliefs",
    "options and costs",
    "decision models",
    "orderings",
    "time-step",
    "path planning",
    "scenarios",
    "results",
    "evaluation",
)


def tracked_files(root: Path = ROOT) -> list[Path]:
    """Files under version control (``git ls-files``), or every source file of the tree.

    CI runs in a fresh clone, where git lists exactly what is tracked; a tree without git
    (an unpacked sdist, a copy) is walked instead, leaving out caches and virtual
    environments.
    """
    git = shutil.which("git")
    if git is not None and (root / ".git").exists():
        out = subprocess.run([git, "ls-files", "-z"], cwd=root, capture_output=True, check=False)
        if out.returncode == 0:
            names = [n for n in out.stdout.decode("utf-8", "surrogateescape").split("\0") if n]
            return [root / n for n in names if (root / n).is_file()]
    files = []
    for here, dirs, names in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d not in SKIP_DIRS and not d.endswith(".egg-info"))
        files.extend(Path(here) / n for n in sorted(names))
    return files


def text_of(path: Path) -> str | None:
    """The file's text, or ``None`` for a binary file (a zip, a png)."""
    data = path.read_bytes()
    if b"\0" in data:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


def outside_references(files: list[Path], root: Path = ROOT) -> list[str]:
    """``path:line: text`` for every line that names something outside the repository."""
    found = []
    for path in files:
        text = text_of(path)
        if text is None or not any(f in text for f in FORBIDDEN):
            continue
        for number, line in enumerate(text.splitlines(), start=1):
            if any(f in line for f in FORBIDDEN):
                found.append(f"{path.relative_to(root)}:{number}: {line.strip()[:160]}")
    return found


def test_the_file_list_is_real():
    files = tracked_files()
    names = {p.relative_to(ROOT).as_posix() for p in files}
    # The scan sees the package, the tools, the tests, the notebooks and the docs.
    assert {"README.md", "pyproject.toml", "tests/conftest.py"} <= names
    assert any(n.startswith("regret_search_env/") and n.endswith(".py") for n in names)
    assert any(n.startswith("notebooks/") and n.endswith(".ipynb") for n in names)
    assert not any("__pycache__" in n or n.startswith(".git/") for n in names)


def test_no_tracked_file_refers_outside_the_repository():
    found = outside_references(tracked_files())
    assert not found, (
        "these lines refer to files outside the repository (cite docs/model.md instead):\n"
        + "\n".join(found)
    )


def test_the_scan_finds_what_it_looks_for(tmp_path):
    """The same scan on a crafted tree without git: it reports each offending line."""
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "a.py").write_text('"""As in ' + FORBIDDEN[1] + ' section 5."""\nx = 1\n')
    (tmp_path / "README.md").write_text("ok\nsee [it](" + FORBIDDEN[0] + "/x)\n")
    (tmp_path / "clean.md").write_text("docs/model.md section 5\n")
    (tmp_path / "blob.bin").write_bytes(b"\0" + FORBIDDEN[1].encode())  # binary: ignored
    (tmp_path / ".venv").mkdir()
    (tmp_path / ".venv" / "lib.py").write_text(FORBIDDEN[1])  # not a source directory
    found = outside_references(tracked_files(tmp_path), tmp_path)
    assert found == [
        f"README.md:2: see [it]({FORBIDDEN[0]}/x)",
        f'pkg/a.py:1: """As in {FORBIDDEN[1]} section 5."""',
    ]


def test_model_description_has_the_ten_numbered_sections():
    path = ROOT / "docs" / "model.md"
    assert path.is_file(), "docs/model.md is missing"
    text = path.read_text(encoding="utf-8")
    headings = re.findall(r"^## (\d+)\. (.+)$", text, flags=re.M)
    assert [int(n) for n, _ in headings] == list(range(1, 11)), headings
    for (_, title), word in zip(headings, MODEL_SECTIONS, strict=True):
        assert word in title.lower(), (title, word)
    # What the code does not do yet is said apart, so that nothing claims more than it does.
    assert re.search(r"^## Planned changes \(not yet implemented\)$", text, flags=re.M)
