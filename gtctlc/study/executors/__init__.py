"""Executors: one interface to run many independent tasks, and the backends.

* :mod:`~gtctlc.study.executors.base`: :class:`Executor`, :class:`SerialExecutor`,
  :class:`TaskError`, :class:`Completed`.
* :mod:`~gtctlc.study.executors.process`: :class:`ProcessExecutor` (local processes).
* :mod:`~gtctlc.study.executors.dask`: :class:`DaskExecutor` (a Dask cluster).

:func:`make_executor` picks one as the CLI's ``--workers``/``--dask`` name it.
"""

from __future__ import annotations

from collections.abc import Sequence

from gtctlc.checks import usable_cpus
from gtctlc.study.executors.base import (
    Completed,
    Executor,
    SerialExecutor,
    TaskError,
    check_workers,
)
from gtctlc.study.executors.dask import DaskExecutor
from gtctlc.study.executors.process import ProcessExecutor

__all__ = ["Completed", "DaskExecutor", "Executor", "ProcessExecutor", "SerialExecutor",
           "TaskError", "default_workers", "make_executor"]


def default_workers() -> int:
    """Local processes by default: the CPUs this process may use (one thread each)."""
    return usable_cpus()


def make_executor(workers: int | None = None, dask: str | None = None, *,
                  preload: Sequence[str] = ()) -> Executor:
    """The executor the CLI options name.

    Args:
        workers: Local processes (default: the usable CPUs); 1 runs serially in this
            process. With ``dask="local"`` the LocalCluster's process count.
        dask: A Dask scheduler address (``tcp://host:8786``), or ``"local"`` for a
            loopback LocalCluster; None for local processes.
        preload: Modules local worker processes import before their first task (see
            :class:`ProcessExecutor`).
    """
    if workers is not None:
        check_workers(workers)
    if dask is not None:
        return DaskExecutor(dask, workers=workers or default_workers())
    n = workers or default_workers()
    return SerialExecutor() if n == 1 else ProcessExecutor(n, preload=preload)
