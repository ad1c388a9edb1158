"""Experiments on a real Dask cluster (a `dask scheduler` and two `dask worker` processes on the
loopback interface) give the local run's numbers; journals make a killed sweep resume to the
same table; a failing job is reported and does not stop the others."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from uvrp import UvrpError
from uvrp.experiments import SerialRunner, pareto, table2
from uvrp.experiments.dask_runner import DaskRunner, runner_for
from uvrp.experiments.jobs import JobsFailed, Journal, run_jobs

DASK = Path(sys.executable).with_name("dask")


def _without_runtimes(rows):
    """Rows without wall-clock runtimes, the one thing that differs from run to run."""
    def clean(v):
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items() if k != "runtime_s"}
        return v
    return [clean(r) for r in rows]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def cluster():
    """A scheduler and two single-threaded workers, stopped at the end."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], **quiet)]
    try:
        from distributed import Client

        procs += [subprocess.Popen([str(DASK), "worker", address, "--nthreads", "1", "--no-dashboard",
                                    "--host", "127.0.0.1"], **quiet) for _ in range(2)]
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_table2_on_a_two_worker_cluster_equals_the_local_run(cluster):
    local = table2.run(2, [(3, 8), (4, 10)], seed=3, runner=SerialRunner())
    remote = table2.run(2, [(3, 8), (4, 10)], seed=3, runner=DaskRunner(cluster))
    assert _without_runtimes(remote.rows) == _without_runtimes(json.loads(json.dumps(local.rows)))


def test_pareto_on_a_two_worker_cluster_equals_the_local_run(cluster):
    kw = {"mus": (0.2, 0.8), "solvers": ("saga", "lns"), "drones": 3, "missions": 8}
    local = pareto.run(2, runner=SerialRunner(), **kw)
    remote = pareto.run(2, runner=DaskRunner(cluster), **kw)
    assert _without_runtimes(remote.rows) == _without_runtimes(json.loads(json.dumps(local.rows)))


def test_a_scheduler_address_is_checked_and_an_absent_one_is_a_clear_error():
    with pytest.raises(UvrpError, match="--scheduler: expected an address"):
        DaskRunner("localhost:8786; rm -rf /")
    with pytest.raises(UvrpError, match="give one of them"):
        runner_for(None, "tcp://127.0.0.1:1", "local")


def _fails_on_three(x: int) -> int:
    if x == 3:
        raise ValueError("three is not allowed")
    return x * x


def test_a_failing_job_is_reported_with_its_task_and_the_others_are_kept(tmp_path):
    journal = Journal(tmp_path, "squares", {"n": 6})
    with pytest.raises(JobsFailed, match=r"1 of 6 jobs failed.*job 3 3: ValueError: three is not allowed"):
        run_jobs(SerialRunner(), _fails_on_three, list(range(6)), journal)
    resumed = Journal(tmp_path, "squares", {"n": 6}, resume=True)
    assert sorted(resumed.done) == [0, 1, 2, 4, 5]
    with pytest.raises(UvrpError, match="other settings"):
        Journal(tmp_path, "squares", {"n": 7}, resume=True)


def test_a_line_cut_short_by_a_crash_is_dropped_on_resume(tmp_path):
    journal = Journal(tmp_path, "squares", {})
    run_jobs(SerialRunner(), abs, [-1, -2], journal)
    with open(journal.path, "a") as f:
        f.write('{"job": 2, "ta')  # the process died mid-line
    again = Journal(tmp_path, "squares", {}, resume=True)
    assert run_jobs(SerialRunner(), abs, [-1, -2, -3], again) == [1, 2, 3]
    assert [json.loads(line).get("job") for line in journal.path.read_text().splitlines()] == [None, 0, 1, 2]


def test_a_killed_sweep_resumes_to_the_same_table(tmp_path):
    args = [str(Path(sys.executable).with_name("uvrp")), "experiment", "table2", "--instances", "4", "--sizes", "4,30",
            "--workers", "1", "-q"]
    whole = tmp_path / "whole"
    subprocess.run([*args, "-o", str(whole)], check=True, stdout=subprocess.DEVNULL)
    cut = tmp_path / "cut"
    run = subprocess.Popen([*args, "-o", str(cut)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    journal = cut / "jobs.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not journal.exists() or len(journal.read_text().splitlines()) < 3):
        time.sleep(0.05)
    run.send_signal(signal.SIGKILL)
    run.wait()
    kept = len(journal.read_text().splitlines()) - 1
    assert 2 <= kept < 4, "killed half-way"
    subprocess.run([*args, "-o", str(cut), "--resume"], check=True, stdout=subprocess.DEVNULL)
    jobs = [json.loads(line) for line in journal.read_text().splitlines()[1:]]
    assert sorted(j["job"] for j in jobs) == [0, 1, 2, 3]  # each job once: the kept ones were not run again
    a = json.loads((whole / "table2.json").read_text())
    b = json.loads((cut / "table2.json").read_text())
    assert _without_runtimes(a["rows"]) == _without_runtimes(b["rows"])
    assert [list(r) for r in a["rows"]] == [list(r) for r in b["rows"]]  # the rows' fields in one order
    assert os.path.exists(cut / "table2.md")


def test_a_journal_is_replaced_only_once_a_job_has_finished(tmp_path):
    # A run that fails before finishing anything (here: a cluster that does not answer) must not
    # wipe the journal of an earlier run in the same folder.
    run_jobs(SerialRunner(), abs, [-1, -2], Journal(tmp_path, "squares", {}))
    before = (tmp_path / "jobs.jsonl").read_text()
    with pytest.raises(ValueError):
        run_jobs(SerialRunner(), _always_fails, [1], Journal(tmp_path, "squares", {"other": 1}), None)
    assert (tmp_path / "jobs.jsonl").read_text() == before


def _always_fails(x):
    raise ValueError("no")


@pytest.mark.parametrize("line", ['[1, 2]', '5', '{"job": "x", "task": 1, "row": {}}', '{"job": 1, "task": 1}',
                                  '{"job": 1, "task": 1, "row": null}', '{"job": true, "task": 1, "row": {}}'])
def test_a_journal_line_that_is_not_a_job_record_is_refused_in_one_line(tmp_path, line):
    run_jobs(SerialRunner(), dict, [{}], Journal(tmp_path, "dicts", {}, row_type=dict))
    with open(tmp_path / "jobs.jsonl", "a") as f:
        f.write(line + "\n" + '{"job": 0, "task": {}, "row": {}}\n')  # not the last line: not a crash's cut
    with pytest.raises(UvrpError, match="line 3 is not a job record"):
        Journal(tmp_path, "dicts", {}, resume=True, row_type=dict)


def test_a_journal_whose_last_line_lost_its_newline_resumes_twice(tmp_path):
    journal = Journal(tmp_path, "dicts", {})
    run_jobs(SerialRunner(), dict, [{"a": 1}], journal)
    path = tmp_path / "jobs.jsonl"
    path.write_text(path.read_text().rstrip("\n"))
    for _ in range(2):
        rows = run_jobs(SerialRunner(), dict, [{"a": 1}, {"b": 2}], Journal(tmp_path, "dicts", {}, resume=True))
        assert rows == [{"a": 1}, {"b": 2}]


@pytest.mark.parametrize("address", ["tcp://host:notaport", "inproc://x", "tcp://:::", "tcp://" + "a" * 3000 + ":1",
                                     "tcp://127.0.0.1:99999", "tcp://", "http://127.0.0.1:8786"])
def test_a_malformed_scheduler_address_is_refused_at_once(address):
    with pytest.raises(UvrpError, match="--scheduler: expected an address"):
        DaskRunner(address)
