"""The seed ranges: worlds that tuned something are never the worlds that report results.

A world is drawn once from its reset seed (docs/model.md section 1), so a seed *is* a world.
Anything chosen by looking at episodes (the ``calibrated`` preset's parameters, a learned
policy's weights) was chosen on some worlds; results measured on those same worlds would
flatter it. The library therefore splits the seeds into disjoint ranges
(docs/model.md section 10):

* :data:`CALIBRATION_SEEDS` ``[0, 10,000)``: the calibration's search and verification
  seeds (``regret-search calibrate``; ``calibration.json`` records the ones used);
* :data:`TRAINING_SEEDS` ``[1,000,000, 2**31)``: training environments are reset with
  ``1,000,000 + --seed + copy`` and draw every later world from that stream;
* :data:`EVALUATION_SEEDS` ``[10,000, 1,000,000)``: ``regret-search bench``, ``reproduce``,
  the studies and the training scripts' final paired evaluation; every result file records
  the seeds it ran.

Calibration and training together are the *tuning* seeds; no evaluation seed is one
(``tests/test_seeds.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

from regret_search_env._validation import check_int, fail

__all__ = [
    "CALIBRATION_SEEDS",
    "EVALUATION_SEEDS",
    "SEED_RANGES",
    "TRAINING_SEEDS",
    "SeedRange",
    "check_evaluation_seeds",
    "evaluation_seeds",
]


@dataclass(frozen=True)
class SeedRange:
    """The half-open range ``[start, stop)`` of reset seeds kept for one purpose."""

    name: str
    start: int
    stop: int
    purpose: str

    def __contains__(self, seed: object) -> bool:
        return isinstance(seed, int) and self.start <= seed < self.stop

    def overlaps(self, other: SeedRange) -> bool:
        """Whether the two ranges share a seed."""
        return self.start < other.stop and other.start < self.stop

    def describe(self) -> str:
        """``"evaluation seeds [10000, 1000000)"``."""
        return f"{self.name} seeds [{self.start}, {self.stop})"

    def to_dict(self) -> dict[str, object]:
        """The range as JSON values (for result files)."""
        return {"name": self.name, "start": self.start, "stop": self.stop}


#: Seeds of the calibration's search and verification worlds.
CALIBRATION_SEEDS = SeedRange("calibration", 0, 10_000, "calibration search and verification")
#: Seeds of benches, the reproduction, the studies and post-training evaluations.
EVALUATION_SEEDS = SeedRange(
    "evaluation", 10_000, 1_000_000, "benches, reproduction, studies, evaluations"
)
#: Seeds training environments are reset with (each then draws its worlds from its stream).
TRAINING_SEEDS = SeedRange("training", 1_000_000, 2**31, "training environments")
#: Every range, in order.
SEED_RANGES = (CALIBRATION_SEEDS, EVALUATION_SEEDS, TRAINING_SEEDS)


def check_evaluation_seeds(first: int, count: int, *, flag: str = "--first-seed") -> range:
    """The seeds ``first .. first + count - 1``, refused unless all are evaluation seeds.

    Raises:
        ValueError: naming ``flag``, the seeds and :data:`EVALUATION_SEEDS`, when a seed
            would be a calibration or training world.
    """
    check_int(flag, first, low=0)
    check_int("seeds", count, low=1)
    seeds = range(first, first + count)
    if seeds.start not in EVALUATION_SEEDS or seeds.stop - 1 not in EVALUATION_SEEDS:
        raise fail(
            flag,
            first,
            f"a first seed with all {count} seeds {first}..{first + count - 1} inside the "
            f"{EVALUATION_SEEDS.describe()} (the {CALIBRATION_SEEDS.describe()} and "
            f"{TRAINING_SEEDS.describe()} tuned the preset and the policies)",
        )
    return seeds


def evaluation_seeds(count: int) -> range:
    """The first ``count`` evaluation seeds: ``10,000 .. 10,000 + count - 1``."""
    return check_evaluation_seeds(EVALUATION_SEEDS.start, count, flag="seeds")
