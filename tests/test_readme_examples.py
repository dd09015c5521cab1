"""Every example of the README runs as written, each in a fresh process, without a warning.

The README's ```bash and ```python blocks are extracted in order and run one by one in a
fresh subprocess, all in one temporary working directory (so a later block sees what an
earlier one wrote, as a reader following the README would: ``learned:runs/ppo_halc`` is
the policy that the training block saved):

* a ``python`` block runs as ``python -W error -c BLOCK`` (any warning is an error);
* a ``bash`` block runs as ``bash -euo pipefail -c BLOCK`` with the running venv's bin
  directory first on ``PATH`` (so ``regret-search`` is the venv's console script).

A block fails the test on a non-zero exit, or on "Traceback" or "Warning" in its stderr.

Conventions (documented here, used sparingly in the README):

* ``<!-- skip-test: REASON -->`` on the line before a block: the block is not run (it
  installs the package, needs a cluster, asks a person questions). Every skip gives a
  reason, and the test checks there are only a few.
* Full-size runs are shrunk by the substitutions in :data:`SUBSTITUTIONS`, applied to every
  ``bash`` block: ``--seeds 30`` -> ``--seeds 2``, ``--timesteps N`` -> ``--timesteps 256``,
  ``perf TARGET`` -> ``perf TARGET --quick``, and ``source .venv/bin/activate`` activates
  the venv running this test. ``train`` still runs with its progress bar (SB3's, which
  needs tqdm and rich), and ``run --record`` records its GIF in full (about 25 s: the
  longest example).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
VENV_BIN = Path(sys.executable).parent
#: (pattern, replacement) applied in order to every bash block before it runs.
SUBSTITUTIONS: tuple[tuple[str, str], ...] = (
    (r"--seeds 30\b", "--seeds 2"),
    (r"--timesteps \d+", "--timesteps 256"),
    (r"(regret-search perf (?:station|env|planner|scaling))\b", r"\1 --quick"),
    (r"source \.venv/bin/activate", f"source {VENV_BIN}/activate"),
)
_BLOCK = re.compile(
    r"(?:<!-- skip-test: (?P<skip>[^>]*?) -->\n)?```(?P<lang>bash|python)\n(?P<body>.*?)```", re.S
)


def readme_blocks(text: str = README) -> list[dict[str, object]]:
    """The README's bash and python blocks in order: lang, body, line, skip reason."""
    return [
        {
            "lang": m["lang"],
            "body": m["body"],
            "line": text.count("\n", 0, m.start("body")) + 1,
            "skip": m["skip"],
        }
        for m in _BLOCK.finditer(text)
    ]


def shrink(body: str) -> str:
    """A bash block with :data:`SUBSTITUTIONS` applied."""
    for pattern, replacement in SUBSTITUTIONS:
        body = re.sub(pattern, replacement, body)
    return body


def test_block_extraction_and_substitutions() -> None:
    text = (
        "a\n<!-- skip-test: slow -->\n```bash\nregret-search bench --seeds 30 --out x\n```\n"
        "```python\nprint(1)\n```\n```text\nnot code\n```\n"
    )
    blocks = readme_blocks(text)
    assert [(b["lang"], b["skip"], b["line"]) for b in blocks] == [
        ("bash", "slow", 4),
        ("python", None, 7),
    ]
    assert shrink("bench --seeds 30 --out x") == "bench --seeds 2 --out x"
    assert shrink("train --timesteps 2000000 --seed 0") == "train --timesteps 256 --seed 0"
    assert shrink("regret-search perf env  # x") == "regret-search perf env --quick  # x"
    assert shrink("--seeds 300") == "--seeds 300"  # only the full-size 30


def test_readme_skips_few_blocks_and_says_why() -> None:
    blocks = readme_blocks()
    skipped = [b for b in blocks if b["skip"] is not None]
    assert all(str(b["skip"]).strip() for b in skipped)
    assert len(skipped) <= 4 < len(blocks) - len(skipped)
    # The commands a new user types right after the set-up are all exercised.
    ran = "\n".join(str(b["body"]) for b in blocks if b["skip"] is None)
    for command in ("source .venv/bin/activate", "regret-search train", "--record", "bench"):
        assert command in ran


def _run(block: dict[str, object], cwd: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env["PATH"] = f"{VENV_BIN}{os.pathsep}{env.get('PATH', '')}"
    env.pop("REGRET_SEARCH_FULL", None)
    env["COLUMNS"] = "120"
    body = str(block["body"])
    if block["lang"] == "python":
        cmd = [sys.executable, "-W", "error", "-c", body]
    else:
        cmd = ["bash", "-euo", "pipefail", "-c", shrink(body)]
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_every_readme_example_runs(tmp_path: Path) -> None:
    ran, trained = 0, False
    for block in readme_blocks():
        if block["skip"] is not None:
            continue
        done = _run(block, tmp_path)
        where = f"README.md line {block['line']} ({block['lang']})"
        assert done.returncode == 0, f"{where} exited {done.returncode}:\n{done.stderr[-3000:]}"
        for bad in ("Traceback", "Warning"):
            assert bad not in done.stderr, f"{where} printed a {bad}:\n{done.stderr[-3000:]}"
        if "regret-search train" in str(block["body"]):  # with its progress bar, to the end
            assert "100%" in done.stdout + done.stderr, f"{where}: no progress bar"
            trained = True
        ran += 1
    assert ran >= 8 and trained
    # What the examples promise is there: the GIF, the bench's figures, a trained policy.
    assert (tmp_path / "ep.gif").stat().st_size > 10_000
    for name in ("pareto.png", "queue_timeline.png", "summary.json"):
        assert (tmp_path / "runs" / "cmp" / name).is_file()
    assert (tmp_path / "runs" / "fatigue" / "fatigue_trend.png").is_file()
    assert (tmp_path / "runs" / "ppo_halc" / "metadata.json").is_file()
