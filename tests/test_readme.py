"""The README's commands and examples work as written."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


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
    # The check finds the README's own relative figure links (why it is not the one used).
    assert "docs/figures/pareto.png" in relative_links(README)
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
