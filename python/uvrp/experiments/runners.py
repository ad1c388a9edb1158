"""Runners execute independent tasks and hand back results in task order.

An experiment only needs `runner.map(fn, tasks, on_done)`, so a local process pool, a serial
loop (for debugging and tests) and a cluster runner are interchangeable. `fn` and the tasks
must be picklable (module-level functions and plain data).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, Protocol, TypeVar

from . import checks

T = TypeVar("T")
R = TypeVar("R")


class Runner(Protocol):
    def map(self, fn: Callable[[T], R], tasks: Sequence[T], on_done: Callable[[], None] | None = None) -> list[R]:
        """`[fn(t) for t in tasks]`, in any schedule; `on_done()` after each finished task."""
        ...


class SerialRunner:
    """Runs tasks one after another in this process."""

    def map(self, fn: Callable[[T], R], tasks: Sequence[T], on_done: Callable[[], None] | None = None) -> list[R]:
        results = []
        for t in tasks:
            results.append(fn(t))
            if on_done:
                on_done()
        return results


class ProcessRunner:
    """Runs tasks on local worker processes (one core each)."""

    def __init__(self, workers: int | None = None) -> None:
        """`workers`: processes to use (None: one per core)."""
        self.workers = (os.cpu_count() or 1) if workers is None else checks.count(workers, "workers")

    def map(self, fn: Callable[[T], R], tasks: Sequence[T], on_done: Callable[[], None] | None = None) -> list[R]:
        if self.workers == 1 or len(tasks) <= 1:
            return SerialRunner().map(fn, tasks, on_done)
        results: list[Any] = [None] * len(tasks)
        with ProcessPoolExecutor(max_workers=min(self.workers, len(tasks))) as pool:  # no idle processes
            futures = {pool.submit(fn, t): j for j, t in enumerate(tasks)}
            try:
                for f in as_completed(futures):
                    results[futures[f]] = f.result()
                    if on_done:
                        on_done()
            except BaseException:
                for f in futures:
                    f.cancel()
                raise
        return results


def default_runner(workers: int | None = None) -> Runner:
    return ProcessRunner(workers)
