"""Experiments on Dask (issue 13): the wall time of one mid-sized `table2` sweep on the local
process pool and on a two-worker loopback cluster (a `dask scheduler` and two `dask worker`
processes, started here), the same rows from both, and Dask's overhead per job on short jobs.

    .venv/bin/python benchmarks/bench_dask.py [--instances 8] [--short-jobs 400]
"""

from __future__ import annotations

import argparse
import json
import platform
import socket
import subprocess
import sys
import time
from pathlib import Path

import args as argtypes
from uvrp.experiments import ProcessRunner, table2
from uvrp.experiments.dask_runner import DaskRunner

SIZES = ((5, 100), (8, 300))


def _cluster(port: int) -> list[subprocess.Popen]:
    dask = str(Path(sys.executable).with_name("dask"))
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    address = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              **quiet)]
    procs += [subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--no-dashboard", "--host",
                                "127.0.0.1"], **quiet) for _ in range(2)]
    from distributed import Client

    with Client(address, timeout=30) as c:
        c.wait_for_workers(2, timeout=60)
    return procs


def _strip(rows):
    return json.dumps([{k: ({kk: vv for kk, vv in v.items() if kk != "runtime_s"} if isinstance(v, dict) else v)
                        for k, v in r.items()} for r in rows], sort_keys=True)


def _timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--instances", type=argtypes.count, default=8)
    ap.add_argument("--short-jobs", type=argtypes.count, default=400)
    a = ap.parse_args()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    procs = _cluster(port)
    try:
        cluster = DaskRunner(f"tcp://127.0.0.1:{port}")
        local = ProcessRunner(2)
        sweep = lambda runner: table2.run(a.instances, SIZES, seed=1, runner=runner)  # noqa: E731
        lr, lt = _timed(lambda: sweep(local))
        dr, dt = _timed(lambda: sweep(cluster))
        jobs = a.instances * len(SIZES)
        print(f"table2 sweep, {jobs} jobs ({a.instances} instances of {SIZES}, random + saga each):")
        print(f"  local pool, 2 processes: {lt:.1f} s; loopback Dask, 2 workers: {dt:.1f} s "
              f"(ratio {dt / lt:.2f}); same rows: {_strip(lr.rows) == _strip(dr.rows)}")
        short = list(range(a.short_jobs))
        _, l_short = _timed(lambda: local.map(abs, short))
        _, d_short = _timed(lambda: cluster.map(abs, short))
        print(f"{a.short_jobs} trivial jobs: local pool {1000 * l_short / len(short):.2f} ms per job, "
              f"Dask {1000 * d_short / len(short):.2f} ms per job (client connect included)")
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=20)
    print(f"machine: {platform.machine()} python {sys.version.split()[0]}")
    print(argtypes.command())


if __name__ == "__main__":
    argtypes.run(main)
