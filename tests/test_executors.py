"""The executors: task errors as data, a dying worker, Ctrl-C, the backends' choice."""

from __future__ import annotations

import os
import time

import pytest

from gtctlc.errors import ArgumentError, ExecutorError, TaskFailed
from gtctlc.study.executors import (
    Completed,
    DaskExecutor,
    ProcessExecutor,
    SerialExecutor,
    TaskError,
    make_executor,
)


def _boom(x: int) -> int:
    if x == 2:
        raise ValueError(f"task {x} fails on purpose")
    return x * x


def _die(x: int) -> int:
    if x == 3:
        os._exit(7)  # the worker process dies under the task (as in a native crash)
    time.sleep(0.05)
    return -x


def _slow(x: int) -> int:
    time.sleep(0.2)
    return x


@pytest.mark.parametrize("kind", ["serial", "process"])
def test_executor_captures_task_exceptions_as_data(kind, processes):
    ex = SerialExecutor() if kind == "serial" else processes
    done = ex.run(_boom, range(5))
    assert done.complete and not done.interrupted
    assert [r for i, r in done.ordered() if i != 2] == [0, 1, 9, 16]
    (err,) = done.errors
    assert err.index == 2 and err.type == "ValueError"
    assert str(err) == "ValueError: task 2 fails on purpose"
    assert "_boom" in err.traceback
    assert ex.map(_boom, [0, 1, 3]) == [0, 1, 9]
    with pytest.raises(TaskFailed, match="task 2 failed: ValueError: task 2 fails"):
        ex.map(_boom, range(4))


def test_a_dying_worker_costs_only_its_own_task():
    with ProcessExecutor(2) as ex:
        done = ex.run(_die, range(8))
        assert done.complete
        assert {i: r for i, r in done.ordered() if i != 3} == {i: -i for i in range(8)
                                                              if i != 3}
        (err,) = done.errors
        assert err.index == 3 and err.type == "BrokenProcessPool"
        assert ex.map(abs, [-1, -2]) == [1, 2]  # the pool was restarted


def test_executor_dask_captures_exceptions(dask_client):
    with DaskExecutor(client=dask_client) as ex:
        done = ex.run(_boom, range(4))
        assert ex.map(_boom, [3, 1]) == [9, 1]
    assert [type(r) for _, r in done.ordered()] == [int, int, TaskError, int]


def test_ctrl_c_on_processes_cancels_pending_tasks():
    ex = ProcessExecutor(2)
    seen = []

    def on_result(i, r):
        seen.append(i)
        if len(seen) == 2:
            raise KeyboardInterrupt  # as if Ctrl-C arrived while filing a result

    try:
        done = ex.run(_slow, range(40), on_result=on_result)
    finally:
        ex.close()
    assert isinstance(done, Completed) and done.interrupted
    assert 2 <= len(done.results) < 40
    assert ex._pool is None  # shut down, the pending tasks cancelled


def test_an_interrupt_leaves_the_pending_tasks_to_the_pools_own_shutdown(monkeypatch):
    """CPython 3.11's pool, finding itself broken (its workers stopped), sets an exception
    on every pending work item; one already cancelled raises InvalidStateError in the
    pool's thread, a traceback on the console. So when the interrupt reaches the pool's
    stop, none of its pending work items has been cancelled by hand."""
    from gtctlc.study.executors import process

    pending_states = []
    stop = process.stop_pool

    def spy(pool, timeout=5.0):
        pending_states.extend(w.future.cancelled() for w in pool._pending_work_items.values())
        stop(pool, timeout)

    monkeypatch.setattr(process, "stop_pool", spy)
    ex = ProcessExecutor(2)
    seen = []

    def on_result(i, r):
        seen.append(i)
        if len(seen) == 2:
            raise KeyboardInterrupt

    try:
        assert ex.run(_slow, range(40), on_result=on_result).interrupted
    finally:
        ex.close()
    assert pending_states and not any(pending_states)


@pytest.mark.parametrize("make, match", [
    (lambda: ProcessExecutor(0), r"workers = 0: expected an integer ≥ 1"),
    (lambda: make_executor(workers=-2), r"workers = -2"),
])
def test_a_bad_worker_count_is_an_argument_error(make, match):
    with pytest.raises(ArgumentError, match=match):
        make()


def test_an_unreachable_dask_scheduler_is_an_executor_error():
    pytest.importorskip("distributed")
    with DaskExecutor("tcp://127.0.0.1:9", connect_timeout=1.0) as ex:
        with pytest.raises(ExecutorError, match="cannot reach the Dask scheduler at "
                                              "'tcp://127.0.0.1:9'"):
            ex.map(_boom, [1])


def test_make_executor_picks_the_backend():
    assert isinstance(make_executor(1), SerialExecutor)
    assert isinstance(make_executor(2), ProcessExecutor)
    ex = make_executor(2, dask="local")
    assert isinstance(ex, DaskExecutor) and ex.address is None and ex.workers == 2


def _thread_settings(_: int) -> dict:
    from gtctlc.study.executors.base import WORKER_THREADS

    return {k: os.environ.get(k) for k in WORKER_THREADS}


def test_worker_processes_start_with_one_thread_each():
    """The engine's parallelism is the processes: workers start with OMP/BLAS at one
    thread (unless this process set its own), so workers × threads ≤ the CPUs."""
    from gtctlc.study.executors.base import WORKER_THREADS

    given = {k: os.environ.get(k) for k in WORKER_THREADS}
    with ProcessExecutor(2) as ex:
        seen = ex.map(_thread_settings, range(2))
    want = {k: given[k] or "1" for k in WORKER_THREADS}
    assert seen == [want, want]


def _join_warm_up_threads() -> None:
    import threading

    for thread in threading.enumerate():
        if thread.name == "gtctlc-pool-start":
            thread.join(timeout=30)
            assert not thread.is_alive()


def test_closing_a_pool_while_it_warms_up_raises_in_no_thread(monkeypatch):
    """start() warms the workers from a thread; a close() (or restart) that shuts the pool
    down before that thread has submitted must not make it raise (forced here: the pool is
    shut down before the thread starts; then plain start/close pairs, which race so)."""
    import threading

    raised = []
    monkeypatch.setattr(threading, "excepthook", lambda args: raised.append(args.exc_value))
    ex = ProcessExecutor(workers=2)
    ex._ensure_pool().shutdown(wait=True)
    ex.start()
    _join_warm_up_threads()
    ex._pool = None
    for _ in range(3):
        ex = ProcessExecutor(workers=2)
        ex.start()
        ex.close()
        _join_warm_up_threads()
    assert raised == []


def _sleep_or_return(x: int) -> int:
    if x > 0:
        time.sleep(600)
    return x


def test_an_interrupt_stops_running_tasks_instead_of_waiting_for_them():
    from conftest import descendants, pid_alive

    already = set(descendants(os.getpid()))  # other fixtures' pools and clusters
    workers: list[int] = []

    def record_then_stop(i, r):
        workers.extend(p for p in descendants(os.getpid()) if p not in already
                       and "resource_tracker" not in _cmdline(p))
        raise KeyboardInterrupt

    t0 = time.monotonic()
    with ProcessExecutor(2) as ex:
        done = ex.run(_sleep_or_return, [0, 1, 2, 3], on_result=record_then_stop)
        assert done.interrupted and done.results == {0: 0}
        assert time.monotonic() - t0 < 300  # the tasks still running sleep 600 s: not awaited
        # The workers are the forkserver's children; the forkserver (this process's child,
        # shared by every pool here) may stay.
        forked = [p for p in workers if _parent(p) != os.getpid()]
        assert len(forked) >= 2 and not [p for p in forked if pid_alive(p)]


def test_abort_from_another_thread_stops_a_run_at_once():
    """What an interrupt during writing does to the figures drawn alongside: the run in the
    other thread returns at once, interrupted, and the aborted executor stays stopped."""
    import threading

    ex = ProcessExecutor(2)
    out: dict = {}
    drawing = threading.Thread(target=lambda: out.update(done=ex.run(_sleep_or_return,
                                                                     [1, 2, 3, 4])))
    drawing.start()
    deadline = time.monotonic() + 120
    while not getattr(ex._pool, "_processes", None) and time.monotonic() < deadline:
        time.sleep(0.05)  # the workers have started and taken the 600 s tasks
    workers = list(ex._pool._processes.values())
    ex.abort()
    drawing.join(300)  # the tasks sleep 600 s: not awaited
    assert not drawing.is_alive() and out["done"].interrupted and out["done"].results == {}
    assert workers and not any(p.is_alive() for p in workers)
    assert ex.run(_sleep_or_return, [0]).interrupted  # stays stopped
    ex.close()


def _parent(pid: int) -> int | None:
    try:
        with open(f"/proc/{pid}/stat") as f:
            stat = f.read()
    except OSError:
        return None
    return int(stat[stat.rindex(")") + 2:].split()[1])


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().replace(b"\0", b" ").decode()
    except OSError:
        return ""


#: A fresh interpreter (its own forkserver): the SIGINT handler of a process the
#: executor's forkserver forks, as it is before any initializer runs.
_FIRST_HANDLER = """
import concurrent.futures, multiprocessing, signal
from gtctlc.study.executors import ProcessExecutor

def handler():
    return (signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            and signal.getsignal(signal.SIGHUP) is signal.SIG_IGN)

if __name__ == "__main__":
    with ProcessExecutor(1) as ex:
        ex.start()  # starts the forkserver
        ctx = multiprocessing.get_context("forkserver")
        with concurrent.futures.ProcessPoolExecutor(1, mp_context=ctx) as bare:
            print(bare.submit(handler).result(), signal.getsignal(signal.SIGINT)
                  is signal.default_int_handler)
"""


def test_forked_workers_ignore_sigint_before_their_initializer_runs(tmp_path):
    """A Ctrl-C (or a hang-up) to the process group just as the workers are forked
    (test_faults' SIGINT and SIGHUP runs) must not raise in, or kill, a worker that has
    not yet ignored it: every process the forkserver forks starts with SIGINT and SIGHUP
    ignored, and this process keeps its handler."""
    import signal
    import subprocess
    import sys

    script = tmp_path / "first_handler.py"
    script.write_text(_FIRST_HANDLER)
    # The script starts with SIGINT at its default disposition, as from a terminal (a
    # pytest-xdist worker may have SIGINT ignored by an earlier test's code, and an
    # interpreter started with it ignored keeps it so instead of installing its handler).
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=120,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert (done.returncode, done.stdout) == (0, "True True\n"), done.stderr
    # (under `make test`, coverage may warn that a process measured nothing)
    assert "Traceback" not in done.stderr and "KeyboardInterrupt" not in done.stderr
