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
