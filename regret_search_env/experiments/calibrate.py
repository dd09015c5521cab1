"""``regret-search calibrate``: derive the ``calibrated`` regret preset (docs/model.md section 4).

The paper used "subject 12" of an earlier study and does not publish its parameters. This
script searches the regret parameters for a set with which every qualitative result of
docs/model.md section 9 holds with a clear margin, **within the ranges the literature reports**:

* ``Q(D) = alpha1 sinh(alpha2 D) + alpha3 D`` with ``alpha1`` in [0.2, 2], ``alpha2`` in
  [0.5, 3], ``alpha3`` in [0.01, 1];
* Prelec's weight ``w(p) = exp(-beta1 (-ln p) ** beta2)`` (``gamma0 = 0, gamma1 = 1``) with
  ``beta1`` in [0.5, 1.5] and an inverse-S curvature ``beta2`` in [0.35, 0.95], strictly
  inside the range (0.3, 1) the literature reports.

It never touches the mechanics: only the parameters of the regret team (robots and station)
change; the expected-value team and the worlds are fixed by the seeds.

Procedure (deterministic for a given ``--seed``): draw ``--candidates`` parameter sets
uniformly in the box (a Latin hypercube), score each on ``--search-seeds`` paired seeds of the
two paper scenarios, refine the best with ``--refine`` local perturbations, then verify the
winner on ``--verify-seeds`` fresh seeds (the seeds after the search seeds). The score of a
parameter set is its smallest claim margin, the paired mean difference in the claimed
direction divided by its standard error (a t statistic). The result (parameters, every
margin, the seeds, the command) is written to ``--out`` (``./calibration.json`` by default;
never inside the installed package). It is readable by ``--regret-profile`` (``run``,
``bench``) and :meth:`~regret_search_env.decision.RegretModel.from_profile`. The shipped
``calibrated`` preset is the committed output of the default command,
:data:`SHIPPED_PATH`, which :mod:`regret_search_env.decision.presets` loads; re-running the
search never changes it (replace the package file by hand, in a commit, to ship a new one).
"""

from __future__ import annotations

import json
import tempfile
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.progress import Progress
from scipy.stats import qmc

import regret_search_env
from regret_search_env._validation import check_int, fail
from regret_search_env.agents import ExpectedValueAgent, RegretAgent, run_episode
from regret_search_env.decision import RegretModel
from regret_search_env.experiments.claims import PAPER_CLAIMS
from regret_search_env.experiments.seeds import CALIBRATION_SEEDS
from regret_search_env.files import write_atomic
from regret_search_env.regret_search_v0 import parallel_env

#: The search box: parameter -> (low, high), the literature's ranges.
BOUNDS: dict[str, tuple[float, float]] = {
    "alpha1": (0.2, 2.0),
    "alpha2": (0.5, 3.0),
    "alpha3": (0.01, 1.0),
    "beta1": (0.5, 1.5),
    "beta2": (0.35, 0.95),  # strictly inside the literature's (0.3, 1)
}
#: The shipped result of the default command (the ``calibrated`` preset is read from it).
SHIPPED_PATH = Path(regret_search_env.__file__).resolve().parent / "decision" / "calibration.json"
#: Where ``regret-search calibrate`` writes by default: the current directory.
DEFAULT_OUT = Path("calibration.json")
#: Directories the result is never written into (the installed packages).
PROTECTED = (
    Path(regret_search_env.__file__).resolve().parent,
    Path(__file__).resolve().parent,
)
SCENARIOS = tuple(PAPER_CLAIMS)


def _episode(args: tuple[str, str, dict[str, float] | None, int]) -> dict[str, float]:
    scenario, team, params, seed = args
    if team == "ev":
        env = parallel_env(scenario, station="ev")
        agent = ExpectedValueAgent.for_env(env)
    else:
        model = RegretModel(**params)  # type: ignore[arg-type]
        env = parallel_env(scenario, station=model)
        agent = RegretAgent.for_env(env, model=model)
    return run_episode(env, agent, seed=seed)


def margins(
    regret: dict[str, list[dict[str, float]]], ev: dict[str, list[dict[str, float]]]
) -> dict[str, float]:
    """T statistic of every claim (positive = holds in the claimed direction)."""
    out = {}
    for scenario, claims in PAPER_CLAIMS.items():
        for metric, sign, _ in claims:
            d = sign * np.array(
                [r[metric] - e[metric] for r, e in zip(regret[scenario], ev[scenario], strict=True)]
            )
            se = d.std(ddof=1) / np.sqrt(d.size) if d.size > 1 else np.inf
            out[f"{scenario}/{metric}"] = (
                float(d.mean() / se)
                if se > 0
                else (float(np.sign(d.mean()) * 1e9) if d.mean() != 0 else 0.0)
            )
    return out


class Evaluator:
    """Scores parameter sets on fixed seeds; the EV team is run once per seed."""

    def __init__(self, seeds: Sequence[int], pool: ProcessPoolExecutor) -> None:
        """Run the expected-value team on every seed of both paper scenarios."""
        self.seeds = list(seeds)
        self.pool = pool
        tasks = [(s, "ev", None, seed) for s in SCENARIOS for seed in self.seeds]
        results = list(pool.map(_episode, tasks))
        self.ev = {
            s: results[i * len(self.seeds) : (i + 1) * len(self.seeds)]
            for i, s in enumerate(SCENARIOS)
        }

    def score_many(self, candidates: list[dict[str, float]]) -> list[dict[str, float]]:
        """Claim margins of every candidate (all episodes dispatched at once)."""
        tasks = [
            (s, "regret", c, seed) for c in candidates for s in SCENARIOS for seed in self.seeds
        ]
        results = list(self.pool.map(_episode, tasks, chunksize=4))
        per = len(SCENARIOS) * len(self.seeds)
        out = []
        for i in range(len(candidates)):
            chunk = results[i * per : (i + 1) * per]
            regret = {
                s: chunk[j * len(self.seeds) : (j + 1) * len(self.seeds)]
                for j, s in enumerate(SCENARIOS)
            }
            out.append(margins(regret, self.ev))
        return out


def check_out(out: str | Path) -> Path:
    """Return ``out`` if a result may be written there, else raise a ``ValueError``.

    Refused: a path inside the installed packages (:data:`PROTECTED`: site-packages in a
    wheel install, tracked files in a clone), a directory, a file in a directory that does
    not exist or cannot be written.
    """
    path = Path(out)
    resolved = path.resolve()
    for root in PROTECTED:
        if resolved == root or root in resolved.parents:
            raise fail(
                "--out",
                str(out),
                f"a path outside the installed package {root} (the shipped preset is not "
                "overwritten; write elsewhere, e.g. ./calibration.json)",
            )
    if resolved.is_dir():
        raise fail("--out", str(out), "a file path, not a directory")
    if not resolved.parent.is_dir():
        raise fail("--out", str(out), f"a file in an existing directory ({path.parent})")
    try:  # found out now, not after the search
        with tempfile.TemporaryFile(dir=resolved.parent):
            pass
    except OSError as exc:
        raise fail("--out", str(out), f"a writable directory ({exc.strerror})") from None
    return path


def _write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` to ``path`` atomically, through a fresh temporary file beside it."""
    write_atomic(path, json.dumps(data, indent=2) + "\n")


def _to_params(x: np.ndarray) -> dict[str, float]:
    params = {
        k: float(round(lo + v * (hi - lo), 4))
        for v, (k, (lo, hi)) in zip(x, BOUNDS.items(), strict=True)
    }
    return {**params, "gamma0": 0.0, "gamma1": 1.0}


def calibrate(
    candidates: int = 48,
    refine: int = 16,
    search_seeds: int = 8,
    verify_seeds: int = 30,
    seed: int = 0,
    jobs: int | None = None,
    out: str | Path = DEFAULT_OUT,
    console: Console | None = None,
) -> dict[str, Any]:
    """Run the search and the verification; write and return the result.

    Args:
        candidates: Parameter sets drawn from the Latin hypercube (>= 1).
        refine: Local perturbations of the best candidate (>= 0).
        search_seeds: Paired seeds ``0 .. search_seeds - 1`` scoring each candidate (>= 2:
            a margin is a t statistic, which needs a variance).
        verify_seeds: Fresh seeds verifying the winner (>= 2). Search and verification
            seeds are calibration seeds (``[0, 10,000)``,
            :data:`~regret_search_env.experiments.seeds.CALIBRATION_SEEDS`), disjoint from
            the evaluation seeds every result is reported on.
        seed: Seed of the Latin hypercube and the perturbations (>= 0).
        jobs: Worker processes (>= 1; ``None``: the CPU cores).
        out: The JSON file written (see :func:`check_out`; never inside the package).
        console: Where progress is shown.

    Raises:
        ValueError: Naming the flag, for a count out of its range or a refused ``out``.
    """
    check_int("--candidates", candidates, low=1)
    check_int("--refine", refine, low=0)
    check_int("--search-seeds", search_seeds, low=2, high=CALIBRATION_SEEDS.stop - 2)
    check_int("--verify-seeds", verify_seeds, low=2, high=CALIBRATION_SEEDS.stop - search_seeds)
    check_int("--seed", seed, low=0)
    if jobs is not None:
        check_int("--jobs", jobs, low=1)
    out = check_out(out)
    console = console or Console()
    start = time.perf_counter()
    sampler = qmc.LatinHypercube(d=len(BOUNDS), seed=seed)
    points = sampler.random(candidates)
    rng = np.random.default_rng(seed)
    with ProcessPoolExecutor(max_workers=jobs) as pool, Progress(console=console) as bar:
        task = bar.add_task("calibrating", total=candidates + refine + 1)
        search = Evaluator(range(search_seeds), pool)
        scored: list[tuple[float, dict[str, float], dict[str, float]]] = []
        for i in range(0, candidates, 8):
            batch = [_to_params(x) for x in points[i : i + 8]]
            for params, m in zip(batch, search.score_many(batch), strict=True):
                scored.append((min(m.values()), params, m))
            bar.advance(task, len(batch))
        scored.sort(key=lambda t: -t[0])
        best_x = np.array([(scored[0][1][k] - lo) / (hi - lo) for k, (lo, hi) in BOUNDS.items()])
        for i in range(0, refine, 8):
            xs = np.clip(best_x + rng.normal(0.0, 0.08, (min(8, refine - i), len(BOUNDS))), 0, 1)
            batch = [_to_params(x) for x in xs]
            for params, m in zip(batch, search.score_many(batch), strict=True):
                scored.append((min(m.values()), params, m))
            bar.advance(task, len(batch))
        scored.sort(key=lambda t: -t[0])
        best_score, best, best_margins = scored[0]
        verify = Evaluator(range(search_seeds, search_seeds + verify_seeds), pool)
        verified = verify.score_many([best])[0]
        bar.advance(task)
    result = {
        "model": "regret",
        "params": best,
        "search": {
            "seeds": list(range(search_seeds)),
            "candidates": len(scored),
            "min_margin": best_score,
            "margins": best_margins,
        },
        "verification": {
            "seeds": list(range(search_seeds, search_seeds + verify_seeds)),
            "min_margin": min(verified.values()),
            "margins": verified,
        },
        "seed_range": CALIBRATION_SEEDS.to_dict(),
        "bounds": {k: list(v) for k, v in BOUNDS.items()},
        "runners_up": [{"min_margin": score, "params": params} for score, params, _ in scored[1:6]],
        "command": (
            f"regret-search calibrate --candidates {candidates} --refine {refine} "
            f"--search-seeds {search_seeds} --verify-seeds {verify_seeds} --seed {seed}"
        ),
        "seconds": time.perf_counter() - start,
        "note": "Derived by search, not measured: this is not the paper's subject 12.",
    }
    _write_json(out, result)
    return result
