"""Sweeps that survive interruption: every finished job is appended to a journal at once.

The journal is a JSON-lines file: a header naming the experiment and its settings, then one line
per finished job (its index, its task and its row), flushed to disk as it arrives, so a crash or
Ctrl-C loses no finished job. `resume=True` reads the rows already there, refuses a journal
written with other settings, and runs only the jobs missing (failed ones included). A failing
job is reported with its task and does not stop the others; they all finish first.
"""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Callable, Sequence
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import Any

from .. import interrupts
from ..errors import UvrpError
from ..io import as_path, read_text, writable_target, write_text
from . import checks
from .runners import Runner
from ..limits import shown

JOURNAL_FORMAT = "uvrp-jobs/2"
"""2: every job line carries a check of its content, so a line edited or damaged by hand is
refused on resuming instead of reaching the tables (a changed row crashed them)."""
JOURNAL_NAME = "jobs.jsonl"


class JobsFailed(UvrpError):
    def __init__(self, failures: list[tuple[int, Any, BaseException]], total: int, journal: Path | None) -> None:
        j, task, e = failures[0]
        kept = f"; the {total - len(failures)} others are in {journal} (--resume runs the failed again)" \
            if journal is not None else ""
        super().__init__(f"{len(failures)} of {total} jobs failed{kept}; first: job {j} {_describe(task)}: "
                         f"{e.__class__.__name__}: {e}")
        self.failures = failures


def _describe(task: Any) -> str:
    return json.dumps(_plain(task), sort_keys=True)


def _plain(value: Any) -> Any:
    """JSON's view of a task or a row (tuples become lists), so that a row read back from the
    journal and a row just computed are the same."""
    if is_dataclass(value) and not isinstance(value, type):
        value = asdict(value)
    return json.loads(json.dumps(value))


class Journal:
    def __init__(self, directory: str | Path, experiment: str, settings: dict[str, Any], resume: bool = False,
                 row_type: type | None = None) -> None:
        """`row_type`: what every row must be (checked on resuming; None: anything)."""
        resume = checks.flag(resume, "resume")
        self.path = as_path(directory) / JOURNAL_NAME
        if self.path.exists() or self.path.is_symlink():
            # Refused like any output (a folder, a read-only file); a link's target is the journal.
            target, mode = writable_target(self.path)
            if mode is not None and not stat.S_ISREG(mode):
                raise UvrpError(f"{self.path}: is not a regular file, so not a journal")
            self.path = target
        self.row_type = row_type
        self.header = {"format": JOURNAL_FORMAT, "experiment": experiment, "settings": _plain(settings)}
        self.done: dict[int, tuple[Any, Any]] = {}
        # A fresh journal replaces an old one only when its first job is done: a run that fails
        # before finishing anything (a cluster that does not answer) loses nothing on disk.
        self._started = resume and self.path.exists()
        if self._started:
            self._read()

    def _read(self) -> None:
        lines = read_text(self.path).splitlines()  # at most MAX_FILE_BYTES; errors name the file
        records = []
        for n, line in enumerate(lines):
            try:
                records.append(json.loads(line))
            except (json.JSONDecodeError, RecursionError):
                if n == 0:  # the header is written whole (never cut short): this is no journal
                    raise UvrpError(f"{self.path}: line 1 is not a journal's header; not resuming from it") from None
                if n == len(lines) - 1:  # the last line, cut short by a crash: drop it
                    self._rewrite(lines[:-1])
                    break
                raise UvrpError(f"{self.path}: line {n + 1} is not JSON; not resuming from it") from None
        if not records:
            self._started = False  # empty: as if there were none
            return
        found = records[0] if isinstance(records[0], dict) else {}
        if found != self.header:
            settings = found.get("settings") if isinstance(found.get("settings"), dict) else {}
            raise UvrpError(f"{self.path}: written by {found.get('experiment', 'something else')!s:.40} with other "
                            f"settings ({_difference(settings, self.header['settings'])}); not mixing them: "
                            "choose another -o, or drop --resume to start again")
        for n, r in enumerate(records[1:], start=2):
            if not (isinstance(r, dict) and set(r) == {"job", "task", "row", "check"} and isinstance(r["job"], int)
                    and not isinstance(r["job"], bool) and r["row"] is not None
                    and (self.row_type is None or isinstance(r["row"], self.row_type))):
                raise UvrpError(f"{self.path}: line {n} is not a job record; not resuming from it")
            if r.pop("check") != _check(r):
                raise UvrpError(f"{self.path}: line {n} was changed after it was written (its check does not "
                                "match); not resuming from it")
            if r["job"] in self.done:
                raise UvrpError(f"{self.path}: line {n}: job {r['job']} is there twice; not resuming from it")
            self.done[r["job"]] = (r["task"], r["row"])
        if not self.path.read_bytes().endswith(b"\n"):  # a last line without its newline
            with open(self.path, "a", encoding="utf-8") as f:
                f.write("\n")

    def _rewrite(self, lines: list[str]) -> None:
        write_text(self.path, "".join(line + "\n" for line in lines))  # whole, keeping the file's bits

    def _append(self, record: dict[str, Any]) -> None:
        with interrupts.writing(), open(self.path, "a", encoding="utf-8") as f:  # a whole line or none
            f.write(json.dumps(record) + "\n")  # in the row's own order, which a resumed table keeps
            f.flush()
            os.fsync(f.fileno())

    def add(self, job: int, task: Any, row: Any) -> None:
        if not self._started:
            self._rewrite([json.dumps(self.header, sort_keys=True)])
            self._started = True
        record = {"job": job, "task": _plain(task), "row": _plain(row)}
        self._append({**record, "check": _check(record)})


def _check(record: dict[str, Any]) -> str:
    """A digest of a job line's content as JSON writes it (floats round-trip exactly)."""
    import hashlib

    return hashlib.sha256(json.dumps(record, sort_keys=True).encode("utf-8")).hexdigest()[:16]


def _difference(a: dict[str, Any], b: dict[str, Any]) -> str:
    keys = sorted(set(a) | set(b))
    diff = [f"{k}: {shown(a.get(k))} there, {shown(b.get(k))} now" for k in keys if a.get(k) != b.get(k)]
    return "; ".join(diff[:3]) or "another experiment"


def run_jobs(runner: Runner, fn: Callable[[Any], Any], tasks: Sequence[Any], journal: Journal | None = None,
             on_done: Callable[[], None] | None = None,
             on_progress: Callable[[int, int, int], None] | None = None) -> list[Any]:
    """Every task's row, in task order, computing only those not in `journal` and appending each
    as it finishes. `on_progress(done, failed, running)` after each job (and once at the start);
    `on_done()` after each finished one. Raises `JobsFailed` after the others finish."""
    rows: list[Any] = [None] * len(tasks)
    todo = []
    for j, task in enumerate(tasks):
        if journal is not None and j in journal.done:
            seen, row = journal.done[j]
            if seen != _plain(task):
                raise UvrpError(f"{journal.path}: job {j} there is {_describe(seen)}, now {_describe(task)}; "
                                "not mixing them")
            rows[j] = row
            if on_done:
                on_done()
        else:
            todo.append(j)
    done, failures, finished = len(tasks) - len(todo), [], 0

    def report() -> None:
        if on_progress:
            on_progress(done, len(failures), min(getattr(runner, "slots", 1), len(todo) - finished))

    report()
    for k, ok, value in runner.outcomes(fn, [tasks[j] for j in todo]):
        j = todo[k]
        finished += 1
        if ok:
            rows[j] = _plain(value)
            if journal is not None:
                journal.add(j, tasks[j], rows[j])
            done += 1
            if on_done:
                on_done()
        else:
            failures.append((j, tasks[j], value))
        report()
    if failures:
        raise JobsFailed(sorted(failures, key=lambda f: f[0]), len(tasks), None if journal is None else journal.path)
    return rows
