"""``gtctlc sweep ARGS`` as a user runs it, with an account of this process's CPU time.

    python -m benchmarks.sweep_command OUT.json ARGS...

Runs the command line (:func:`gtctlc.cli.main`) in this fresh interpreter and writes
OUT.json: the wall time from this module's first line to the end [s], the process CPU
time of this (the main) process in all [s], and the part of it spent in the executor's
``run`` while it runs the sweep's blocks here (the serial backend: the runs themselves;
worker processes: only the waiting) [s]. The workers' CPU time is not in it.
"""

from __future__ import annotations

import time

T0, C0 = time.perf_counter(), time.process_time()


def _account() -> dict:
    """Wrap :meth:`Executor.run` to add up the CPU time this process spends in it while
    the sweep's blocks run."""
    from gtctlc.study.executors.base import Executor

    spent = {"executor_cpu_s": 0.0}
    run = Executor.run

    def timed(self, fn, items, *args, **kwargs):
        c = time.process_time()
        try:
            return run(self, fn, items, *args, **kwargs)
        finally:
            if getattr(fn, "__name__", "") == "run_block":
                spent["executor_cpu_s"] += time.process_time() - c

    Executor.run = timed  # type: ignore[method-assign]
    return spent


def main(argv: list[str]) -> int:
    import json
    from pathlib import Path

    from gtctlc.cli import main as gtctlc

    spent = _account()
    status = gtctlc(argv[1:])
    Path(argv[0]).write_text(json.dumps({
        "status": status, "wall_s": time.perf_counter() - T0,
        "main_cpu_s": time.process_time() - C0, **spent}))
    return status


if __name__ == "__main__":
    import sys

    raise SystemExit(main(sys.argv[1:]))
