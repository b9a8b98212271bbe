"""One interface to run many independent tasks: in-process, local processes, or Dask.

Monte Carlo sweeps (:mod:`gtctlc.study.sweep`) and gain tuning (:mod:`gtctlc.study.tune`) are many
independent simulations. They hand them to an :class:`Executor`, and every backend is
used the same way:

    with make_executor(workers=2) as ex:
        done = ex.run(fn, items)          # -> Completed: results by task index
        for i, r in ex.imap(fn, items):   # (index, result or TaskError) as tasks finish
            ...
        values = ex.map(fn, items)        # ordered list; raises TaskFailed (SciPy workers=)

* :class:`SerialExecutor` runs the tasks one by one in this process.
* :class:`ProcessExecutor` runs them on ``workers`` local processes
  (``concurrent.futures.ProcessPoolExecutor``, forkserver start method on POSIX).
* :class:`DaskExecutor` runs them on a Dask distributed cluster, given by its scheduler
  address or started here as a loopback ``LocalCluster`` (the ``dask`` extra).

Results arrive in completion order, each tagged with its task's index, so a caller that
files them by index gets the same table from every backend. An exception raised by a
task (or a worker process that died under it) is captured as a :class:`TaskError` for
that task only; the others carry on. Ctrl-C (KeyboardInterrupt, which the command line
also raises for SIGTERM) cancels the pending tasks, stops the running ones (local worker
processes are terminated), and :meth:`Executor.run` returns what finished with
``interrupted=True``.

``fn`` and the items must be picklable for the process and Dask backends: a module-level
function and small dataclasses.
"""

from __future__ import annotations

import time
import traceback
from abc import ABC, abstractmethod
from collections.abc import Callable, Generator, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from gtctlc.checks import integer
from gtctlc.errors import TaskFailed

__all__ = ["WORKER_THREADS", "Completed", "Executor", "SerialExecutor", "TaskError", "call_task",
           "capture_error", "check_workers", "sigint_ignored", "single_threaded_workers"]


@dataclass(frozen=True)
class TaskError:
    """A task that raised (or whose worker died) instead of returning.

    Attributes:
        index: The task's index in the submitted items.
        type: The exception's class name (e.g. ``"RobotError"``, ``"BrokenProcessPool"``).
        message: The exception's message.
        traceback: The formatted traceback from the worker ("" when unknown).
    """

    index: int
    type: str
    message: str
    traceback: str = ""

    def __str__(self) -> str:
        return f"{self.type}: {self.message}"


@dataclass
class Completed:
    """What :meth:`Executor.run` finished.

    Attributes:
        total: Number of tasks submitted.
        results: Result (or :class:`TaskError`) by task index, for the finished tasks.
        interrupted: Ctrl-C stopped the run before every task finished.
        seconds: Wall time of the run [s].
    """

    total: int
    results: dict[int, Any] = field(default_factory=dict)
    interrupted: bool = False
    seconds: float = 0.0

    @property
    def complete(self) -> bool:
        """Every task finished (with a result or an error)."""
        return len(self.results) == self.total

    def ordered(self) -> list[tuple[int, Any]]:
        """The finished (index, result) pairs in index order."""
        return sorted(self.results.items())

    @property
    def errors(self) -> list[TaskError]:
        """The tasks that raised, in index order."""
        return [r for _, r in self.ordered() if isinstance(r, TaskError)]


def capture_error(index: int, exc: BaseException) -> TaskError:
    """A task's exception as a :class:`TaskError` (with its formatted traceback)."""
    tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    return TaskError(index, type(exc).__name__, str(exc), tb)


def call_task(fn: Callable[[Any], Any], index: int, item: Any) -> tuple[bool, Any]:
    """Run one task where it lands; an exception comes back as data, not raised."""
    try:
        return True, fn(item)
    except Exception as exc:  # noqa: BLE001 - every task failure is data
        return False, capture_error(index, exc)


#: Thread counts a worker process starts with: the engine's Pinocchio calls run on one
#: OpenMP thread and the parallelism comes from the processes, so that workers × threads
#: stays within the CPUs (DESIGN.md, "One engine, vectorised over runs").
WORKER_THREADS = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                  "MKL_NUM_THREADS": "1"}


def single_threaded_workers() -> None:
    """Give the worker processes started from now on one thread each (OpenMP, BLAS).

    Sets :data:`WORKER_THREADS` in this process's environment, where not set already:
    worker processes (and the forkserver, started once per process) inherit it when
    they start, and libraries read it when they load. This process's own, already
    loaded libraries keep their threads.
    """
    import os

    for key, value in WORKER_THREADS.items():
        os.environ.setdefault(key, value)


@contextmanager
def sigint_ignored() -> Iterator[None]:
    """Ignore SIGINT and SIGHUP in this process while the block starts child processes
    (the forkserver, the resource tracker), which keep them ignored from their first
    instruction on (an ignored signal stays ignored across fork and exec): Ctrl-C, or
    the hang-up of a closed terminal, sent to the whole process group, is then this
    process's to handle (it stops its workers and removes what it staged), and no child
    dies of it on its own or prints a traceback. A signal that arrives inside the block
    is lost. Main thread only (elsewhere Python cannot change a handler: the block then
    changes nothing).
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGHUP)}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


def check_workers(workers) -> int:
    """A worker count: an integer ≥ 1 (ArgumentError otherwise)."""
    return int(integer(workers, "workers", minimum=1))  # type: ignore[arg-type]


class Executor(ABC):
    """Runs independent tasks ``fn(item)``; see the module docstring.

    Attributes:
        name: Backend name for reports (``"serial"``, ``"process"``, ``"dask"``).
        workers: Number of tasks that can run at once.
    """

    name: str = "executor"
    workers: int = 1

    @abstractmethod
    def imap(self, fn: Callable[[Any], Any],
             items: Sequence[Any]) -> Generator[tuple[int, Any], None, None]:
        """Yield ``(index, result or TaskError)`` as tasks complete (any order).

        Closing the generator early, or a KeyboardInterrupt while it waits, cancels the
        tasks not yet started (the interrupt is re-raised).
        """

    def run(self, fn: Callable[[Any], Any], items: Sequence[Any], *,
            on_result: Callable[[int, Any], None] | None = None) -> Completed:
        """Run every task; Ctrl-C stops cleanly and keeps the finished ones.

        Args:
            fn: The task function (module-level, picklable).
            items: One picklable argument per task.
            on_result: Called as ``on_result(index, result_or_error)`` per finished task.

        Returns:
            The finished results by index; ``interrupted`` tells whether Ctrl-C cut it short.
        """
        items = list(items)
        out = Completed(total=len(items))
        t0 = time.perf_counter()
        gen = self.imap(fn, items)
        try:
            for i, r in gen:
                out.results[i] = r
                if on_result is not None:
                    on_result(i, r)
        except KeyboardInterrupt:
            out.interrupted = True
        finally:
            gen.close()
            out.seconds = time.perf_counter() - t0
        return out

    def map(self, fn: Callable[[Any], Any], iterable: Iterable[Any]) -> list[Any]:
        """Results in input order, like the built-in ``map``; the first failure raises.

        This is the map-like callable SciPy's ``differential_evolution(workers=...)``
        expects (``executor.map`` or the executor itself).

        Raises:
            TaskFailed: a task raised; carries its TaskError.
            KeyboardInterrupt: after cancelling the pending tasks.
        """
        items = list(iterable)
        results: list[Any] = [None] * len(items)
        gen = self.imap(fn, items)
        try:
            for i, r in gen:
                if isinstance(r, TaskError):
                    raise TaskFailed(r)
                results[i] = r
        finally:
            gen.close()
        return results

    def __call__(self, fn: Callable[[Any], Any], iterable: Iterable[Any]) -> list[Any]:
        return self.map(fn, iterable)

    def start(self) -> None:  # noqa: B027 - backends with workers override it
        """Start the workers now rather than on the first task (a no-op here)."""

    def close(self) -> None:  # noqa: B027 - the serial backend holds nothing
        """Release the workers (a closed executor may be used again; it restarts them)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"{type(self).__name__}(workers={self.workers})"


class SerialExecutor(Executor):
    """Runs the tasks one after another in this process (no pickling at all)."""

    name = "serial"
    workers = 1

    def imap(self, fn: Callable[[Any], Any],
             items: Sequence[Any]) -> Generator[tuple[int, Any], None, None]:
        for i, item in enumerate(items):
            ok, value = call_task(fn, i, item)
            yield i, value
