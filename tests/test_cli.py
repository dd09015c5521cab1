"""The command line a new user meets: help texts, integer flags, one-line errors, tables
that fit the terminal, ``--json``, and ``calibrate``'s output file."""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import re

import pytest
from rich.console import Console

from regret_search_env.cli import build_parser, cli_entry, main
from regret_search_env.cli.args import int_at_least
from regret_search_env.decision import PRESETS, RegretModel
from regret_search_env.decision.presets import shipped_calibration
from regret_search_env.experiments import calibrate
from regret_search_env.tables import FitTable, fmt_interval, widest_line, wrap_header


def subparsers(parser: argparse.ArgumentParser, prefix: str = ""):
    """Every (name, parser) below ``parser``, depth first."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield f"{prefix}{name}", sub
                yield from subparsers(sub, f"{prefix}{name} ")


ALL = list(subparsers(build_parser()))


def test_the_walk_sees_every_command():
    names = {name for name, _ in ALL}
    assert {"run", "bench", "reproduce", "calibrate", "train", "elicit"} <= names
    assert {"perf env", "perf station", "perf planner", "perf scaling"} <= names


@pytest.mark.parametrize(("name", "parser"), ALL, ids=[n for n, _ in ALL])
def test_every_option_says_what_it_is_and_its_default(name, parser):
    formatter = parser._get_formatter()
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        flag = "/".join(action.option_strings) or action.dest
        assert action.help and action.help.strip(), f"{name} {flag} has no help"
        shown = formatter._expand_help(action)
        default = action.default
        if action.option_strings and not any(default is v for v in (None, False)):
            text = ",".join(default) if isinstance(default, tuple) else str(default)
            assert "default" in shown and text in shown, f"{name} {flag}: {shown!r}"
        elif default is None and action.option_strings and not action.required:
            # None means something ("all cores", "a local cluster"): it must be said
            assert action.choices or "default" in shown or action.nargs == 0, (
                f"{name} {flag}: what does leaving it out mean? {shown!r}"
            )


@pytest.mark.parametrize(("name", "parser"), ALL, ids=[n for n, _ in ALL])
def test_every_integer_option_names_its_range(name, parser):
    """No bare ``type=int``: each integer flag parses with a range that its error names."""
    for action in parser._actions:
        assert action.type is not int, f"{name} {action.option_strings}: bare type=int"


@pytest.mark.parametrize(
    ("argv", "flag", "allowed"),
    [
        (["run", "--seed", "-1"], "--seed", "an integer >= 0"),
        (["run", "--seed", "x"], "--seed", "an integer >= 0"),
        (["bench", "--seeds", "0", "--out", "o"], "--seeds", "an integer >= 1"),
        (["bench", "--jobs", "0", "--out", "o"], "--jobs", "an integer >= 1"),
        (["reproduce", "--seeds", "-3"], "--seeds", "an integer >= 1"),
        (["calibrate", "--candidates", "0"], "--candidates", "an integer >= 1"),
        (["calibrate", "--refine", "-1"], "--refine", "an integer >= 0"),
        (["calibrate", "--search-seeds", "1"], "--search-seeds", "an integer >= 2"),
        (["calibrate", "--verify-seeds", "0"], "--verify-seeds", "an integer >= 2"),
        (["train", "--timesteps", "0", "--out", "o"], "--timesteps", "an integer >= 1"),
        (["elicit", "--steps", "40", "--out", "o"], "--steps", "an integer in [1, 30]"),
    ],
)
def test_a_bad_integer_is_one_line_naming_the_flag(argv, flag, allowed, capsys, tmp_path):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    err = capsys.readouterr().err
    assert exit_.value.code == 2
    assert err.count("\n") == 1 and err.startswith("regret-search: error: ")
    assert f"argument {flag}: " in err and allowed in err and "Traceback" not in err


def test_zero_means_none_where_documented():
    parser = build_parser()
    args = parser.parse_args(["train", "--out", "o", "--checkpoint-freq", "0"])
    assert args.checkpoint_freq == 0
    args = parser.parse_args(["train", "--out", "o", "--checkpoint-every", "0", "--num-cpus", "0"])
    assert args.checkpoint_every == 0 and args.num_cpus == 0


def test_int_at_least_parses_and_refuses():
    parse = int_at_least(2, 5)
    assert parse("2") == 2 and parse("5") == 5
    for bad in ("1", "6", "2.5", "", "two"):
        with pytest.raises(argparse.ArgumentTypeError, match=r"an integer in \[2, 5\]"):
            parse(bad)


def test_a_library_error_is_one_line(capsys):
    assert cli_entry(["run", "--scenario", "nowhere"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("regret-search: error: ")
    assert "nowhere" in err


# -- tables that fit ------------------------------------------------------------------------
def lines_of(text: str) -> list[str]:
    return text.splitlines()


def assert_fits(text: str, width: int) -> None:
    assert text.strip(), "nothing printed"
    assert widest_line(lines_of(text)) <= width, "\n".join(
        line for line in lines_of(text) if len(line) > width
    )
    assert "…" not in text, "a cell or header was cut"


@pytest.mark.parametrize("width", [80, 150])
def test_run_fits_the_terminal(width, monkeypatch, capsys):
    monkeypatch.setenv("COLUMNS", str(width))
    assert main(["run", "--scenario", "low_accuracy_high_cost", "--team", "never"]) == 0
    out = capsys.readouterr().out
    assert_fits(out, width)
    assert "objects_found_pct" in out


@pytest.mark.parametrize("width", [80, 150])
def test_bench_fits_the_terminal(width, monkeypatch, capsys, tmp_path):
    monkeypatch.setenv("COLUMNS", str(width))
    argv = ["bench", "--teams", "regret,ev", "--seeds", "3", "--jobs", "1"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert_fits(out, width)
    for heading in ("found (%)", "avg line", "duration", "mission cost", "incurred cost"):
        assert heading in out  # whole, on one line
    assert "dynamic line" in out


@pytest.mark.parametrize("width", [80, 150])
def test_perf_env_fits_the_terminal(width, monkeypatch, capsys):
    monkeypatch.setenv("COLUMNS", str(width))
    assert main(["perf", "env", "--quick"]) == 0
    out = capsys.readouterr().out
    assert_fits(out, width)
    for scenario in ("high_accuracy_low_cost", "low_accuracy_high_cost", "path_planning"):
        assert scenario in out


def test_perf_planner_fits_80_columns(monkeypatch, capsys):
    monkeypatch.setenv("COLUMNS", "80")
    assert main(["perf", "planner", "--quick"]) == 0
    assert_fits(capsys.readouterr().out, 80)


def render(table: FitTable, width: int) -> str:
    console = Console(width=width, file=io.StringIO(), color_system=None)
    console.print(table)
    return console.file.getvalue()


def wide_table(rows: int = 6, cols: int = 9) -> FitTable:
    t = FitTable("A wide table of intervals", keys=2, transposed_label="metric")
    t.add_column("scenario")
    t.add_column("team")
    for j in range(cols):
        t.add_column(f"metric number {j} (units)")
    for i in range(rows):
        scenario = ("high_accuracy_low_cost", "low_accuracy_high_cost")[i % 2]
        t.add_row(
            scenario, f"team{i}", *(fmt_interval(1234.5 * j, -1.0, 99999.0) for j in range(cols))
        )
    return t


@pytest.mark.parametrize("width", [30, 40, 60, 80, 100, 150, 250])
def test_fit_table_never_overflows_nor_cuts(width):
    text = render(wide_table(), width)
    assert_fits(text, width)
    # every value is there, whole (possibly with its interval on the next line)
    flat = text.replace("\n", " ")
    for j in range(9):
        assert (
            f"{1234.5 * j:.0f}" in flat
            or f"{1234.5 * j:.1f}" in flat
            or f"{1234.5 * j:.2f}" in flat
        )


def test_fit_table_layouts():
    t = FitTable("small")
    t.add_column("team")
    t.add_column("value")
    t.add_row("regret", "1.00")
    assert "┃ team   ┃ value ┃" in render(t, 80)  # 1. as built when it fits
    with pytest.raises(ValueError, match="cells = 1 is out of range"):
        t.add_row("only one")
    wide = wide_table(rows=2, cols=3)
    assert "┃ metric number 0 (units) ┃" in render(wide, 150)  # 1.
    broken = render(wide, 110)  # 2. headers broken over lines
    assert " metric number 0 ┃" in broken and "(units)" not in broken.split("\n")[2]
    grouped = render(wide, 80)  # 4. one table per scenario
    assert "intervals: high_accuracy_low_cost" in grouped
    assert "intervals: low_accuracy_high_cost" in grouped
    one_key = FitTable("many columns", transposed_label="metric")
    one_key.add_column("team")
    for j in range(8):
        one_key.add_column(f"metric {j}")
    for team in ("regret", "ev"):
        one_key.add_row(team, *(fmt_interval(10.0 * j, 1.0, 99.0) for j in range(8)))
    transposed = render(one_key, 80)  # 5. one row per metric
    assert re.search(r"┃ metric\s+┃\s+regret ┃\s+ev ┃", transposed)
    assert "│ metric 7 " in transposed


def test_wrap_header_breaks_at_natural_points():
    assert wrap_header("robot-steps/s", 8) == "robot-\nsteps/s"
    assert wrap_header("floor µs/step", 8) == "floor\nµs/step"
    assert wrap_header("bookkeeping", 4) == "bookkeeping"  # a word stays whole
    assert wrap_header("high_accuracy_low_cost", 14) == "high_accuracy_\nlow_cost"


def test_fmt_interval_is_compact_and_aligned_per_magnitude():
    assert fmt_interval(3.8412, 3.6, 4.07) == "3.84 [3.60, 4.07]"
    assert fmt_interval(669.67, 653.7, 685.64) == "669.7 [653.7, 685.6]"
    assert fmt_interval(-4800.5, -5141.33, -4459.67) == "-4800 [-5141, -4460]"
    assert fmt_interval(90.33, 79.13, 101.53) == "90.33 [79.13, 101.53]"


# -- --json -----------------------------------------------------------------------------
def test_run_json_is_one_object_on_stdout(capsys):
    assert main(["run", "--scenario", "low_accuracy_high_cost", "--team", "never", "--json"]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["scenario"] == "low_accuracy_high_cost" and data["team"] == "never"
    assert data["metrics"]["objects_found_pct"] >= 0 and "┃" not in captured.out


def test_bench_json_is_one_object_on_stdout(capsys, tmp_path):
    argv = ["bench", "--teams", "regret,ev", "--seeds", "2", "--jobs", "1", "--json"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)  # the progress bar went to stderr
    assert data["out"] == str(tmp_path)
    assert {r["team"] for r in data["rows"]} == {"regret", "ev"}
    assert data["rows"] == json.loads((tmp_path / "summary.json").read_text())["rows"]


# -- calibrate --------------------------------------------------------------------------
def sha1(path) -> str:
    return hashlib.sha1(path.read_bytes()).hexdigest()


def test_the_calibrated_preset_is_read_from_the_shipped_calibration():
    record = shipped_calibration()
    assert PRESETS["calibrated"] == record["params"]
    assert record["params"] == json.loads(calibrate.SHIPPED_PATH.read_text())["params"]


def test_calibrate_refuses_to_write_into_the_package(tmp_path, capsys):
    before = sha1(calibrate.SHIPPED_PATH)
    for out in (calibrate.SHIPPED_PATH, calibrate.SHIPPED_PATH.parent / "other.json"):
        argv = ["calibrate", "--candidates", "1", "--refine", "0", "--out", str(out)]
        assert cli_entry([*argv, "--search-seeds", "2", "--verify-seeds", "2"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--out = " in err and "outside the installed package" in err
    assert sha1(calibrate.SHIPPED_PATH) == before
    assert cli_entry(["calibrate", "--out", str(tmp_path)]) == 2  # a directory
    assert "a file path, not a directory" in capsys.readouterr().err
    assert cli_entry(["calibrate", "--out", str(tmp_path / "no" / "c.json")]) == 2
    assert "an existing directory" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"candidates": 0}, r"--candidates = 0 is out of range: expected an integer in \[1, inf\]"),
        ({"search_seeds": 1}, r"--search-seeds = 1 is out of range"),
        ({"verify_seeds": 0}, r"--verify-seeds = 0 is out of range"),
        ({"refine": -1}, r"--refine = -1 is out of range"),
        ({"jobs": 0}, r"--jobs = 0 is out of range"),
    ],
)
def test_calibrate_function_validates_before_running(kwargs, message, tmp_path):
    with pytest.raises(ValueError, match=message):
        calibrate.calibrate(**kwargs, out=tmp_path / "c.json")
    assert not (tmp_path / "c.json").exists()


def test_calibrate_writes_to_out_and_says_where(tmp_path, monkeypatch, capsys):
    """The smallest valid search (16 episodes): the file lands in --out, is usable as a
    profile, the shipped preset is untouched, and the output says where it went."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("COLUMNS", "80")
    before = sha1(calibrate.SHIPPED_PATH)
    argv = ["calibrate", "--candidates", "1", "--refine", "0", "--jobs", "1"]
    assert main([*argv, "--search-seeds", "2", "--verify-seeds", "2"]) == 0
    out = capsys.readouterr().out
    written = tmp_path / "calibration.json"  # the default: the current directory
    assert written.exists() and sha1(calibrate.SHIPPED_PATH) == before
    assert "calibration written to calibration.json" in re.sub(r"\s+", " ", out)
    assert_fits(out, 80)
    result = json.loads(written.read_text())
    assert result["search"]["seeds"] == [0, 1] and result["verification"]["seeds"] == [2, 3]
    margins = result["search"]["margins"].values()
    assert all(abs(m) < 1e9 for m in margins) and any(m != 0 for m in margins)
    model = RegretModel.from_profile(written)
    assert model.params() == {**result["params"]}
    assert [p.name for p in tmp_path.iterdir()] == ["calibration.json"]  # no temporary left
    assert main([*argv, "--search-seeds", "2", "--verify-seeds", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["params"] == result["params"]  # deterministic


# -- the ANSI view ------------------------------------------------------------------------
def test_ansi_view_shows_who_was_served_and_the_line_as_ordered():
    from regret_search_env import regret_search_v0
    from regret_search_env.env.rendering import ANSI_LEGEND, render_ansi

    env = regret_search_v0.parallel_env("low_accuracy_high_cost", render_mode="ansi")
    env.reset(seed=0)
    base = env.unwrapped
    assert "this step: (no step yet)" in env.render() and ANSI_LEGEND in env.render()
    served_seen = 0
    for _ in range(30):
        env.step({a: 1 for a in env.agents})  # everyone asks
        ev = base.history[-1]
        text = env.render()
        assert text.count(ANSI_LEGEND) == (1 if base.step_count <= 1 else 0)
        ordered = " ".join(
            f"{i + 1}:r{r}(p={p:.2f})"
            for i, (r, p) in enumerate(zip(ev.line, ev.line_p, strict=True))
        )
        assert f"line as ordered {ordered or '(empty)'};" in text
        served = " ".join(f"r{r}" for r in ev.services) or "none"
        assert f"served {served}" in text
        if ev.services:
            served_seen += 1
        if ev.rejections:
            assert "turned away " + " ".join(f"r{r}" for r in ev.rejections) in text
        if not base.line:
            assert "line: (nobody waiting after service)" in text
    assert served_seen > 10  # the view names who was served, step after step
    assert ANSI_LEGEND in render_ansi(base, legend=True)
    assert ANSI_LEGEND not in render_ansi(base, legend=False)


def test_run_render_ansi_prints_the_legend_once(monkeypatch, capsys):
    from regret_search_env.env.rendering import ANSI_LEGEND

    monkeypatch.setenv("COLUMNS", "1000")  # no wrapping, to count the legend
    argv = ["run", "--scenario", "low_accuracy_high_cost", "--render", "ansi"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.count(ANSI_LEGEND) == 1 and out.count("this step: asked") > 10
    assert "line: (empty)" not in out


@pytest.mark.parametrize("columns", ["0", "7", "-3", "abc"])
def test_a_silly_columns_value_still_prints_a_readable_table(columns, monkeypatch, capsys):
    from regret_search_env.tables import MIN_WIDTH, make_console

    monkeypatch.setenv("COLUMNS", columns)
    assert make_console().width >= MIN_WIDTH
    assert main(["run", "--scenario", "low_accuracy_high_cost", "--team", "never"]) == 0
    out = capsys.readouterr().out
    assert "objects_found_pct" in out and "…" not in out


def test_elicit_out_under_a_file_is_one_line(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    assert cli_entry(["elicit", "--out", str(tmp_path / "file" / "p.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("regret-search: error: --out = ")


def test_fit_table_text_is_never_markup():
    t = FitTable("title [bold]x[/bold]", caption="cap [i]y")
    t.add_column("k")
    t.add_column("[b]v")
    t.add_row("[bold]a", "1 [2, 3]")
    for width in (40, 80):
        text = render(t, width)
        for shown in ("title [bold]x[/bold]", "cap [i]y", "[b]v", "[bold]a", "1 [2, 3]"):
            assert shown in text
