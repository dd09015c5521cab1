"""The documentation site builds with warnings as errors, and its key pages say what they should.

CI builds it here: ``sphinx-build -W --keep-going -n`` (nitpicky), so a broken
cross-reference, a stale API name in a docstring or a page, a missing figure or a notebook
that no longer parses fails the suite. The build runs in a subprocess (autodoc imports every
module, and may mock missing extras; neither should leak into this process) into a temporary
directory, never into the checkout's ``docs/_build``.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

DOCS_EXTRA = "needs the 'docs' extra: pip install 'regret-search-env[docs]'"
for _module in ("sphinx", "myst_nb", "furo", "sphinxarg"):
    pytest.importorskip(_module, reason=DOCS_EXTRA)

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
INTEGRATIONS = ("pettingzoo", "sb3", "rllib", "torchrl", "tianshou", "agilerl")
#: The user guide's pages (``docs/guide/``), which hold what the README used to.
GUIDE = ("install", "decisions", "human", "learned", "performance")

pytestmark = pytest.mark.slow


def sphinx_build(src: Path, out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    """Run ``sphinx-build -W --keep-going -n -b html`` with this checkout first on the path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-n", "-q", "-b", "html"]
    return subprocess.run(
        [*command, *extra, str(src), str(out)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def text_of(page: Path) -> str:
    """The visible text of a built page's article (tags dropped, entities kept as written).

    Highlighted code is split into ``<span>`` tokens: those go without a space, so
    ``regret_search_v0.parallel_env`` reads as written; every other tag becomes a space.
    """
    html = page.read_text(encoding="utf-8")
    body = html[html.find("<article") :]
    body = re.sub(r"</?(span|em|code)\b[^>]*>", "", body)
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", body))


@contextlib.contextmanager
def exclusive(lock: Path) -> Iterator[None]:
    """Hold an exclusive lock on the file ``lock`` (POSIX ``flock``; no lock elsewhere)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: xdist workers may build twice
        yield
        return
    with open(lock, "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The site, built once per test run, however many xdist workers share this module.

    Two builds at once would write autosummary's generated pages in ``docs/api/generated``
    side by side, so the workers of one run (whose temporary directories share a parent)
    take turns under a lock and the later ones reuse the first one's build.
    """
    base = tmp_path_factory.getbasetemp()
    shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    out = shared / "docs-site"
    with exclusive(shared / "docs-site.lock"):
        if not (out / "built.ok").is_file():
            done = sphinx_build(DOCS, out, "-d", str(shared / "docs-doctrees"))
            assert done.returncode == 0, f"the docs build failed:\n{done.stdout}\n{done.stderr}"
            (out / "built.ok").write_text("ok\n", encoding="utf-8")
    return out


def test_the_site_builds_without_a_warning(site):
    for page in ("index", "environment", "model", "results", "tutorials", "cli", "api/index"):
        assert (site / f"{page}.html").is_file(), page
    for page in GUIDE:
        assert (site / "guide" / f"{page}.html").is_file(), page
    for name in INTEGRATIONS:
        assert (site / "integrations" / f"{name}.html").is_file(), name


def test_home_page_has_install_quickstart_and_links(site):
    text = text_of(site / "index.html")
    assert "pip install -q -c constraints.txt -e" in text
    assert "regret_search_v0.parallel_env" in text and "make_team" in text
    html = (site / "index.html").read_text(encoding="utf-8")
    for target in ("environment.html", "model.html", "api/index.html", "cli.html"):
        assert f'href="{target}' in html, target


def test_environment_page_is_the_pettingzoo_card(site):
    text = text_of(site / "environment.html")
    for fact in (
        "Parallel API",
        "Discrete(2)",
        "robot_0",
        "robot_9",
        "(16,)",
        "Observation space",
        "Rewards",
        "Starting state",
        "Episode end",
        "Arguments",
        "Version history",
    ):
        assert fact in text, fact
    # The observation table lists every field the environment has, in order.
    from regret_search_env.env.observation import FATIGUE_FIELD, OBSERVATION_FIELDS

    names = [f[0] for f in (*OBSERVATION_FIELDS, FATIGUE_FIELD)]
    table = text[text.index("Observation space") : text.index("Rewards ¶")]
    for index, name in enumerate(names):  # a row "idx name range meaning" each
        assert re.search(rf" {index} {name} ", table), (index, name)
    # Its cross-references to the API resolved into links.
    html = (site / "environment.html").read_text(encoding="utf-8")
    assert "regret_search_env.env.regret_search.html#regret_search_env.env" in html


def test_model_page_is_docs_model_md(site):
    text = text_of(site / "model.html")
    first_heading = next(
        line
        for line in (DOCS / "model.md").read_text(encoding="utf-8").splitlines()
        if line.startswith("# ")
    )
    assert first_heading[2:].strip().replace("`", "") in text
    for number in range(1, 11):
        assert re.search(rf"\b{number}\.? ", text), number


def test_api_reference_documents_the_public_objects(site):
    generated = site / "api" / "generated"
    env_page = (generated / "regret_search_env.env.regret_search.html").read_text("utf-8")
    for name in ("RegretSearchEnv", "RegretSearchEnv.metrics", "ResetNeededError"):
        assert f'id="regret_search_env.env.regret_search.{name}"' in env_page, name
    # The docstring's Gymnasium-style "## Section" lines are headings, not text.
    assert "## " not in text_of(generated / "regret_search_env.env.regret_search.html")
    assert '<p class="rubric">Observation Space</p>' in env_page
    # decision/fit.py is hidden by the function decision.fit; its page is still the module's.
    fit_page = (generated / "regret_search_env.decision.fit.html").read_text("utf-8")
    assert 'id="regret_search_env.decision.fit.FitResult"' in fit_page
    assert 'id="regret_search_env.decision.fit.fit"' in fit_page
    # A reference to a re-exported name links to where the object is documented.
    decision = (generated / "regret_search_env.decision.html").read_text("utf-8")
    assert (
        'href="regret_search_env.decision.models.html#regret_search_env.decision.models.RegretModel"'
        in decision
    )
    assert (generated / "regret_search_env.cli.html").is_file()


def test_cli_reference_is_generated_from_the_parser(site):
    text = text_of(site / "cli.html")
    from regret_search_env.cli import build_parser

    html = (site / "cli.html").read_text(encoding="utf-8")

    def walk(parser, prefix):
        """Every sub-command's id on the page and every one of its option strings."""
        for action in parser._actions:
            if action.help == "==SUPPRESS==" or action.dest == "help":
                continue  # sphinx-argparse leaves out -h/--help
            for option in action.option_strings:
                assert option in text, (prefix, option)
            if hasattr(action, "choices") and isinstance(action.choices, dict):
                for name, sub in action.choices.items():
                    anchor = f"{prefix}-{name}"
                    assert f'href="#{anchor}"' in html, anchor
                    walk(sub, anchor)

    walk(build_parser(), "regret-search")
    assert 'href="#regret-search-perf-scaling"' in html  # a sub-sub-command


def test_results_page_shows_every_figure(site):
    html = (site / "results.html").read_text(encoding="utf-8")
    for figure in sorted((DOCS / "figures").glob("*.png")):
        assert f"_images/{figure.name}" in html, figure.name
        assert (site / "_images" / figure.name).is_file()


def test_results_tables_keep_each_interval_on_one_line(site):
    # docs/conf.py joins "[low, high]" in a table row with a no-break space; the page's
    # source keeps a plain space.
    html = (site / "results.html").read_text(encoding="utf-8")
    cells = re.findall(r"<td>(.*?)</td>", html, flags=re.S)
    intervals = [c for c in cells if re.search(r"\[[+-]?[\d.]+,", c)]
    assert len(intervals) > 20
    for cell in intervals:
        assert re.search(r"\[[+-]?[\d.]+,\xa0[+-]?[\d.]+\]", cell), cell
        assert not re.search(r"\[[+-]?[\d.]+, [+-]?[\d.]+\]", cell), cell
    assert re.search(r"\[[+-]?[\d.]+, [+-]?[\d.]+\]", (DOCS / "results.md").read_text("utf-8"))
    css = (site / "_static" / "custom.css").read_text(encoding="utf-8")
    assert "table.docutils td" in css


def test_guide_pages_hold_the_readme_sections(site):
    # What the README used to hold, each on its page of the site.
    facts = {
        "guide/install.html": ("source .venv/bin/activate", "constraints.txt", "torchrl 0.15.0"),
        "guide/decisions.html": ("brute_force", "learned:PATH", "Departures from the paper"),
        "guide/human.html": ("FatigueModel", "Fitting a regret model", "me.json.partial"),
        "guide/learned.html": ("--credit team", "convert-policy", "--num-env-runners"),
        "guide/performance.html": ("regret-search perf scaling", "bit-identical"),
        "environment.html": ("MEMORY_LIMIT_BYTES", "max_cycles", "stop_rule", "mission_cost"),
        "cli.html": ("bench.lock", "runs.jsonl.fragment-*", "--record ep.gif"),
        "results.html": ("mission cost", "smallest margin", "the team that asks nobody"),
        "tutorials.html": ("01_quickstart", "05_human_in_the_model", "REGRET_SEARCH_FULL=1"),
    }
    for page, expected in facts.items():
        text = text_of(site / page)
        for fact in expected:
            assert fact in text, (page, fact)


def test_notebooks_are_rendered_without_outputs_run(site):
    notebooks = sorted((ROOT / "notebooks").glob("*.ipynb"))
    assert notebooks
    tutorials = (site / "tutorials.html").read_text(encoding="utf-8")
    for notebook in notebooks:
        page = site / "notebooks" / f"{notebook.stem}.html"
        assert page.is_file(), notebook.name
        assert f"notebooks/{notebook.stem}.html" in tutorials
        code_cells = sum(
            c["cell_type"] == "code" for c in json.loads(notebook.read_text("utf-8"))["cells"]
        )
        # Every code cell is shown, none with an output (nothing was executed).
        html = page.read_text(encoding="utf-8")
        assert html.count("cell_input") == code_cells, notebook.name
        assert "cell_output" not in html, notebook.name


def test_integration_pages_say_what_is_tested(site):
    for name in INTEGRATIONS:
        text = text_of(site / "integrations" / f"{name}.html")
        tested = name in {"pettingzoo", "sb3", "rllib", "torchrl"}
        assert ("Status: tested" in text) == tested, name
        assert ("recipe, not run by CI" in text) == (not tested), name
        assert "regret_search_v0" in text, name


def test_a_stale_reference_fails_the_build(tmp_path):
    """The gate itself: a reference to a name that does not exist fails the build.

    A one-page site under the real configuration (``-c docs``) refers to real objects (ours
    and numpy's: they exist, so without pages to link to they are shown as code) and to two
    names that do not exist: the build fails, and its warnings name exactly those two.
    """
    src = tmp_path / "src"
    src.mkdir()
    (src / "index.md").write_text(
        "# Probe\n\n"
        "{py:func}`regret_search_env.agents.make_team`, {py:class}`numpy.ndarray`,\n"
        "{py:func}`regret_search_env.agents.make_teams`, {py:func}`numpy.no_such_function`\n",
        encoding="utf-8",
    )
    done = sphinx_build(src, tmp_path / "out", "-c", str(DOCS))
    assert done.returncode != 0
    warnings = [line for line in done.stderr.splitlines() if "WARNING" in line]
    assert len(warnings) == 2, done.stderr
    assert "reference target not found: regret_search_env.agents.make_teams" in warnings[0]
    assert "reference target not found: numpy.no_such_function" in warnings[1]
