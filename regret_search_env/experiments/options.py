"""How a study's benches run: the execution options, apart from what they compute.

Every study (:mod:`regret_search_env.experiments.studies`) runs benches
(:func:`~regret_search_env.experiments.bench.run_bench`), and every bench takes the same
options that say how its episodes run (workers, backend, where progress goes) but never
change a result: a study run with one worker writes the same ``summary.json`` as with
sixteen. :class:`RunOptions` holds them in one value that a caller builds once (the command
line: :func:`regret_search_env.cli.study.run_options`) and a study passes on unchanged to
:func:`~regret_search_env.experiments.studies.common.run_variants`, which hands it to
``run_bench`` in one place. An option added here is read there and filled by the command
line; no study's signature changes.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from rich.console import Console

from regret_search_env._validation import check_choice, check_int, fail

__all__ = ["BACKENDS", "ENGINES", "RunOptions"]

#: What plays a bench's episodes: the batched simulator (:mod:`regret_search_env.vector`)
#: or one PettingZoo environment per episode; both give the same records, bit for bit.
ENGINES: tuple[str, ...] = ("vector", "env")
#: Where episodes can run: worker processes on this machine, or Ray tasks.
BACKENDS: tuple[str, ...] = ("process", "ray")


@dataclass(frozen=True)
class RunOptions:
    """How the benches of a study run: workers, backend, console, progress bars and engine.

    None of these change a study's results (the benches are paired by seed and resumable
    whatever runs them), so they are kept apart from the study's own arguments (seeds,
    scenarios, grids). The defaults are those of
    :func:`~regret_search_env.experiments.bench.run_bench`.

    Raises:
        ValueError: Naming the field, its value and the allowed range, for ``jobs`` below 1
            or not an integer, a backend other than :data:`BACKENDS`, a ``ray_address``
            that is not a string, a ``console`` that is not a :class:`rich.console.Console`
            or a ``progress`` that is not a bool.
    """

    #: Worker processes, an integer >= 1 (``None``: the CPU cores).
    jobs: int | None = None
    #: Where episodes run: ``"process"`` (worker processes) or ``"ray"`` (Ray tasks).
    backend: str = "process"
    #: With ``backend="ray"``: the address of an existing Ray cluster (``None``: local).
    ray_address: str | None = None
    #: Where progress and notices go (``None``: a console of its own, 150 columns).
    console: Console | None = None
    #: Whether progress bars are shown.
    progress: bool = True
    #: What plays the episodes: ``"vector"`` (the batched simulator) or ``"env"`` (one
    #: environment per episode); the records are the same (:data:`ENGINES`).
    engine: str = "vector"

    def __post_init__(self) -> None:
        """Refuse a bad option by name (see the class docstring)."""
        if self.jobs is not None:
            check_int("jobs", self.jobs, low=1)
        check_choice("backend", self.backend, BACKENDS)
        if self.ray_address is not None and not isinstance(self.ray_address, str):
            raise fail("ray_address", self.ray_address, "an address string, or None (local)")
        if self.console is not None and not isinstance(self.console, Console):
            raise fail("console", self.console, "a rich.console.Console, or None")
        if not isinstance(self.progress, bool):
            raise fail("progress", self.progress, "True or False")
        check_choice("engine", self.engine, ENGINES)

    @classmethod
    def of(cls, options: RunOptions | None) -> RunOptions:
        """``options`` itself, or the defaults for ``None``; anything else is refused by name."""
        if options is None:
            return cls()
        if not isinstance(options, cls):
            raise fail("options", options, "a RunOptions, or None (the defaults)")
        return options

    @property
    def workers(self) -> int:
        """The worker processes: ``jobs``, or the CPU cores when it is ``None``."""
        return os.cpu_count() or 1 if self.jobs is None else int(self.jobs)
