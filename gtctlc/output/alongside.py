"""Work that waits on an executor's workers while this thread does the rest.

A run folder's figures are drawn on the pool its runs used while this process writes
the tables (:mod:`gtctlc.output.writer`, :mod:`gtctlc.study.sweep_result`): the wait
for the pool happens on a thread of :func:`alongside`. An interrupt (SIGINT, SIGTERM,
SIGHUP) reaching the main thread aborts the pool, so that its workers are terminated
at once, and the thread is never waited for.
"""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

__all__ = ["alongside"]


@contextmanager
def alongside(pool) -> Iterator[ThreadPoolExecutor]:
    """A one-thread executor to submit the waiting on ``pool`` (an open executor, or None)
    to; on KeyboardInterrupt the pool is aborted (local processes: terminated now)."""
    background = ThreadPoolExecutor(1, thread_name_prefix="gtctlc-alongside")
    try:
        yield background
    except KeyboardInterrupt:
        abort = getattr(pool, "abort", None)
        if abort is not None:
            abort()
        raise
    finally:
        background.shutdown(wait=False, cancel_futures=True)
