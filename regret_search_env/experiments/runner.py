"""How a bench plays its work: episodes on the environment or the batched simulator.

:func:`run_task` plays one ``(scenario, team, seed)`` on the environment and returns its
record; :func:`execute` runs a bench's tasks in this process, in a process pool or as Ray
tasks, on either engine (:data:`ENGINES`), and yields the records as they finish. Both
engines give the same records (the episodes are bit-identical); only ``seconds`` differs.
:class:`SharedPool` is one pool of worker processes for the episodes of several benches and
other work (their figures), so that workers start once and no core waits between benches.
"""

from __future__ import annotations

import ctypes
import os
import queue
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from typing import TYPE_CHECKING, Any

from regret_search_env.agents import make_team, run_episode
from regret_search_env.decision import DEFAULT_PRESET, RegretModel
from regret_search_env.experiments import batch, fatigue
from regret_search_env.experiments.extras import episode_extras
from regret_search_env.experiments.options import ENGINES

if TYPE_CHECKING:  # pragma: no cover
    from regret_search_env.experiments.bench import BenchSpec

__all__ = ["ENGINES", "SharedPool", "execute", "run_task", "work_units"]


def run_task(task: dict[str, Any], spec: BenchSpec) -> dict[str, Any]:
    """Run one ``(scenario, team, seed)`` episode and return its record."""
    start = time.perf_counter()
    env, agent = make_team(
        task["team"],
        task["scenario"],
        ordering=spec.ordering,
        regret_preset=spec.regret_preset,
        regret_model=spec.regret_model(),
        seed=task["seed"],
        trusted=spec.trust_policy_files,
        **spec.overrides,
    )
    series = None
    if env.config.fatigue is None:
        metrics = run_episode(env, agent, seed=task["seed"])
    else:  # a tiring human: keep the per-step series of experiments.fatigue as well
        regret = spec.regret_model() or RegretModel.preset(spec.regret_preset or DEFAULT_PRESET)
        metrics, series = fatigue.play_recording(env, agent, task["seed"], regret)
    metrics.update(episode_extras(env))
    record = {**task, "metrics": metrics, "seconds": time.perf_counter() - start}
    if series is not None:
        record["series"] = series
    return record


def _worker(args: tuple[list[dict[str, Any]], BenchSpec, str]) -> list[dict[str, Any]]:
    """The records of one unit of work (:func:`work_units`) on ``engine``."""
    tasks, spec, engine = args
    if engine == "vector":
        return list(batch.run_tasks(tasks, spec))
    return [run_task(task, spec) for task in tasks]


def execute(
    todo: list[dict[str, Any]],
    spec: BenchSpec,
    jobs: int,
    backend: str,
    address: str | None,
    engine: str = "env",
) -> Iterable[dict[str, Any]]:
    """Yield run records as they finish.

    The work comes in units: one task each on the environment, one slice of a
    (scenario, team)'s seeds on the batched simulator (:func:`work_units`).
    """
    if not todo:
        return
    if backend == "process" and jobs == 1:  # in this process, one record at a time
        if engine == "vector":
            yield from batch.run_tasks(todo, spec)
        else:
            for task in todo:
                yield run_task(task, spec)
        return
    units = [(unit, spec, engine) for unit in work_units(todo, engine, jobs)]
    if backend == "ray":
        for records in _execute_ray(units, address):
            yield from records
        return
    pool = ProcessPoolExecutor(max_workers=jobs, initializer=_worker_init, initargs=(os.getpid(),))
    try:
        futures = [pool.submit(_worker, unit) for unit in units]
        for fut in as_completed(futures):
            yield from fut.result()
    finally:  # on an error or an interruption, drop the runs not started yet
        pool.shutdown(wait=True, cancel_futures=True)


class SharedPool:
    """One process pool for the episodes of several benches and for other calls (figures).

    Work is queued in the order it is submitted and each worker takes the next item when it
    is free: the units of every bench can be queued at once, and calls that need a bench's
    results (its figures) added when they are in. :meth:`results` yields each finished item
    with the key it was submitted under. The workers are those of :func:`execute` (they end
    with this process, whatever ends it); leaving the ``with`` block drops the work not
    started yet and waits for the rest.

    Args:
        jobs: Worker processes (>= 2; one job runs in the calling process instead).
    """

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs
        self._pool = ProcessPoolExecutor(
            max_workers=jobs, initializer=_worker_init, initargs=(os.getpid(),)
        )
        self._pending: dict[Future[Any], tuple[str, Any]] = {}
        #: Futures as they finish (each puts itself here): O(1) a result, however many wait.
        self._finished: queue.SimpleQueue[Future[Any]] = queue.SimpleQueue()

    def __enter__(self) -> SharedPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def submit_runs(
        self, key: Any, todo: list[dict[str, Any]], spec: BenchSpec, engine: str
    ) -> int:
        """Queue the episodes ``todo`` of ``spec`` in units (:func:`work_units`); how many."""
        units = work_units(todo, engine, self.jobs)
        for unit in units:
            self._watch(self._pool.submit(_worker, (unit, spec, engine)), "runs", key)
        return len(units)

    def submit_call(self, key: Any, fn: Callable[..., Any], *args: Any) -> None:
        """Queue ``fn(*args)`` (``fn`` and ``args`` picklable: a module's function)."""
        self._watch(self._pool.submit(fn, *args), "call", key)

    def _watch(self, fut: Future[Any], kind: str, key: Any) -> None:
        self._pending[fut] = (kind, key)
        fut.add_done_callback(self._finished.put)

    def results(self) -> Iterator[tuple[str, Any, Any]]:
        """``(kind, key, value)`` of each item as it finishes, also of items queued meanwhile.

        ``kind`` is ``"runs"`` (``value``: the unit's records) or ``"call"`` (``value``:
        what the call returned). An item that raised raises here.
        """
        while self._pending:
            fut = self._finished.get()
            kind, key = self._pending.pop(fut)
            yield kind, key, fut.result()


def work_units(todo: list[dict[str, Any]], engine: str, jobs: int) -> list[list[dict[str, Any]]]:
    """The tasks in units of work: single tasks, or slices of a (scenario, team)'s seeds.

    A slice holds at most :data:`~regret_search_env.experiments.batch.DEFAULT_BATCH` seeds
    and at most a ``jobs``-th of its group, so every worker gets work.
    """
    if engine == "env":
        return [[task] for task in todo]
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for task in todo:
        groups.setdefault((task["scenario"], task["team"]), []).append(task)
    units = []
    for tasks in groups.values():
        size = min(batch.DEFAULT_BATCH, -(-len(tasks) // jobs))
        units += [tasks[i : i + size] for i in range(0, len(tasks), size)]
    return units


#: Seconds between two looks of a pool worker at its parent (the portable fallback).
PARENT_POLL_SECONDS = 0.5
_PR_SET_PDEATHSIG = 1


def _worker_init(bench_pid: int) -> None:
    """Pool initializer: make this worker end when the bench's process ends.

    Without it, workers of a bench killed with SIGKILL run on (and then wait forever) while
    holding their memory. On Linux the kernel sends the worker SIGTERM when its parent dies
    (``prctl(PR_SET_PDEATHSIG)``); everywhere a daemon thread also checks every
    :data:`PARENT_POLL_SECONDS` whether the worker's parent changed (it is re-parented when
    the parent dies) and ends the worker then. A worker whose bench ``bench_pid`` is already
    gone when it starts ends at once (a bench that is itself process 1, as in a container,
    is fine).
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the thread remains
            pass
    parent = os.getppid()
    if parent != bench_pid and not _alive(bench_pid):
        os._exit(1)  # the bench died before this worker was set up

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_SECONDS)
        os._exit(1)

    if os.name == "posix":  # elsewhere getppid() does not change when the parent dies
        threading.Thread(target=watch, name="exit-with-bench", daemon=True).start()


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists (POSIX: signal 0)."""
    if os.name != "posix":  # os.kill would terminate the process on Windows
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _execute_ray(
    units: list[tuple[list[dict[str, Any]], BenchSpec, str]], address: str | None
) -> Iterable[list[dict[str, Any]]]:
    """Yield the records of each unit of work as its Ray task finishes."""
    try:
        import ray
    except ImportError as exc:  # pragma: no cover - depends on the extra
        raise ImportError("--backend ray needs Ray: pip install 'regret-search-env[ray]'") from exc
    started = not ray.is_initialized()
    if started:
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    remote = ray.remote(_worker)
    try:
        pending = [remote.remote(unit) for unit in units]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            yield ray.get(ready[0])
    finally:
        if started:
            ray.shutdown()
