"""The tutorial notebooks run top to bottom in a fresh kernel and are stored without outputs.

Every ``notebooks/*.ipynb`` is picked up, so a new notebook (``04_...``) is tested without
touching this file.

* :func:`test_notebook_stored_without_outputs` (fast, plain JSON): outputs are stripped in
  git, no execution counts or run metadata, a title cell first, and a first code cell of
  parameters that reads ``REGRET_SEARCH_FULL``.
* :func:`test_notebook_runs` (``slow``): executes the notebook with nbclient in a fresh
  ``python3`` kernel, from a temporary working directory, with the default (small)
  settings (``REGRET_SEARCH_FULL`` is removed from the kernel's environment). Any cell
  error fails it. The kernel must be *this* interpreter: jupyter_client starts a kernel
  spec whose command is ``python`` with ``sys.executable``, and a probe cell checks that the
  kernel's ``sys.prefix`` is the test process's (a user-level ``python3`` kernel spec
  pointing at another interpreter would fail here, with both paths in the message). A
  warning the notebook's own code raises inside the kernel is printed to the cell's
  ``stderr``; that fails the test too.

Set ``REGRET_SEARCH_NB_OUT=DIR`` to keep the executed copies (with their outputs) in
``DIR`` for inspection; the stored notebooks are never modified.

Warnings in the test process. The project turns every warning into an error; driving a
kernel can make the jupyter stack warn about itself. With the versions pinned in
``constraints.txt`` none does (checked with ``-W always``); ``JUPYTER_WARNINGS`` filters,
by message and category, the two that other supported versions and platforms are known to
raise, and nothing else.
"""

from __future__ import annotations

import json
import os
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK_DIR = ROOT / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
#: Seconds any one cell may take (a whole notebook takes well under a minute).
CELL_TIMEOUT = 300

#: Filters for warnings of the jupyter stack itself, raised in the test process.
JUPYTER_WARNINGS = (
    # Older jupyter_core 5.x releases announce, whenever jupyter paths are read (the kernel
    # spec lookup), its move to platformdirs unless JUPYTER_PLATFORM_DIRS is set.
    "ignore:Jupyter is migrating its paths to use standard platformdirs:DeprecationWarning",
    # pyzmq on Windows, whose default Proactor event loop lacks add_reader (nbclient's
    # asyncio loop talks to the kernel through zmq).
    "ignore:Proactor event loop does not implement add_reader:RuntimeWarning",
)
#: How ``warnings.showwarning`` prints a warning: ``file:line: SomeWarning: message``.
WARNING_LINE = re.compile(r":\d+: \w*Warning: ")
_PROBE = "import json, sys\nprint(json.dumps({'prefix': sys.prefix, 'executable': sys.executable}))"


def _ids(path: Path) -> str:
    return path.name


def test_notebooks_exist():
    """Guard the parametrisation below: an empty glob would silently test nothing."""
    names = {p.name for p in NOTEBOOKS}
    assert {"01_quickstart.ipynb", "02_reproduce_paper.ipynb", "03_decision_models.ipynb"} <= names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids)
def test_notebook_stored_without_outputs(path):
    """Outputs are stripped in git: no outputs, no execution counts, no run metadata."""
    nb = json.loads(path.read_text(encoding="utf-8"))
    assert nb.get("nbformat") == 4
    cells = nb["cells"]
    dirty = []
    for i, cell in enumerate(cells):
        if cell["cell_type"] == "code":
            if cell.get("outputs"):
                dirty.append(f"cell {i}: outputs")
            if cell.get("execution_count") is not None:
                dirty.append(f"cell {i}: execution_count")
        if "execution" in cell.get("metadata", {}):
            dirty.append(f"cell {i}: execution timings in its metadata")
        if cell.get("attachments"):
            dirty.append(f"cell {i}: attachments")
    if "widgets" in nb.get("metadata", {}):
        dirty.append("notebook metadata: widget state")
    assert not dirty, f"{path.name} is stored with outputs: " + ", ".join(dirty)
    assert cells and cells[0]["cell_type"] == "markdown", "a notebook starts with a title cell"
    code = ["".join(c["source"]) for c in cells if c["cell_type"] == "code"]
    assert code and "REGRET_SEARCH_FULL" in code[0], (
        "the first code cell holds the parameters and reads REGRET_SEARCH_FULL"
    )


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids)
@pytest.mark.filterwarnings(JUPYTER_WARNINGS[0])
@pytest.mark.filterwarnings(JUPYTER_WARNINGS[1])
def test_notebook_runs(path, tmp_path, monkeypatch):
    """Execute the notebook top to bottom in a fresh kernel of this interpreter."""
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    monkeypatch.delenv("REGRET_SEARCH_FULL", raising=False)
    nb = nbformat.read(path, as_version=4)
    nb.cells.insert(0, nbformat.v4.new_code_cell(_PROBE))  # which interpreter runs it?
    client = nbclient.NotebookClient(
        nb,
        kernel_name="python3",
        timeout=CELL_TIMEOUT,
        resources={"metadata": {"path": str(tmp_path)}},  # the kernel's working directory
    )
    try:
        client.execute()
    finally:
        keep = os.environ.get("REGRET_SEARCH_NB_OUT")
        if keep:
            executed = nbformat.from_dict(nb)
            executed.cells.pop(0)
            Path(keep).mkdir(parents=True, exist_ok=True)
            nbformat.write(executed, Path(keep) / path.name)
    probe = json.loads(nb.cells[0].outputs[0]["text"])
    assert os.path.realpath(probe["prefix"]) == os.path.realpath(sys.prefix), (
        f"the kernel ran {probe['executable']}, not this interpreter ({sys.executable})"
    )
    warned = [
        f"cell {i}: {line.strip()}"
        for i, cell in enumerate(nb.cells)
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
        if out.get("output_type") == "stream" and out.get("name") == "stderr"
        for line in out.get("text", "").splitlines()
        if WARNING_LINE.search(line)
    ]
    assert not warned, f"{path.name} emits warnings:\n" + "\n".join(warned)


def test_warning_line_pattern():
    """The stderr check recognises what ``warnings`` prints, and not ordinary text."""
    assert WARNING_LINE.search("/x/y.py:12: DeprecationWarning: old")
    assert WARNING_LINE.search("<ipython-input-1>:3: UserWarning: hmm")
    assert not WARNING_LINE.search("step 3: asked [1, 2]; Warning signs: none")
