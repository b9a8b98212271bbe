"""Progress over finished tasks: a tqdm bar on a terminal, plain lines otherwise, or none.

One class for every phase: the suite's runs, the files of a run folder, the sweep's and
the tuner's runs. A caller that names each task (``step(label=...)``) gets one line per
task with its status and when it finished; a caller that does not (the sweep) gets a
line every ``every`` tasks with the failures so far. Every time shown means the same:
the wall time since the phase began (``at 1.23 s``), whether the tasks run here or on
worker processes. Lines go to stderr, so that stdout keeps only the results. Steps may
come from several threads.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable

__all__ = ["Progress"]


class Progress:
    """Progress over a known number of tasks.

    Args:
        total: Number of tasks.
        quiet: Print nothing.
        desc: Label of the bar and prefix of the count lines.
        every: Print a count line every this many completions (and at the end); default
            about every 5 %.
        unit: What a task is, for the bar (``"run"``, ``"file"``).
        clock: The wall clock [s] (for tests).
    """

    def __init__(self, total: int, *, quiet: bool = False, desc: str = "runs",
                 every: int | None = None, unit: str = "run",
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.total, self.done, self.failed, self.quiet, self.desc = total, 0, 0, quiet, desc
        self.every = every or max(1, total // 20)
        self.clock, self.start = clock, clock()
        self._lock = threading.Lock()
        self.bar = None
        if not quiet and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit=unit, desc=desc, file=sys.stderr, leave=False)

    def step(self, ok: bool = True, note: str = "", *, label: str = "") -> None:
        """One more task finished.

        Args:
            ok: It finished well (False: it failed or diverged).
            note: What to say about it (e.g. ``"ok"``, ``"diverged"``).
            label: The task's name (e.g. ``"step/CTC"``): a line per task,
                ``label: note (at <seconds since the phase began> s)``.
        """
        with self._lock:
            self._step(ok, note, label)

    def _step(self, ok: bool, note: str, label: str) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        if self.quiet:
            return
        if self.bar is not None:
            if label:
                self.bar.set_description(label)
            self.bar.update(1)
            if self.failed:
                self.bar.set_postfix(failed=self.failed)
        elif label:
            at = f"at {self.clock() - self.start:.2f} s"
            print(f"[{self.done}/{self.total}] {label}: {f'{note} ({at})' if note else at}",
                  file=sys.stderr, flush=True)
        elif self.done % self.every == 0 or self.done == self.total or note:
            extra = f", {self.failed} failed" if self.failed else ""
            print(f"[{self.done}/{self.total}] {self.desc}{extra}{': ' + note if note else ''}",
                  file=sys.stderr, flush=True)

    def close(self) -> None:
        """Remove the bar (a no-op without one)."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
