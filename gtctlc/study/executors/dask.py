"""A Dask distributed cluster: :class:`DaskExecutor` (the ``dask`` extra)."""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Generator, Sequence
from typing import Any

from gtctlc.errors import ExecutorError
from gtctlc.study.executors.base import (
    Executor,
    TaskError,
    call_task,
    capture_error,
    check_workers,
    sigint_ignored,
    single_threaded_workers,
)

__all__ = ["DaskExecutor"]


class DaskExecutor(Executor):
    """Runs the tasks on a Dask distributed cluster (needs ``pip install gtctlc[dask]``).

    Args:
        address: Scheduler address (``"tcp://host:8786"``), or None / ``"local"`` to start
            a ``LocalCluster`` of ``workers`` single-threaded processes on 127.0.0.1
            (no dashboard), closed with the executor.
        workers: Processes of the LocalCluster (ignored with an address), ≥ 1.
        client: An existing ``distributed.Client`` to use instead (not closed here).
        connect_timeout: How long to try to reach the scheduler [s].
    """

    name = "dask"

    def __init__(self, address: str | None = None, *, workers: int = 2, client=None,
                 connect_timeout: float = 10.0) -> None:
        self.address = None if address in (None, "local") else address
        self.connect_timeout = connect_timeout
        self.workers = check_workers(workers)
        self._client = client
        self._own_client = client is None
        self._cluster = None
        if client is not None:
            self.workers = _dask_threads(client)

    def _ensure_client(self):
        if self._client is None:
            try:
                from distributed import Client, LocalCluster
            except ImportError:
                raise ExecutorError("the Dask backend needs dask[distributed]: "
                                  "pip install 'gtctlc[dask]'") from None
            if self.address is None:
                single_threaded_workers()  # the LocalCluster's processes inherit it
                with sigint_ignored():  # inherited: Ctrl-C is this process's to handle
                    self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                                 processes=True, host="127.0.0.1",
                                                 dashboard_address=None)
                self._client = Client(self._cluster)
            else:
                try:
                    self._client = Client(self.address, timeout=self.connect_timeout)
                except OSError as exc:
                    raise ExecutorError(f"cannot reach the Dask scheduler at "
                                      f"{self.address!r}: {exc}") from None
            if self.address is not None:
                self.workers = _dask_threads(self._client)
        return self._client

    def imap(self, fn: Callable[[Any], Any],
             items: Sequence[Any]) -> Generator[tuple[int, Any], None, None]:
        from distributed import as_completed

        client = self._ensure_client()
        items = list(items)
        token = f"gtctlc-{os.getpid()}-{time.monotonic_ns()}"
        futures = [client.submit(call_task, fn, i, item, key=f"{token}-{i}", pure=False)
                   for i, item in enumerate(items)]
        index = {f.key: i for i, f in enumerate(futures)}
        pending = set(futures)
        try:
            for fut in as_completed(futures):
                pending.discard(fut)
                i = index[fut.key]
                if fut.status == "finished":
                    yield i, fut.result()[1]
                else:  # a dead worker (KilledWorker), a cancelled task, …
                    try:
                        exc = fut.exception()
                    except KeyboardInterrupt:
                        raise
                    except BaseException as why:  # cancelled futures raise CancelledError
                        exc = why
                    yield i, (capture_error(i, exc) if exc is not None
                              else TaskError(i, "Cancelled", f"task {fut.status}"))
                fut.release()
        except BaseException:
            if pending:
                client.cancel(list(pending))
            raise

    def close(self) -> None:
        if self._client is not None and self._own_client:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def _dask_threads(client) -> int:
    info = client.scheduler_info().get("workers", {})
    return max(1, sum(w.get("nthreads", 1) for w in info.values()))
