"""Local worker processes: :class:`ProcessExecutor` on ``concurrent.futures``."""

from __future__ import annotations

import os
import tempfile
import threading
from collections.abc import Callable, Generator, Sequence
from typing import Any

from gtctlc.errors import ExecutorError
from gtctlc.output.staging import own_start, process_gone
from gtctlc.study.executors.base import (
    Executor,
    TaskError,
    call_task,
    capture_error,
    check_workers,
    sigint_ignored,
    single_threaded_workers,
)

__all__ = ["ProcessExecutor", "stop_pool"]


def _exit_with(parent: tuple[int, str], poll_s: float = 0.5) -> None:
    """Ends this worker once the process ``parent`` (pid, start token) has ended (polled
    every ``poll_s`` s).

    A pool worker waits for tasks on a pipe whose write end it holds itself, so a parent
    killed by SIGKILL, whose clean-up never runs, would leave it (and the forkserver,
    whose life it keeps) waiting for ever.
    """
    import time

    def watch() -> None:
        while not process_gone(*parent):
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, name="gtctlc-parent-watch", daemon=True).start()


def _init_worker(parent: tuple[int, str]) -> None:
    """Worker initializer: Ctrl-C and a hang-up are the parent's to handle (it cancels the
    tasks), and the worker ends with its parent, whatever ended it."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)  # a closed terminal: the parent stops it
    _exit_with(parent)


def stop_pool(pool, timeout: float = 5.0) -> None:
    """Shut a ``ProcessPoolExecutor`` down now: pending tasks cancelled, its worker
    processes terminated (SIGTERM; SIGKILL after ``timeout`` s) and reaped, so that none
    outlives an interrupt.

    A worker killed while it sends a result leaves half a message in the result pipe,
    and the pool's manager thread would wait for the rest for ever (and, at exit, the
    interpreter for that thread). Once the workers are dead, this process's own copy of
    the pipe's write end is closed, so that the thread reads end-of-file, marks the pool
    broken and exits. (CPython keeps the processes, the result queue and the manager
    thread in private attributes; each is used only if present.)
    """
    processes = list((getattr(pool, "_processes", None) or {}).values())
    results = getattr(pool, "_result_queue", None)
    manager = getattr(pool, "_executor_manager_thread", None)
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        if p.is_alive():
            p.terminate()
    for p in processes:
        p.join(timeout)
        if p.is_alive():
            p.kill()
            p.join(timeout)
    writer = getattr(results, "_writer", None)
    if writer is not None:
        writer.close()
    if manager is not None:
        manager.join(timeout)


class ProcessExecutor(Executor):
    """Runs the tasks on local processes (``concurrent.futures.ProcessPoolExecutor``).

    The pool starts on first use and lives until :meth:`close`, so per-process caches
    (e.g. the Experiment built once per worker) survive across calls. Workers ignore
    SIGINT: Ctrl-C (or SIGTERM, which the command line turns into the same interrupt)
    reaches this process, which cancels the pending tasks and terminates the worker
    processes, so that none is left running (:func:`stop_pool`). A worker
    process that dies (a crash in native code, ``os._exit``, the OOM killer) breaks the
    pool: the pool is restarted and the tasks that were in flight are re-run one at a
    time, so that only the task that kills its worker alone is recorded as a
    :class:`TaskError` of type ``BrokenProcessPool``.

    Args:
        workers: Number of processes, ≥ 1.
        start_method: multiprocessing start method; default ``"forkserver"`` on POSIX
            (safe with threads in the parent), ``"spawn"`` elsewhere.
        preload: Modules the forkserver imports once so that workers start warm, e.g.
            :data:`gtctlc.study.preload.WORKER_MODULES` (missing ones are skipped);
            default none: the executor knows nothing of its tasks.
        max_in_flight: Tasks submitted ahead of completion (default 4 × workers).
    """

    name = "process"

    def __init__(self, workers: int = 2, *, start_method: str | None = None,
                 preload: Sequence[str] = (),
                 max_in_flight: int | None = None) -> None:
        self.workers = check_workers(workers)
        if start_method is None:
            import multiprocessing as mp

            start_method = ("forkserver" if "forkserver" in mp.get_all_start_methods()
                            else "spawn")
        self.start_method = start_method
        self.preload = tuple(preload)
        self.max_in_flight = max_in_flight or 4 * self.workers
        self._pool = None
        self._aborted = False

    def start(self) -> None:
        """Start the worker processes now, in the background (they otherwise start on the
        first task), so that their start-up (the forkserver's preload, about 1 s) overlaps
        the caller's own work. Returns at once."""

        pool = self._ensure_pool()  # created here, so no other thread makes a second one

        def warm() -> None:  # submit blocks until the forkserver has preloaded
            from concurrent.futures.process import BrokenProcessPool

            try:
                for _ in range(self.workers):
                    pool.submit(int)
            except (RuntimeError, BrokenProcessPool):
                return  # closed or restarted before it was warm: nothing left to warm

        threading.Thread(target=warm, name="gtctlc-pool-start", daemon=True).start()

    def abort(self) -> None:
        """Stop at once, from any thread: pending tasks are cancelled and the workers
        terminated (:func:`stop_pool`), and a :meth:`run` in progress elsewhere returns
        ``interrupted``. Used when an interrupt reaches the main thread while another
        thread waits for tasks here (figures drawn alongside a run folder's other
        files). An aborted executor stays stopped."""
        self._aborted = True
        pool, self._pool = self._pool, None
        if pool is not None:
            stop_pool(pool)

    def _ensure_pool(self):
        if self._aborted:
            raise KeyboardInterrupt("the executor was aborted")
        if self._pool is None:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            single_threaded_workers()  # before the forkserver and the workers start
            ctx = mp.get_context(self.start_method)
            if self.start_method == "forkserver":
                from multiprocessing import forkserver

                if self.preload:
                    ctx.set_forkserver_preload(list(self.preload))
                # started here, not by the first worker (which may start in another
                # thread), so that it and every worker it forks ignore SIGINT from the
                # start: a worker restores the forkserver's inherited handler when it
                # is forked, and a Ctrl-C before _init_worker ran would otherwise raise
                # in it (a traceback of its own in the middle of the parent's clean-up)
                with sigint_ignored():
                    try:
                        forkserver.ensure_running()
                    except OSError as exc:  # its socket lives in TMPDIR (108 bytes at most)
                        raise ExecutorError(
                            f"cannot start worker processes: {exc.strerror or exc} (the "
                            "forkserver's socket is made in TMPDIR, "
                            f"{tempfile.gettempdir()!r}); set TMPDIR to a short folder, or "
                            "use --workers 1") from None
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx,
                                             initializer=_init_worker,
                                             initargs=((os.getpid(), own_start()),))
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
                if self._aborted:
                    raise KeyboardInterrupt("the executor was aborted")
                lost: list[int] = []
                for fut in done:
                    i = running.pop(fut)
                    exc = fut.exception()
                    if exc is None:
                        yield i, fut.result()[1]
                    elif not isinstance(exc, BrokenProcessPool):
                        yield i, capture_error(i, exc)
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
        except BaseException:  # KeyboardInterrupt (SIGINT/SIGTERM) or generator closed early
            # the pending tasks are cancelled by the pool's own shutdown (stop_pool), not
            # here: a future cancelled here stays among the pool's pending work items, and
            # if its manager thread finds the pool broken (the workers stopped) before it
            # sees the shutdown, CPython 3.11 sets an exception on that cancelled future
            # and prints the thread's InvalidStateError (test_faults' SIGTERM sweep, once)
            if self._pool is not None:  # the running tasks are stopped, not waited for
                stop_pool(self._pool)
                self._pool = None
            raise

    def _submit(self, fn, i: int, item):
        from concurrent.futures.process import BrokenProcessPool

        try:
            return self._ensure_pool().submit(call_task, fn, i, item)
        except BrokenProcessPool:  # a worker died since the last wait
            self._restart()
            return self._ensure_pool().submit(call_task, fn, i, item)

    def _restart(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
