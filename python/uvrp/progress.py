"""Progress bars on stderr (tqdm) that `--quiet` turns off."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager

from tqdm import tqdm

from .result import Progress


@contextmanager
def bar(description: str, total: int | None, quiet: bool = False, unit: str = "it") -> Iterator[tqdm]:
    with tqdm(total=total, desc=description, unit=unit, disable=True if quiet else None, file=sys.stderr,
              leave=False, dynamic_ncols=True) as b:
        yield b


class SolverBar:
    """A `solve(progress=...)` callback that draws a bar of iterations with the best J."""

    def __init__(self, b: tqdm) -> None:
        self.bar = b

    def __call__(self, p: Progress) -> None:
        if p.planned is not None and self.bar.total != p.planned:
            self.bar.total = p.planned
        self.bar.n = p.iteration
        self.bar.set_postfix_str(f"best J {p.best_cost:.2f}", refresh=False)
        self.bar.refresh()


class SimBar:
    """A `simulate(progress=...)` callback: simulated seconds against the predicted makespan."""

    def __init__(self, b: tqdm) -> None:
        self.bar = b

    def __call__(self, simulated_s: float, predicted_s: float) -> None:
        self.bar.total = round(max(predicted_s, simulated_s), 1)
        self.bar.n = round(simulated_s, 1)
        self.bar.refresh()


class JobBar:
    """A `run_jobs(on_progress=...)` callback: jobs done (bar), failed and running (postfix)."""

    def __init__(self, b: tqdm) -> None:
        self.bar = b

    def __call__(self, done: int, failed: int, running: int) -> None:
        self.bar.n = done
        self.bar.set_postfix_str(f"failed {failed}, running {running}", refresh=False)
        self.bar.refresh()
