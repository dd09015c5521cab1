"""How the studies run: :class:`RunOptions`, built once by the CLI, handed to every bench."""

from __future__ import annotations

import dataclasses
import io
import os

import pytest
from rich.console import Console

from regret_search_env.cli import cli_entry, main
from regret_search_env.cli.main import build_parser
from regret_search_env.cli.study import run_options, scenarios
from regret_search_env.experiments import bench
from regret_search_env.experiments.bench import BenchSpec
from regret_search_env.experiments.options import RunOptions
from regret_search_env.experiments.studies import common
from regret_search_env.experiments.studies.factorial import run_factorial
from regret_search_env.experiments.studies.sensitivity import run_sensitivity

LOW = "low_accuracy_high_cost"


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("jobs", 0, r"jobs = 0 is out of range: expected an integer in \[1, inf\]"),
        ("jobs", 2.0, r"jobs = 2.0 is out of range: expected an integer"),
        ("jobs", True, r"jobs = True is out of range"),
        ("backend", "dask", r"backend = 'dask' is out of range: expected one of 'process', 'ray'"),
        ("backend", None, r"backend = None is out of range"),
        ("ray_address", 6379, r"ray_address = 6379 is out of range: expected an address"),
        ("console", "stderr", r"console = 'stderr' is out of range: expected a rich"),
        ("progress", "no", r"progress = 'no' is out of range: expected True or False"),
    ],
)
def test_a_bad_option_is_refused_by_name(field: str, value: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        RunOptions(**{field: value})


def test_the_defaults_are_run_bench_s_and_the_options_are_frozen() -> None:
    import inspect

    options = RunOptions()
    defaults = inspect.signature(bench.run_bench).parameters
    for f in dataclasses.fields(RunOptions):
        assert getattr(options, f.name) == defaults[f.name].default, f.name
    assert options.workers == (os.cpu_count() or 1) and RunOptions(jobs=3).workers == 3
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.jobs = 2  # type: ignore[misc]
    assert RunOptions.of(None) == options
    given = RunOptions(jobs=2)
    assert RunOptions.of(given) is given
    with pytest.raises(ValueError, match=r"options = \{'jobs': 1\} is out of range"):
        RunOptions.of({"jobs": 1})  # type: ignore[arg-type]


def test_run_variants_hands_every_option_to_run_bench(tmp_path, monkeypatch) -> None:
    """Each bench gets the options as given (the CPU cores where ``jobs`` is None)."""
    seen: list[dict[str, object]] = []

    def fake_bench(spec: BenchSpec, out: object, **kwargs: object) -> dict[str, object]:
        seen.append({"out": out, **kwargs})
        return {}

    monkeypatch.setattr(common, "run_bench", fake_bench)
    console = Console(file=io.StringIO())
    spec = BenchSpec(scenarios=(LOW,), teams=("ev",), n_seeds=1)
    given = RunOptions(jobs=3, ray_address="10.0.0.1:6379", console=console, progress=False)
    common.run_variants(tmp_path, {"a": spec, "b": spec}, given)
    fields = {f.name: getattr(given, f.name) for f in dataclasses.fields(RunOptions)}
    assert seen == [{"out": tmp_path / name, **fields} for name in ("a", "b")]
    seen.clear()
    common.run_variants(tmp_path, {"a": spec})
    assert seen == [
        {
            "out": tmp_path / "a",
            **{f: getattr(RunOptions(), f) for f in fields},
            "jobs": os.cpu_count() or 1,
        }
    ]
    with pytest.raises(ValueError, match=r"options = 2 is out of range: expected a RunOptions"):
        common.run_variants(tmp_path / "never", {"a": spec}, 2)  # type: ignore[arg-type]
    assert not (tmp_path / "never").exists()


def test_the_cli_builds_the_options_it_was_given() -> None:
    console = Console(file=io.StringIO())
    argv = ["study", "factorial", "--out", "o", "--jobs", "3", "--backend", "ray"]
    args = build_parser().parse_args([*argv, "--ray-address", "auto", "--no-progress"])
    assert run_options(args, console) == RunOptions(
        jobs=3, backend="ray", ray_address="auto", console=console, progress=False
    )
    args = build_parser().parse_args(["study", "choices", "--out", "o"])
    assert run_options(args, console) == RunOptions(console=console)


@pytest.mark.parametrize(
    ("study", "default", "quick"),
    [
        ("factorial", "high_accuracy_low_cost,low_accuracy_high_cost", None),
        (
            "planners",
            "path_planning,high_accuracy_low_cost,low_accuracy_high_cost",
            "path_planning,low_accuracy_high_cost",
        ),
        (
            "learned-front",
            "high_accuracy_low_cost,low_accuracy_high_cost",
            "high_accuracy_low_cost",
        ),
    ],
)
def test_the_cli_reads_the_scenarios(study: str, default: str, quick: str | None) -> None:
    """``--scenario`` when given, else the study's ``--quick`` scenarios, else its default."""
    parse = build_parser().parse_args
    assert list(scenarios(parse(["study", study, "--out", "o"]))) == default.split(",")
    quick_got = list(scenarios(parse(["study", study, "--quick", "--out", "o"])))
    assert quick_got == (quick or default).split(",")
    given = parse(["study", study, "--quick", "--scenario", LOW, "--out", "o"])
    assert list(scenarios(given)) == [LOW]


#: Every study command: its module is the name with ``_`` for ``-``, its function ``run_<module>``.
STUDIES = (
    "choices",
    "factorial",
    "planners",
    "robustness",
    "front",
    "sensitivity",
    "learned-front",
)


@pytest.mark.parametrize("study", STUDIES)
def test_every_study_command_passes_the_options(study, tmp_path, monkeypatch, capsys) -> None:
    import importlib

    module = study.replace("-", "_")
    mod = importlib.import_module(f"regret_search_env.experiments.studies.{module}")
    got: dict[str, object] = {}

    def fake(*args: object, **kwargs: object) -> dict[str, object]:
        got.update(kwargs)
        return {"study": study}

    monkeypatch.setattr(mod, f"run_{module}", fake)
    argv = ["study", study, "--jobs", "3", "--no-progress", "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    assert '"study": "' + study + '"' in capsys.readouterr().out
    options = got["options"]
    assert isinstance(options, RunOptions) and isinstance(options.console, Console)
    assert dataclasses.replace(options, console=None) == RunOptions(jobs=3, progress=False)
    assert not {"jobs", "backend", "ray_address", "console", "progress"} & set(got)


def test_a_bad_jobs_value_is_refused_by_name_before_anything_runs(tmp_path, capsys) -> None:
    with pytest.raises(ValueError, match=r"jobs = -1 is out of range"):
        run_factorial(tmp_path / "x", options=RunOptions(jobs=-1))
    with pytest.raises(SystemExit) as exit_:
        cli_entry(["study", "factorial", "--jobs", "0", "--out", str(tmp_path / "x")])
    assert exit_.value.code == 2 and "--jobs: 0 is out of range" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_the_options_change_how_a_study_runs_not_what_it_writes(tmp_path) -> None:
    """No progress bars, or another console: the same summary; the notices still printed."""
    kw = {"n_seeds": 2, "scenarios": (LOW,)}
    quiet, loud = io.StringIO(), io.StringIO()
    silent = RunOptions(jobs=1, progress=False, console=Console(file=quiet, width=150))
    a = run_factorial(tmp_path / "a", options=silent, **kw)
    b = run_factorial(
        tmp_path / "b", options=RunOptions(jobs=1, console=Console(file=loud, width=150)), **kw
    )
    assert (tmp_path / "a" / "summary.json").read_bytes() == (
        tmp_path / "b" / "summary.json"
    ).read_bytes()
    assert (tmp_path / "a" / "table.md").read_bytes() == (tmp_path / "b" / "table.md").read_bytes()
    assert a["run"]["episodes"] == b["run"]["episodes"] == 8
    assert f"teams: {tmp_path / 'a' / 'teams'}/" in quiet.getvalue()
    assert "━" in loud.getvalue() and "━" not in quiet.getvalue()  # the progress bar


def test_benches_side_by_side_get_the_options_and_write_the_same_summary(tmp_path) -> None:
    """A grid's cells in a pool of 2 (one bench per worker) or one after the other: the same."""
    kw = {"n_seeds": 2, "rows": (-1.5, -10.0), "cols": (0.5, 0.7)}
    run_sensitivity(tmp_path / "pool", options=RunOptions(jobs=2, progress=False), **kw)
    run_sensitivity(tmp_path / "turn", options=RunOptions(jobs=1, progress=False), **kw)
    assert (tmp_path / "pool" / "summary.json").read_bytes() == (
        tmp_path / "turn" / "summary.json"
    ).read_bytes()
    # Resumed in the pool: each worker's notices reach the console given, no progress bar.
    text = io.StringIO()
    pooled = RunOptions(jobs=2, progress=False, console=Console(file=text, width=150))
    again = run_sensitivity(tmp_path / "pool", options=pooled, **kw)
    printed = text.getvalue()
    assert f"slope=-1.5,a=0.5: {tmp_path / 'pool' / 'slope=-1.5,a=0.5'}/" in printed
    assert printed.count("resuming: 4 runs found") == 4 and again["run"]["episodes"] == 0
    assert "━" not in printed
