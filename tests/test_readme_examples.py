"""Every example of the README and of the documentation pages runs as written, without a warning.

The README keeps the set-up and a quickstart; the other examples live on the site's pages
(:data:`PAGES`). Each page's ```bash and ```python blocks are extracted in order and run one
by one in a fresh subprocess, all in one temporary working directory per page (so a later
block sees what an earlier one of the same page wrote, as a reader following the page would:
``learned:runs/ppo_halc`` is the policy that the training block saved):

* a ``python`` block runs as ``python -W error -c BLOCK`` (any warning is an error);
* a ``bash`` block runs as ``bash -euo pipefail -c BLOCK`` with the running venv's bin
  directory first on ``PATH`` (so ``regret-search`` is the venv's console script).

A block fails the test on a non-zero exit, or on "Traceback" or "Warning" in its stderr.
A page whose examples need an optional extra is skipped (``pytest.importorskip``) when that
extra is not installed.

Conventions (documented here, used sparingly on the pages):

* ``<!-- skip-test: REASON -->`` on the line before a block: the block is not run (it
  installs the package, needs a cluster, asks a person questions). Every skip gives a
  reason, and the test checks there are only a few.
* Full-size runs are shrunk by the substitutions in :data:`SUBSTITUTIONS`, applied to every
  ``bash`` block: ``--seeds 30`` -> ``--seeds 2``, ``--timesteps N`` -> ``--timesteps 256``,
  ``perf TARGET`` -> ``perf TARGET --quick``, and ``source .venv/bin/activate`` activates
  the venv running this test. ``train`` still runs with its progress bar (SB3's, which
  needs tqdm and rich), and ``run --record`` records its GIF in full (about 25 s: the
  longest example).
* Every page with a code block is either in :data:`PAGES` or in :data:`NOT_RUN` with the
  reason, so a new page's examples cannot go untested unnoticed.
* A page on a third-party client may allow, by message, a warning that client gives about
  itself (:class:`Page`); no other warning is allowed.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import pytest

ROOT = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.executable).parent


class Page(NamedTuple):
    """How a page's examples run: the extras they need, the third-party warnings they allow.

    ``extras`` are top-level modules of optional extras (the page is skipped without them).
    ``allow`` are ``python -W`` filters (``ignore:MESSAGE:CATEGORY``), each for one warning a
    third-party client gives about itself, by the start of its message; every other warning
    of a python block is still an error. ``log_lines`` are patterns of whole stderr lines a
    client's logger prints with "Warning" in them (a bash block's stderr is checked after
    those lines are dropped).
    """

    extras: tuple[str, ...] = ()
    allow: tuple[str, ...] = ()
    log_lines: tuple[str, ...] = ()


RL = ("stable_baselines3", "supersuit", "torch", "tqdm", "rich")
#: The pages whose examples run, in the order a reader meets them.
PAGES: dict[str, Page] = {
    "README.md": Page(),
    "docs/index.md": Page(),
    "docs/guide/install.md": Page(),
    "docs/environment.md": Page(),
    "docs/guide/decisions.md": Page(),
    "docs/guide/human.md": Page(),
    "docs/guide/learned.md": Page(RL),
    "docs/guide/batched.md": Page(),
    "docs/guide/performance.md": Page(),
    "docs/results.md": Page(),
    "docs/cli.md": Page(),
    "docs/integrations/index.md": Page(),
    # pettingzoo.test imports PettingZoo's Classic envs by their deprecated module path.
    "docs/integrations/pettingzoo.md": Page(
        allow=("ignore:The old environment creation API:DeprecationWarning",)
    ),
    "docs/integrations/sb3.md": Page(RL),
    # RLlib 2.5x logs a deprecation of its own RLModule constructor while it builds PPO.
    "docs/integrations/rllib.md": Page(
        ("ray", "torch"),
        log_lines=(r".*\tWARNING rl_module\.py:\d+ -- DeprecationWarning: `RLModule\(config=.*",),
    ),
    # TorchRL 0.15 deprecates its own weight updaters at import, and says it is tested with
    # PettingZoo 1.24.3 (the page says so too).
    "docs/integrations/torchrl.md": Page(
        ("torchrl", "tensordict", "torch"),
        allow=(
            "ignore:Creating :DeprecationWarning",
            "ignore:PettingZoo in TorchRL is tested using:UserWarning",
        ),
    ),
}
#: Pages with code blocks that are not run here, and why.
NOT_RUN: dict[str, str] = {
    "docs/integrations/tianshou.md": (
        "Tianshou conflicts with the pins: a venv of its own, checked by hand with "
        "docs/integrations/tianshou_check.py"
    ),
    "docs/integrations/agilerl.md": (
        "AgileRL conflicts with the pins: a venv of its own, checked by hand with "
        "docs/integrations/agilerl_check.py"
    ),
    "docs/long_description.md": (
        "the package index's text, not a page: its quickstart is the README's "
        "(tests/test_readme.py checks they are the same)"
    ),
}
#: Files each page's examples must leave in their working directory: what the page promises.
PROMISED: dict[str, tuple[str, ...]] = {
    "docs/cli.md": (
        "ep.gif",
        "runs/cmp/pareto.png",
        "runs/cmp/queue_timeline.png",
        "runs/cmp/summary.json",
        "runs/fatigue/fatigue_trend.png",
    ),
    "docs/results.md": ("runs/fatigue/fatigue_trend.png", "results/reproduce"),
    "docs/guide/learned.md": ("runs/ppo_halc/metadata.json", "runs/ppo_halc/policy.npz"),
    "docs/integrations/rllib.md": ("runs/rllib_halc/metadata.json",),
}
#: (pattern, replacement) applied in order to every bash block before it runs.
SUBSTITUTIONS: tuple[tuple[str, str], ...] = (
    (r"--seeds 30\b", "--seeds 2"),
    (r"--timesteps \d+", "--timesteps 256"),
    (r"(regret-search perf (?:station|env|planner|scaling|vector))\b(?! --quick)", r"\1 --quick"),
    (r"source \.venv/bin/activate", f"source {VENV_BIN}/activate"),
)
_BLOCK = re.compile(
    r"(?:<!-- skip-test: (?P<skip>[^>]*?) -->\n)?```(?P<lang>bash|python)\n(?P<body>.*?)```", re.S
)


def readme_blocks(text: str) -> list[dict[str, object]]:
    """The bash and python blocks of a page's ``text`` in order: lang, body, line, skip reason."""
    return [
        {
            "lang": m["lang"],
            "body": m["body"],
            "line": text.count("\n", 0, m.start("body")) + 1,
            "skip": m["skip"],
        }
        for m in _BLOCK.finditer(text)
    ]


def page_blocks(page: str) -> list[dict[str, object]]:
    """The blocks of the page ``page`` (a path relative to the repository)."""
    return readme_blocks((ROOT / page).read_text(encoding="utf-8"))


def shrink(body: str) -> str:
    """A bash block with :data:`SUBSTITUTIONS` applied."""
    for pattern, replacement in SUBSTITUTIONS:
        body = re.sub(pattern, replacement, body)
    return body


def pages_with_code() -> list[str]:
    """README.md and every Markdown file of ``docs/`` (not built ones) with a bash/python block."""
    skip = ("docs/_build/", "docs/api/generated/", "docs/notebooks/")
    docs = (p.relative_to(ROOT).as_posix() for p in (ROOT / "docs").rglob("*.md"))
    pages = ["README.md", *sorted(page for page in docs if not page.startswith(skip))]
    return [page for page in pages if page_blocks(page)]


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
    assert shrink("regret-search perf env --quick") == "regret-search perf env --quick"
    assert shrink("--seeds 300") == "--seeds 300"  # only the full-size 30


def test_every_page_with_examples_is_run_or_says_why_not() -> None:
    with_code = set(pages_with_code())
    assert with_code <= set(PAGES) | set(NOT_RUN), sorted(with_code - set(PAGES) - set(NOT_RUN))
    assert not set(PAGES) & set(NOT_RUN)
    for page in (*PAGES, *NOT_RUN):
        assert (ROOT / page).is_file(), page
        assert page in with_code, f"{page} has no bash or python block left"
    assert all(reason.strip() for reason in NOT_RUN.values())
    for page, how in PAGES.items():  # each allowed warning is one message of one category
        for spec in how.allow:
            action, message, category = spec.split(":")
            assert action == "ignore" and message.strip() and category.endswith("Warning"), page


def test_pages_skip_few_blocks_and_say_why() -> None:
    blocks = [(page, b) for page in PAGES for b in page_blocks(page)]
    skipped = [b for _, b in blocks if b["skip"] is not None]
    assert all(str(b["skip"]).strip() for b in skipped)
    assert len(skipped) <= 10 < len(blocks) - len(skipped)
    for page in PAGES:  # every page runs at least one block
        assert any(b["skip"] is None for b in page_blocks(page)), page
    # The commands a new user types right after the set-up are all exercised.
    ran = "\n".join(str(b["body"]) for _, b in blocks if b["skip"] is None)
    for command in ("source .venv/bin/activate", "regret-search train", "--record", "bench"):
        assert command in ran
    # The README's quickstart is among them.
    readme = page_blocks("README.md")
    assert any("make_team" in str(b["body"]) and b["skip"] is None for b in readme)


def _run(
    block: dict[str, object], cwd: Path, allow: tuple[str, ...] = ()
) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env["PATH"] = f"{VENV_BIN}{os.pathsep}{env.get('PATH', '')}"
    env.pop("REGRET_SEARCH_FULL", None)
    env["COLUMNS"] = "120"
    body = str(block["body"])
    if block["lang"] == "python":
        cmd = [sys.executable, "-W", "error", *(f"-W{spec}" for spec in allow), "-c", body]
    else:
        cmd = ["bash", "-euo", "pipefail", "-c", shrink(body)]
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


@pytest.mark.slow
@pytest.mark.timeout(900)
@pytest.mark.parametrize("page", list(PAGES))
def test_every_example_runs(page: str, tmp_path: Path) -> None:
    for module in PAGES[page].extras:
        pytest.importorskip(module, reason=f"{page}'s examples need {module} (an extra)")
    ran = 0
    for block in page_blocks(page):
        if block["skip"] is not None:
            continue
        done = _run(block, tmp_path, PAGES[page].allow)
        where = f"{page} line {block['line']} ({block['lang']})"
        assert done.returncode == 0, f"{where} exited {done.returncode}:\n{done.stderr[-3000:]}"
        stderr = "\n".join(
            line
            for line in done.stderr.splitlines()
            if not any(re.fullmatch(p, line) for p in PAGES[page].log_lines)
        )
        for bad in ("Traceback", "Warning"):
            assert bad not in stderr, f"{where} printed a {bad}:\n{stderr[-3000:]}"
        if "regret-search train --algo" in str(block["body"]):  # with its progress bar, to the end
            assert "100%" in done.stdout + done.stderr, f"{where}: no progress bar"
        if page == "README.md" and "make_team" in str(block["body"]):
            assert "regret:" in done.stdout and "ev:" in done.stdout, done.stdout
        ran += 1
    assert ran >= 1
    # What the examples promise is there: the GIF, the bench's figures, a trained policy.
    for name in PROMISED.get(page, ()):
        assert (tmp_path / name).exists(), f"{page}: no {name}"
    if page == "docs/cli.md":
        assert (tmp_path / "ep.gif").stat().st_size > 10_000
