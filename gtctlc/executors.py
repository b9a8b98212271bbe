"""One interface to run many independent tasks: in-process, local processes, or Dask.

Monte Carlo sweeps (:mod:`gtctlc.sweep`) and gain tuning (:mod:`gtctlc.tune`) are many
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
that task only; the others carry on. Ctrl-C (KeyboardInterrupt) cancels the pending
tasks, lets the running ones stop, and :meth:`Executor.run` returns what finished with
``interrupted=True``.

``fn`` and the items must be picklable for the process and Dask backends: a module-level
function and small dataclasses.
"""

from __future__ import annotations

import os
import sys
import time
import traceback
from abc import ABC, abstractmethod
from collections.abc import Callable, Generator, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from gtctlc.checks import integer
from gtctlc.errors import ExecutorError, TaskFailed

__all__ = [
    "PRELOAD",
    "Completed",
    "DaskExecutor",
    "Executor",
    "ProcessExecutor",
    "Progress",
    "SerialExecutor",
    "TaskError",
    "default_workers",
    "make_executor",
]


#: Modules a forkserver imports before forking workers: Pinocchio, the URDF parser
#: (yourdfpy pulls in trimesh) and the task modules, about 1 s per worker otherwise.
PRELOAD = ("gtctlc.experiments", "gtctlc.sweep", "gtctlc.tune", "gtctlc.fuzzy", "yourdfpy")


# ---------------------------------------------------------------------- results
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


def _capture(index: int, exc: BaseException) -> TaskError:
    tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    return TaskError(index, type(exc).__name__, str(exc), tb)


def _call(fn: Callable[[Any], Any], index: int, item: Any) -> tuple[bool, Any]:
    """Run one task where it lands; an exception comes back as data, not raised."""
    try:
        return True, fn(item)
    except Exception as exc:  # noqa: BLE001 - every task failure is data
        return False, _capture(index, exc)


def _ignore_sigint() -> None:
    """Worker initializer: Ctrl-C is the parent's to handle (it cancels the tasks)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


# ---------------------------------------------------------------------- progress
class Progress:
    """Progress over completed tasks: tqdm on a terminal, plain lines otherwise, or none.

    Args:
        total: Number of tasks.
        quiet: Print nothing.
        desc: Label of the bar / prefix of the lines.
        every: Print a plain line every this many completions (and at the end).
    """

    def __init__(self, total: int, *, quiet: bool = False, desc: str = "runs",
                 every: int | None = None) -> None:
        self.total, self.done, self.failed, self.quiet, self.desc = total, 0, 0, quiet, desc
        self.every = every or max(1, total // 20)
        self.bar = None
        if not quiet and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="run", desc=desc, file=sys.stderr, leave=False)

    def step(self, ok: bool = True, note: str = "") -> None:
        """One more task finished (``ok=False``: it failed or diverged)."""
        self.done += 1
        self.failed += 0 if ok else 1
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.update(1)
            if self.failed:
                self.bar.set_postfix(failed=self.failed)
        elif self.done % self.every == 0 or self.done == self.total or note:
            extra = f", {self.failed} failed" if self.failed else ""
            print(f"[{self.done}/{self.total}] {self.desc}{extra}{': ' + note if note else ''}",
                  file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


# ---------------------------------------------------------------------- interface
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
            ok, value = _call(fn, i, item)
            yield i, value


class ProcessExecutor(Executor):
    """Runs the tasks on local processes (``concurrent.futures.ProcessPoolExecutor``).

    The pool starts on first use and lives until :meth:`close`, so per-process caches
    (e.g. the Experiment built once per worker) survive across calls. Workers ignore
    SIGINT: Ctrl-C reaches this process, which cancels the pending tasks. A worker
    process that dies (a crash in native code, ``os._exit``, the OOM killer) breaks the
    pool: the pool is restarted and the tasks that were in flight are re-run one at a
    time, so that only the task that kills its worker alone is recorded as a
    :class:`TaskError` of type ``BrokenProcessPool``.

    Args:
        workers: Number of processes, ≥ 1.
        start_method: multiprocessing start method; default ``"forkserver"`` on POSIX
            (safe with threads in the parent), ``"spawn"`` elsewhere.
        preload: Modules the forkserver imports once so that workers start warm
            (default :data:`PRELOAD`; missing ones are skipped).
        max_in_flight: Tasks submitted ahead of completion (default 4 × workers).
    """

    name = "process"

    def __init__(self, workers: int = 2, *, start_method: str | None = None,
                 preload: Sequence[str] = PRELOAD,
                 max_in_flight: int | None = None) -> None:
        self.workers = _check_workers(workers)
        if start_method is None:
            import multiprocessing as mp

            start_method = ("forkserver" if "forkserver" in mp.get_all_start_methods()
                            else "spawn")
        self.start_method = start_method
        self.preload = tuple(preload)
        self.max_in_flight = max_in_flight or 4 * self.workers
        self._pool = None

    def start(self) -> None:
        """Start the worker processes now, in the background (they otherwise start on the
        first task), so that their start-up (the forkserver's preload, about 1 s) overlaps
        the caller's own work. Returns at once."""
        import threading

        pool = self._ensure_pool()  # created here, so no other thread makes a second one

        def warm() -> None:  # submit blocks until the forkserver has preloaded
            for _ in range(self.workers):
                pool.submit(int)

        threading.Thread(target=warm, name="gtctlc-pool-start", daemon=True).start()

    def _ensure_pool(self):
        if self._pool is None:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            ctx = mp.get_context(self.start_method)
            if self.start_method == "forkserver" and self.preload:
                ctx.set_forkserver_preload(list(self.preload))
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx,
                                             initializer=_ignore_sigint)
        return self._pool

    def imap(self, fn: Callable[[Any], Any],
             items: Sequence[Any]) -> Generator[tuple[int, Any], None, None]:
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        items = list(items)
        todo = list(range(len(items)))[::-1]  # a stack: pop() gives index order
        suspects: list[int] = []  # in flight when a worker died: re-run one at a time
        alone: set[int] = set()  # suspects that ran with nothing else in flight
        running: dict[Any, int] = {}
        try:
            while todo or running or suspects:
                if suspects:
                    if not running:
                        i = suspects.pop()
                        alone.add(i)
                        running[self._submit(fn, i, items[i])] = i
                else:
                    while todo and len(running) < self.max_in_flight:
                        i = todo.pop()
                        running[self._submit(fn, i, items[i])] = i
                done, _ = wait(list(running), return_when=FIRST_COMPLETED)
                lost: list[int] = []
                for fut in done:
                    i = running.pop(fut)
                    exc = fut.exception()
                    if exc is None:
                        yield i, fut.result()[1]
                    elif not isinstance(exc, BrokenProcessPool):
                        yield i, _capture(i, exc)
                    elif i in alone:  # it ran alone: it killed its worker
                        yield i, TaskError(i, "BrokenProcessPool",
                                           "the worker process died while running this task "
                                           "(run alone to make sure)")
                    else:
                        lost.append(i)
                if lost:  # a worker died: every task in flight went down with the pool
                    lost += list(running.values())
                    running.clear()
                    self._restart()
                    suspects = sorted(set(suspects) | set(lost), reverse=True)
        except BaseException:  # KeyboardInterrupt or generator closed early
            for fut in running:
                fut.cancel()
            if self._pool is not None:
                self._pool.shutdown(wait=True, cancel_futures=True)
                self._pool = None
            raise

    def _submit(self, fn, i: int, item):
        from concurrent.futures.process import BrokenProcessPool

        try:
            return self._ensure_pool().submit(_call, fn, i, item)
        except BrokenProcessPool:  # a worker died since the last wait
            self._restart()
            return self._ensure_pool().submit(_call, fn, i, item)

    def _restart(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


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
        self.workers = _check_workers(workers)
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
                with _sigint_ignored():  # inherited: Ctrl-C is this process's to handle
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
        futures = [client.submit(_call, fn, i, item, key=f"{token}-{i}", pure=False)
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
                    yield i, (_capture(i, exc) if exc is not None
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


@contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Ignore SIGINT while child processes start (they inherit it); main thread only."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def _dask_threads(client) -> int:
    info = client.scheduler_info().get("workers", {})
    return max(1, sum(w.get("nthreads", 1) for w in info.values()))


# ---------------------------------------------------------------------- choosing
def _check_workers(workers) -> int:
    return int(integer(workers, "workers", minimum=1))  # type: ignore[arg-type]


def default_workers() -> int:
    """Local processes by default: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def make_executor(workers: int | None = None, dask: str | None = None) -> Executor:
    """The executor the CLI options name.

    Args:
        workers: Local processes (default: the usable CPUs); 1 runs serially in this
            process. With ``dask="local"`` the LocalCluster's process count.
        dask: A Dask scheduler address (``tcp://host:8786``), or ``"local"`` for a
            loopback LocalCluster; None for local processes.
    """
    if workers is not None:
        _check_workers(workers)
    if dask is not None:
        return DaskExecutor(dask, workers=workers or default_workers())
    n = workers or default_workers()
    return SerialExecutor() if n == 1 else ProcessExecutor(n)
