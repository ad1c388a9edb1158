"""Runners execute independent tasks and hand back results in task order.

An experiment only needs `runner.outcomes(fn, tasks)`, so a local process pool, a serial loop
(for debugging and tests) and a Dask cluster (`dask_runner`) are interchangeable; `jobs.run_jobs`
adds the journal that makes a sweep survive interruption. `fn` and the tasks must be picklable
(module-level functions and plain data).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, Protocol, TypeVar

from . import checks

T = TypeVar("T")
R = TypeVar("R")


#: What a runner yields for each finished task: (index in the task list, succeeded, result or
#: the exception raised).
Outcome = tuple[int, bool, Any]


class Runner(Protocol):
    slots: int
    """Tasks that run at once."""

    def outcomes(self, fn: Callable[[T], R], tasks: Sequence[T]) -> Iterator[Outcome]:
        """Runs `fn` on every task, in any schedule, yielding each outcome as it finishes; a
        failing task does not stop the others."""
        ...


def run_all(runner: Runner, fn: Callable[[T], R], tasks: Sequence[T],
            on_done: Callable[[], None] | None = None) -> list[R]:
    """`[fn(t) for t in tasks]` on `runner`; the first failure is raised once it is known."""
    results: list[Any] = [None] * len(tasks)
    for j, ok, value in runner.outcomes(fn, tasks):
        if not ok:
            raise value
        results[j] = value
        if on_done:
            on_done()
    return results


class SerialRunner:
    """Runs tasks one after another in this process."""

    slots = 1

    def outcomes(self, fn: Callable[[T], R], tasks: Sequence[T]) -> Iterator[Outcome]:
        for j, t in enumerate(tasks):
            try:
                yield j, True, fn(t)
            except Exception as e:  # a failing task is an outcome, not the end of the others
                yield j, False, e

    def map(self, fn: Callable[[T], R], tasks: Sequence[T], on_done: Callable[[], None] | None = None) -> list[R]:
        return run_all(self, fn, tasks, on_done)


class ProcessRunner:
    """Runs tasks on local worker processes (one core each)."""

    def __init__(self, workers: int | None = None) -> None:
        """`workers`: processes to use (None: one per core)."""
        self.workers = (os.cpu_count() or 1) if workers is None else checks.count(workers, "workers", checks.MAX_WORKERS)
        self.slots = self.workers

    def outcomes(self, fn: Callable[[T], R], tasks: Sequence[T]) -> Iterator[Outcome]:
        if self.workers == 1 or len(tasks) <= 1:
            yield from SerialRunner().outcomes(fn, tasks)
            return
        with ProcessPoolExecutor(max_workers=min(self.workers, len(tasks))) as pool:  # no idle processes
            futures = {pool.submit(fn, t): j for j, t in enumerate(tasks)}
            try:
                for f in as_completed(futures):
                    e = f.exception()
                    yield (futures[f], True, f.result()) if e is None else (futures[f], False, e)
            except BaseException:
                # Interrupted (SIGINT may reach this process alone, not its workers): stop the
                # workers too, or they would run on as orphans.
                for f in futures:
                    f.cancel()
                for process in list((getattr(pool, "_processes", None) or {}).values()):
                    process.terminate()
                raise

    def map(self, fn: Callable[[T], R], tasks: Sequence[T], on_done: Callable[[], None] | None = None) -> list[R]:
        return run_all(self, fn, tasks, on_done)


def default_runner(workers: int | None = None) -> Runner:
    return ProcessRunner(workers)
