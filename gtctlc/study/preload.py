"""What a worker process that runs experiments imports before its first task.

A name list only, importable without Pinocchio or NumPy, so that a command can start its
workers (:meth:`gtctlc.study.executors.ProcessExecutor.start`: the forkserver imports
them, about 1 s) before it imports them itself to build its experiment.
"""

from __future__ import annotations

__all__ = ["WORKER_MODULES"]

#: Modules a worker process that runs experiments wants imported before its first task
#: (Pinocchio, the controllers and the fuzzy layer); callers hand them to
#: :class:`~gtctlc.study.executors.ProcessExecutor` as ``preload``.
WORKER_MODULES = ("gtctlc.study.experiment", "gtctlc.fuzzy")
