"""The perf benchmarks run and report what they claim (tiny runs; the figures are not tested)."""

from __future__ import annotations

import json

import pytest

from regret_search_env.cli import build_parser, main
from regret_search_env.perf import planner as perf_planner
from regret_search_env.perf import scaling as perf_scaling
from regret_search_env.planning import HAVE_KERNEL

pytestmark = pytest.mark.skipif(not HAVE_KERNEL, reason="numba is not installed")


def test_perf_targets_parse():
    parser = build_parser()
    for target in ("planner", "scaling"):
        args = parser.parse_args(["perf", target, "--json", "--quick"])
        assert args.target == target and args.json and args.quick


def test_perf_planner_quick_json(capsys):
    assert main(["perf", "planner", "--quick", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for r in out["episodes"].values():
        assert r["identical_fresh"] and r["identical_env"]
        assert r["maxplus_ops_per_call"] > r["kernel_env_ops_evaluated_per_call"] > 0
    assert out["random"]["identical"]
    assert out["single_core_peak_ops_per_second"]["compiled_loop"] > 0


def test_perf_scaling_measures_in_process():
    out = perf_scaling.measure(quick=True, isolate=False)
    assert [c["n_robots"] for c in out["configs"]] == [10, 100, 10, 1, 1, 1]
    assert out["configs"][-1]["region"] == [200, 200]
    for c in out["configs"]:
        assert c["steps"] > 0 and c["peak_rss_mib"] > 0
        assert 0 < c["traced_peak_mib"] <= c["estimate_mib"]
        assert abs(sum(c["split"].values()) - 1.0) < 1e-9
    # 200 x 200 cells: full matrices would take 12+ GiB; the env takes < 200 MiB.
    assert out["configs"][-1]["dense_matrices_mib_before"] > 12 * 1024
    assert out["configs"][-1]["traced_peak_mib"] < 200
    assert perf_scaling.fit_exponent([1, 10, 100], [2, 20, 200]) == pytest.approx(1.0)
    assert perf_planner.dense_ops(10, 5) == 9 * 25 and perf_planner.dense_ops(10, 1) == 0
