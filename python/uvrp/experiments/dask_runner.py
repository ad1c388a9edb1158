"""A runner on a Dask cluster (`dask.distributed`): an existing one (`tcp://HOST:PORT`, for
example started with `dask scheduler` and `dask worker`, or by dask-jobqueue on SLURM or PBS),
or a `LocalCluster` of single-threaded worker processes started for the run.

Tasks are pure functions of their seeds, so a cluster computes the same rows as the local pool;
only the schedule differs. Workers must import the same `uvrp` (the same environment).
"""

from __future__ import annotations

import contextlib
import os
import re
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from ..errors import UvrpError
from . import checks
from .runners import Outcome, run_all
from ..limits import shown

T = TypeVar("T")
R = TypeVar("R")

#: tcp:// or tls:// with a host name, an IPv4 address or a bracketed IPv6 one, and a port.
ADDRESS = re.compile(r"^(tcp|tls)://([A-Za-z0-9](?:[A-Za-z0-9\-]{0,62}[A-Za-z0-9])?(?:\.[A-Za-z0-9]"
                     r"(?:[A-Za-z0-9\-]{0,62}[A-Za-z0-9])?)*|\[[0-9A-Fa-f:.]{2,45}\]):(\d{1,5})$")
#: How long to wait for a scheduler to answer.
CONNECT_TIMEOUT_S = 20


class DaskRunner:
    def __init__(self, scheduler: str | None = None, *, local_workers: int | None = None) -> None:
        """`scheduler`: the address of a running scheduler; None: start a LocalCluster with
        `local_workers` single-threaded processes (default: one per core)."""
        found = ADDRESS.match(scheduler) if isinstance(scheduler, str) and len(scheduler) <= 300 else None
        if scheduler is not None and (found is None or not 1 <= int(found.group(3)) <= 65535):
            raise UvrpError(f"--scheduler: expected an address like tcp://HOST:PORT (port 1-65535), "
                            f"got {str(scheduler)[:60]!r}")
        self.scheduler = scheduler
        self.local_workers = (os.cpu_count() or 1) if local_workers is None else checks.count(local_workers, "workers", checks.MAX_WORKERS)
        self.slots = self.local_workers

    def _client(self):
        from distributed import Client, LocalCluster

        if self.scheduler is None:
            cluster = LocalCluster(n_workers=self.local_workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            return Client(cluster), cluster
        return self._connect(Client), None

    def _connect(self, client_type):
        """A client of the scheduler, within `CONNECT_TIMEOUT_S` whatever answers there: Dask's
        own timeout does not cover a peer that accepts and stays silent (it waited for ever)."""
        where = f"--scheduler {self.scheduler}"
        if self.scheduler.startswith("tls://"):
            from distributed.security import Security

            security = Security()  # Dask's configuration, as the client would read it
            if not (security.tls_ca_file and security.tls_client_cert):
                raise UvrpError(f"{where}: tls:// needs TLS certificates in Dask's configuration "
                                "(distributed.comm.tls: ca-file and client.cert)")
        box: dict[str, Any] = {}

        def connect() -> None:
            try:
                box["client"] = client_type(self.scheduler, timeout=CONNECT_TIMEOUT_S)
            except BaseException as e:  # noqa: BLE001 - handed to the calling thread
                box["error"] = e

        thread = threading.Thread(target=connect, name="uvrp-dask-connect", daemon=True)
        thread.start()
        thread.join(CONNECT_TIMEOUT_S + 2)
        if thread.is_alive():
            raise UvrpError(f"{where}: no Dask scheduler answered within {CONNECT_TIMEOUT_S} s")
        e = box.get("error")
        if e is None:
            return box["client"]
        if isinstance(e, (OSError, TimeoutError, ValueError, UnicodeError)):
            raise UvrpError(f"{where}: no Dask scheduler answered ({str(e)[:200]})") from None
        if isinstance(e, MemoryError):  # what it sent, read as Dask's frames, claimed gigabytes
            raise UvrpError(f"{where}: something answered, but not a Dask scheduler") from None
        if isinstance(e, TypeError) and self.scheduler.startswith("tls://"):
            raise UvrpError(f"{where}: tls:// needs TLS certificates in Dask's configuration "
                            "(distributed.comm.tls)") from None
        raise e

    def outcomes(self, fn: Callable[[T], R], tasks: Sequence[T]) -> Iterator[Outcome]:
        from distributed import as_completed

        client, cluster = self._client()
        try:
            self.slots = max(1, sum(client.nthreads().values()))
            futures = {client.submit(fn, t, pure=False): j for j, t in enumerate(tasks)}
            try:
                for f in as_completed(futures):
                    if f.status == "error":
                        yield futures[f], False, f.exception()
                    else:
                        yield futures[f], True, f.result()
            finally:
                with contextlib.suppress(Exception):
                    client.cancel(list(futures))
        finally:
            with contextlib.suppress(Exception):
                client.close()
            if cluster is not None:
                with contextlib.suppress(Exception):
                    cluster.close()

    def map(self, fn: Callable[[T], R], tasks: Sequence[T], on_done: Callable[[], None] | None = None) -> list[R]:
        return run_all(self, fn, tasks, on_done)


def runner_for(workers: int | None, scheduler: str | None, cluster: str | None) -> Any:
    """The runner the command line asks for: a local process pool (default), a LocalCluster
    (`cluster='local'`) or an existing cluster (`scheduler`)."""
    from .runners import ProcessRunner

    if scheduler is not None and cluster is not None:
        raise UvrpError("--scheduler and --cluster: give one of them")
    if scheduler is not None:
        return DaskRunner(scheduler)
    if cluster == "local":
        return DaskRunner(local_workers=workers)
    if cluster is not None:
        raise UvrpError(f"--cluster: only 'local' is known, got {shown(cluster)}")
    return ProcessRunner(workers)
