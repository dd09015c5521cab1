"""Recorders and figures of regret_search_env.figures: documented keys, consistent data, images."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from regret_search_env import figures as plots
from regret_search_env.figures import fatigue as fatigue_figure
from regret_search_env.figures import gif, pareto, timeline

TIMELINE_KEYS = {
    "scenario",
    "team",
    "seed",
    "n_robots",
    "service_rate",
    "max_steps",
    "n_steps",
    "steps",
    "metrics",
}
STEP_KEYS = {
    "step",
    "line",
    "line_p",
    "requests",
    "accepted",
    "services",
    "rejections",
    "overtaken",
    "admissions",
}
PATH_KEYS = {
    "scenario",
    "team",
    "seed",
    "robot",
    "step",
    "region_shape",
    "horizon",
    "kappa",
    "c_wrong",
    "expected_cost",
    "finalised",
    "objects",
    "visited_path",
    "current",
    "planned_path",
    "metrics",
}
#: A small path-planning problem (the scenario's 20 x 20, h = 50 would be slower).
SMALL_PATH = {"region_shape": (8, 8), "n_objects": 8, "horizon": 8}


@pytest.fixture(scope="module")
def timelines() -> dict[str, dict]:
    """Paired 25-step timelines of the regret and ev teams, where overtaking happens."""
    return {
        team: plots.record_queue_timeline("high_accuracy_low_cost", team, seed=0, max_steps=25)
        for team in ("regret", "ev")
    }


@pytest.fixture(scope="module")
def snapshot() -> dict:
    return plots.record_path("path_planning", "regret", seed=0, at_step=12, **SMALL_PATH)


def _check_png(path: Path, min_size: tuple[int, int] = (300, 200)) -> None:
    assert path.is_file() and path.stat().st_size > 1000
    with Image.open(path) as img:
        assert img.format == "PNG"
        assert img.width >= min_size[0] and img.height >= min_size[1]
        pixels = np.asarray(img.convert("RGB")).reshape(-1, 3).astype(np.int32)
    packed = (pixels[:, 0] << 16) | (pixels[:, 1] << 8) | pixels[:, 2]
    assert np.unique(packed).size > 50, "the figure looks blank"


# -- recorders -----------------------------------------------------------------------------
def test_queue_timeline_keys_and_consistency(timelines: dict[str, dict]) -> None:
    for team, tl in timelines.items():
        assert set(tl) == TIMELINE_KEYS
        assert tl["team"] == team and tl["seed"] == 0
        assert tl["n_steps"] == len(tl["steps"]) == 25
        assert tl["metrics"]["duration_steps"] == 25
        k = tl["service_rate"]
        for i, s in enumerate(tl["steps"], start=1):
            assert set(s) == STEP_KEYS
            assert s["step"] == i
            assert len(s["line"]) == len(s["line_p"])
            assert len(set(s["line"])) == len(s["line"])
            assert all(0 <= r < tl["n_robots"] for r in s["line"])
            assert all(0.0 <= p <= 1.0 for p in s["line_p"])
            assert s["services"] == s["line"][:k]
            assert set(s["overtaken"]) <= set(s["line"])
            assert not set(s["rejections"]) & set(s["line"])
            for r, pos in s["admissions"]:
                assert r in s["requests"] and s["line"][pos - 1] == r
        json.dumps(tl)  # plain JSON values only
    # The paired runs of this seed exercise the dynamic line.
    assert any(s["overtaken"] for tl in timelines.values() for s in tl["steps"])


def test_queue_timeline_runs_to_the_end_and_forwards_overrides() -> None:
    tl = plots.record_queue_timeline(
        "low_accuracy_high_cost", "always", seed=3, n_robots=2, region_shape=(3, 3), n_objects=3
    )
    assert tl["n_robots"] == 2
    assert tl["n_steps"] == len(tl["steps"]) == tl["metrics"]["duration_steps"]
    assert tl["n_steps"] < tl["max_steps"]  # it ended by itself, not by truncation


def test_record_path_keys_and_shapes(snapshot: dict) -> None:
    assert set(snapshot) == PATH_KEYS
    h, w = snapshot["region_shape"]
    assert (h, w) == (8, 8)
    for name in ("expected_cost", "finalised", "objects"):
        assert np.asarray(snapshot[name]).shape == (h, w)
    assert snapshot["step"] == 12
    visited = snapshot["visited_path"]
    assert visited[0] == [0, 0] and visited[-1] == snapshot["current"]
    assert len({tuple(c) for c in visited}) == len(visited)  # the walk never repeats a cell
    plan = snapshot["planned_path"]
    assert 1 <= len(plan) <= snapshot["horizon"]
    assert all(0 <= r < h and 0 <= c < w for r, c in plan)
    assert snapshot["current"] not in plan[:1]
    assert int(np.sum(snapshot["objects"])) == 8
    finalised = np.asarray(snapshot["finalised"])
    assert all(finalised[r, c] for r, c in visited[:-1] if [r, c] != snapshot["current"])
    cost = np.asarray(snapshot["expected_cost"])
    assert (cost <= 0).all() and (cost >= snapshot["c_wrong"]).all()
    json.dumps(snapshot)


def test_record_path_default_step_is_a_third_of_the_cells() -> None:
    snap = plots.record_path(
        "path_planning", "ev", seed=1, region_shape=(6, 6), n_objects=4, horizon=4
    )
    assert snap["step"] == 36 // 3


# -- figures -------------------------------------------------------------------------------
def test_plot_pareto(tmp_path: Path) -> None:
    rows = []
    for scenario, shift in (("high_accuracy_low_cost", 0.0), ("low_accuracy_high_cost", -40.0)):
        for team, services, found in (("regret", 440.0, 78.0), ("ev", 340.0, 67.0)):
            rows.append(
                {
                    "scenario": scenario,
                    "team": team,
                    "n_seeds": 30,
                    "metrics": {
                        "human_services": {
                            "mean": services + 3 * shift,
                            "ci95": [services + 3 * shift - 20, services + 3 * shift + 20],
                        },
                        "objects_found_pct": {
                            "mean": found + shift,
                            "ci95": [found + shift - 3, found + shift + 3],
                        },
                    },
                }
            )
    out = plots.plot_pareto(rows, tmp_path / "sub" / "pareto.png")
    assert out == tmp_path / "sub" / "pareto.png"
    _check_png(out)
    with pytest.raises(ValueError, match="at least one"):
        plots.plot_pareto([], tmp_path / "empty.png")


def test_pareto_names_learned_teams_by_what_differs() -> None:
    """learned:PATH loses the directory the policies share; other teams keep their names."""
    root = "learned:/abs/out/policies/high_accuracy_low_cost"
    names = pareto.short_team_names(
        ["ev", f"{root}/seed=0/lambda=0.1", f"{root}/seed=1/lambda=0.2"]
    )
    assert names == {
        "ev": "ev",
        f"{root}/seed=0/lambda=0.1": "learned:seed=0/lambda=0.1",
        f"{root}/seed=1/lambda=0.2": "learned:seed=1/lambda=0.2",
    }
    assert pareto.short_team_names(["learned:runs/ppo/hi"]) == {"learned:runs/ppo/hi": "learned:hi"}
    mixed = pareto.short_team_names(["learned:/a/x", "learned:b/x"])  # no common directory
    assert mixed == {"learned:/a/x": "learned:/a/x", "learned:b/x": "learned:b/x"}


def test_pareto_with_a_study_of_policies_names_them_in_a_legend(tmp_path: Path) -> None:
    """Dozens of learned teams with long absolute paths: no point labels, a legend beside the
    axes, no layout warning (the suite turns warnings into errors)."""
    rows = [
        {
            "scenario": "high_accuracy_low_cost",
            "team": f"learned:{tmp_path}/policies/seed={i % 2}/lambda={i / 100:g}",
            "n_seeds": 30,
            "metrics": {
                "human_services": {"mean": 8.0 * i, "ci95": [8.0 * i - 5, 8.0 * i + 5]},
                "objects_found_pct": {"mean": 20.0 + i, "ci95": [18.0 + i, 22.0 + i]},
            },
        }
        for i in range(pareto.MAX_LABELLED_TEAMS * 4)
    ]
    out = plots.plot_pareto(rows, tmp_path / "many.png")
    _check_png(out)
    few = plots.plot_pareto(rows[: pareto.MAX_LABELLED_TEAMS], tmp_path / "few.png")
    _check_png(few)


def test_plot_queue_timeline(timelines: dict[str, dict], tmp_path: Path) -> None:
    out = plots.plot_queue_timeline(timelines, tmp_path / "queue.png", max_steps=20)
    _check_png(out, min_size=(800, 500))
    single = plots.plot_queue_timeline({"ev": timelines["ev"]}, tmp_path / "one.png")
    _check_png(single)
    # A saved (JSON round-tripped) timeline draws the same way.
    loaded = json.loads(json.dumps(timelines))
    _check_png(plots.plot_queue_timeline(loaded, tmp_path / "loaded.png"))


def test_plot_path(snapshot: dict, tmp_path: Path) -> None:
    out = plots.plot_path(snapshot, tmp_path / "path.png")
    _check_png(out, min_size=(400, 400))
    # The end of an episode: nothing left to plan.
    done = dict(snapshot, planned_path=[])
    _check_png(plots.plot_path(done, tmp_path / "done.png"))


# -- animation -----------------------------------------------------------------------------
def test_record_gif(tmp_path: Path) -> None:
    out = plots.record_gif(
        "high_accuracy_low_cost",
        "regret",
        seed=0,
        path=tmp_path / "ep.gif",
        max_steps=6,
        n_robots=3,
    )
    with Image.open(out) as img:
        assert img.format == "GIF"
        assert img.n_frames == 7  # after reset, then one frame per step
        assert img.width > 200 and img.height > 100


def test_record_gif_subsamples(tmp_path: Path) -> None:
    out = plots.record_gif(
        "high_accuracy_low_cost",
        "ev",
        seed=0,
        path=tmp_path / "short.gif",
        max_frames=3,
        fps=2,
        n_robots=2,
        max_steps=8,
    )
    with Image.open(out) as img:
        assert img.n_frames == 3
        assert img.info.get("duration") == 500


def test_frame_steps_keeps_the_ends() -> None:
    assert gif._frame_steps(5, 80) == set(range(6))
    picks = gif._frame_steps(1000, 80)
    assert {0, 1000} <= picks and len(picks) <= 80
    with pytest.raises(ValueError, match="max_frames"):
        gif._frame_steps(10, 1)


# -- readability of the figures ------------------------------------------------------------
def test_queue_timeline_window_and_refusals(timelines: dict[str, dict], tmp_path: Path) -> None:
    steps = timeline._window_steps(timelines["regret"], start=5, max_steps=10)
    assert [s["step"] for s in steps] == list(range(5, 15))
    assert timeline._window_steps(timelines["regret"], start=100, max_steps=10) == []
    # A window past the episode's end still draws (the overview) and says so.
    _check_png(plots.plot_queue_timeline(timelines, tmp_path / "late.png", start=100))
    for bad in ({"start": 0}, {"max_steps": 0}, {"smooth": -1}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            plots.plot_queue_timeline(timelines, tmp_path / "bad.png", **bad)
    with pytest.raises(ValueError, match="max_steps"):
        plots.plot_queue_timeline(timelines, tmp_path / "bad.png", max_steps=2.5)


def test_rolling_mean_is_trailing_and_exact() -> None:
    assert timeline._rolling_mean([], 3).size == 0
    np.testing.assert_allclose(timeline._rolling_mean([2, 4, 6, 8], 2), [2, 3, 5, 7])
    np.testing.assert_allclose(timeline._rolling_mean([1, 2, 3], 10), [1, 1.5, 2])


def test_fatigue_bins_need_enough_seeds() -> None:
    assert fatigue_figure._bin_threshold(30, 10, 0.75) == 23  # the share is the stricter
    assert fatigue_figure._bin_threshold(30, 25, 0.75) == 25  # the count is the stricter
    assert (
        fatigue_figure._bin_threshold(3, 10, 0.75) == 3
    )  # fewer seeds than min_seeds: all of them
    assert fatigue_figure._bin_threshold(1, 10, 0.0) == 1


def test_fatigue_trend_refuses_bad_thresholds(tmp_path: Path) -> None:
    trend = {"bin_steps": 10, "teams": {"ev": {"bins": []}}}
    with pytest.raises(ValueError, match="min_share"):
        plots.plot_fatigue_trend(trend, tmp_path / "x.png", min_share=1.5)
    with pytest.raises(ValueError, match="min_seeds"):
        plots.plot_fatigue_trend(trend, tmp_path / "x.png", min_seeds=0)


def test_pareto_labels_cover_no_point_and_no_other_label() -> None:
    from matplotlib.figure import Figure
    from matplotlib.text import Text

    # Six points crowded together, as at small n: labels must find free places.
    fig = Figure(figsize=(6, 4), layout="constrained")
    ax = fig.add_subplot()
    points = []
    for i, (x, y) in enumerate([(10, 50), (11, 50.5), (10.5, 49), (12, 51), (9, 50), (10, 52)]):
        ax.errorbar(x, y, xerr=0.3, yerr=0.4, fmt="o", ms=9)
        points.append((float(x), float(y), f"team{i}", "#d62728"))
    ax.set_xlim(0, 25)
    ax.set_ylim(30, 70)
    pareto._place_labels(fig, ax, points)
    renderer = fig.canvas.get_renderer()
    for t in ax.texts:  # placed where the saved figure draws them
        t.update_positions(renderer)
    labels = [Text.get_window_extent(t, renderer) for t in ax.texts]  # text, not leader
    markers = [line.get_window_extent(renderer) for line in ax.lines]
    frame = ax.get_window_extent(renderer)
    assert len(labels) == len(points)
    for i, box in enumerate(labels):
        assert not any(box.overlaps(m) for m in markers), f"label {i} covers a marker"
        assert not any(box.overlaps(o) for o in labels[:i] + labels[i + 1 :])
        assert frame.contains(box.x0, box.y0) and frame.contains(box.x1, box.y1)
        px, py = ax.transData.transform(points[i][:2])
        near = box.expanded(1.0, 1.0).padded(60 * fig.dpi / 72)  # the farthest offset tried
        assert near.contains(px, py), f"label {i} is not beside its point"


def test_gif_frames_share_one_palette(tmp_path: Path) -> None:
    from rich.console import Console

    console = Console(file=__import__("io").StringIO(), width=100)
    out = plots.record_gif(
        "high_accuracy_low_cost",
        "regret",
        seed=0,
        path=tmp_path / "ep.gif",
        max_steps=12,
        n_robots=2,
        console=console,
    )
    assert "recording ep.gif" in console.file.getvalue()  # the progress bar was shown
    with Image.open(out) as img:
        frames = []
        for i in range(img.n_frames):
            img.seek(i)
            frames.append(np.asarray(img.convert("RGB")).astype(np.int32))
    packed = np.concatenate(
        [(f[..., 0] << 16 | f[..., 1] << 8 | f[..., 2]).ravel() for f in frames]
    )
    assert np.unique(packed).size <= 256  # one palette for the whole animation
    # Pixels that are the same in every rendered frame (legend, colour bar, background)
    # are shown the same in every GIF frame.
    same = (frames[0] == frames[-1]).all(axis=-1).mean()
    assert same > 0.6
    with pytest.raises(ValueError, match="fps"):
        plots.record_gif("high_accuracy_low_cost", "ev", 0, tmp_path / "x.gif", fps=0)


def test_shared_palette_keeps_rare_colours() -> None:
    # A large flat background and a small gradient (like the colour bar): every colour of
    # the gradient must stay close after quantising with the shared palette.
    rng = np.random.default_rng(0)
    frame = np.full((200, 300, 3), 250, np.uint8)
    frame[:100, :150] = rng.integers(0, 256, size=(100, 150, 3), dtype=np.uint8)  # noise
    gradient = np.linspace(0, 255, 64).astype(np.uint8)
    frame[150:160, :64, 0] = gradient
    frame[150:160, :64, 1] = 255 - gradient
    frame[150:160, :64, 2] = 40
    palette = gif._shared_palette([frame, frame[::-1]])
    quant = np.asarray(
        Image.fromarray(frame).quantize(palette=palette, dither=Image.Dither.NONE).convert("RGB")
    ).astype(int)
    assert (quant[180:, :] == 250).all()  # the background is exact
    err = np.abs(quant[150:160, :64] - frame[150:160, :64].astype(int)).sum(axis=-1)
    assert err.max() <= 60


def test_seeds_through_a_bin_are_those_in_the_next() -> None:
    bins = [{"start": 1, "seeds": 30}, {"start": 11, "seeds": 25}, {"start": 21, "seeds": 4}]
    assert fatigue_figure._seeds_through(bins, 10) == [25, 4, 0]
    gap = [{"start": 1, "seeds": 30}, {"start": 31, "seeds": 30}]  # not consecutive
    assert fatigue_figure._seeds_through(gap, 10) == [0, 0]


def test_figures_of_empty_records_draw_without_warnings(
    timelines: dict[str, dict], tmp_path: Path
) -> None:
    empty = dict(timelines["ev"], steps=[], n_steps=0)
    _check_png(plots.plot_queue_timeline({"ev": empty}, tmp_path / "empty.png"), (300, 200))
    trend = {"bin_steps": 10, "teams": {"ev": {"bins": []}}}
    _check_png(plots.plot_fatigue_trend(trend, tmp_path / "trend.png"))


def test_a_bad_record_path_fails_before_any_rendering(tmp_path: Path, capsys) -> None:
    from regret_search_env.cli import cli_entry

    with pytest.raises(ValueError, match="not a directory"):
        plots.check_writable_file(tmp_path)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match=r"--record.*folder that can be made"):
        plots.check_writable_file(tmp_path / "file" / "ep.gif", "--record")
    assert plots.check_writable_file(tmp_path / "new" / "ep.gif") == tmp_path / "new" / "ep.gif"
    assert (tmp_path / "new").is_dir()
    argv = ["run", "--scenario", "low_accuracy_high_cost", "--team", "ev", "--record"]
    assert cli_entry([*argv, str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("regret-search: error: --record") and err.count("\n") == 1
