"""The README's commands and examples work as written, and its links and the site's pages exist."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
README = (ROOT / "README.md").read_text()
#: Markdown files under docs/ that are not pages of the site (docs/conf.py excludes them).
NOT_PAGES = {"long_description.md"}
#: Folders under docs/ that hold templates and build inputs or outputs, not pages.
BUILT = ("_build", "_templates", "api/generated", "notebooks")


def bash_blocks():
    return re.findall(r"```bash\n(.*?)```", README, flags=re.S)


def test_readme_opens_with_the_two_setup_commands():
    first, second = bash_blocks()[:2]
    assert first.strip().endswith("regret-search reproduce")
    assert "pytest" in second
    assert README.index(first) < README.index("## Quickstart")


def test_ci_runs_exactly_the_readme_test_command():
    test_command = bash_blocks()[1].strip()
    ci = (ROOT / ".ci" / "run").read_text()
    assert test_command in ci.splitlines()


def test_python_examples_run_as_written(capsys):
    for block in re.findall(r"```python\n(.*?)```", README, flags=re.S):
        exec(compile(block, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "regret:" in out and "ev:" in out


def _long_description() -> tuple[str, str]:
    """pyproject's ``readme`` file (a plain path or ``{ file = ... }``) and its text."""
    pyproject = (ROOT / "pyproject.toml").read_text()
    line = re.search(r"^readme\s*=\s*(.+)$", pyproject, flags=re.M)[1]
    path = re.search(r'"([^"]+\.md)"', line)[1]
    return path, (ROOT / path).read_text()


def relative_links(text):
    """Link and image targets of Markdown or HTML ``text`` that are not absolute URLs."""
    targets = re.findall(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)", text)  # [x](t), ![x](t)
    targets += re.findall(r"^\s*\[[^\]]+\]:\s*(\S+)", text, flags=re.M)  # [x]: t
    targets += re.findall(r"""(?:src|href)\s*=\s*["']([^"']+)""", text, flags=re.I)
    return [t for t in targets if not re.match(r"https?://", t)]


def test_long_description_has_no_relative_links():
    # A package index shows the long description without the repository's files: a
    # relative link or image there is broken. Only absolute http(s) targets may appear.
    path, text = _long_description()
    assert path != "README.md"
    assert relative_links(text) == [], f"{path} has relative links"
    # The check finds the README's own relative links (why it is not the one used).
    assert "docs/environment.md" in relative_links(README)
    assert relative_links('<img src="a.png"> [b](https://x.org/b)\n[c]: ../c.md') == [
        "../c.md",
        "a.png",
    ]


def test_long_description_quickstart_is_the_readme_one():
    _, text = _long_description()
    pattern = r"## Quickstart\n\n```python\n(.*?)```"
    assert re.search(pattern, text, re.S)[1] == re.search(pattern, README, re.S)[1]
    for figure in ("pareto.png", "queue_timeline.png", "path.png", "fatigue_trend.png"):
        assert figure in text


def local_target(page: Path, target: str) -> Path | None:
    """The file a relative link ``target`` of ``page`` points at (``None``: not a file link)."""
    path = target.split("#", 1)[0]
    if not path or re.match(r"[a-z][a-z0-9+.-]*:", path):  # an anchor only, or mailto: etc.
        return None
    return (page.parent / path).resolve()


def test_readme_links_point_at_existing_files():
    targets = relative_links(README)
    # The front door links into the site's pages: the environment, the model, the results.
    for page in ("docs/environment.md", "docs/model.md", "docs/results.md", "docs/cli.md"):
        assert page in targets, page
    missing = [t for t in targets if not local_target(ROOT / "README.md", t).exists()]
    assert missing == [], f"README.md links to files that do not exist: {missing}"
    # And the check itself catches a broken one.
    assert not local_target(ROOT / "README.md", "docs/no_such_page.md#x").exists()
    assert local_target(ROOT / "README.md", "#how-to-cite") is None


def site_pages() -> set[str]:
    """The site's source pages, as toctree entries (relative to docs/, without the suffix)."""
    pages = set()
    for path in DOCS.rglob("*"):
        rel = path.relative_to(DOCS).as_posix()
        if path.suffix in {".md", ".rst"} and not rel.startswith(BUILT) and rel not in NOT_PAGES:
            pages.add(rel.rsplit(".", 1)[0])
    return pages


def toctree_entries(page: str) -> list[tuple[str, bool]]:
    """The entries of every toctree of ``page`` (relative to docs/): (entry, is a glob)."""
    path = next(DOCS.glob(page + ".*"))
    text = path.read_text(encoding="utf-8")
    entries = []
    base = Path(page).parent
    for block in re.findall(r"```\{toctree\}\n(.*?)```", text, flags=re.S):
        is_glob = ":glob:" in block
        for line in block.splitlines():
            line = line.strip()
            if line and not line.startswith(":"):
                entry = re.sub(r"^.*<(.+)>$", r"\1", line)  # "Title <entry>"
                entries.append(((base / entry).as_posix().removeprefix("./"), is_glob))
    return entries


def test_every_page_is_in_the_toctree_and_every_entry_exists():
    pages = site_pages()
    listed = set()
    for page in sorted(pages):
        for entry, is_glob in toctree_entries(page):
            if is_glob:  # the rendered notebooks: a copy made by docs/conf.py at build time
                assert entry == "notebooks/*", entry
                assert sorted((ROOT / "notebooks").glob("*.ipynb")), "no notebook to list"
                continue
            assert entry in pages, f"{page} lists {entry}, which is not a page"
            listed.add(entry)
    unlisted = pages - listed - {"index"}
    assert unlisted == set(), f"pages in no toctree: {sorted(unlisted)}"
    # The guide pages that took over the README's sections are among them.
    for page in ("environment", "results", "cli", "guide/install", "guide/learned"):
        assert page in listed, page


def test_links_between_pages_point_at_existing_files():
    broken = []
    for page in sorted(site_pages()):
        path = next(DOCS.glob(page + ".*"))
        for target in relative_links(path.read_text(encoding="utf-8")):
            file = local_target(path, target)
            if file is not None and not file.exists():
                broken.append(f"{page}: {target}")
    assert broken == []
