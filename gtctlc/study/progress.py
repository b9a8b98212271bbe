"""Progress over finished runs: a tqdm bar on a terminal, plain lines otherwise, or none.

One class for the suite, the sweep and the tuner's runs. A caller that names each run
(``step(label=...)``, the suite) gets one line per run with its status and time; a
caller that does not (the sweep) gets a line every ``every`` runs with the failures so
far. Lines go to stderr, so that stdout keeps only the results.
"""

from __future__ import annotations

import sys

__all__ = ["Progress"]


class Progress:
    """Progress over a known number of tasks.

    Args:
        total: Number of tasks.
        quiet: Print nothing.
        desc: Label of the bar and prefix of the count lines.
        every: Print a count line every this many completions (and at the end); default
            about every 5 %.
    """

    def __init__(self, total: int, *, quiet: bool = False, desc: str = "runs",
                 every: int | None = None) -> None:
        self.total, self.done, self.failed, self.quiet, self.desc = total, 0, 0, quiet, desc
        self.every = every or max(1, total // 20)
        self.bar = None
        if not quiet and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="run", desc=desc, file=sys.stderr, leave=False)

    def step(self, ok: bool = True, note: str = "", *, label: str = "") -> None:
        """One more task finished.

        Args:
            ok: It finished well (False: it failed or diverged).
            note: What to say about it (e.g. ``"ok (0.12 s)"``).
            label: The task's name (e.g. ``"step/CTC"``): a line per task, ``label: note``.
        """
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
            print(f"[{self.done}/{self.total}] {label}: {note}", file=sys.stderr, flush=True)
        elif self.done % self.every == 0 or self.done == self.total or note:
            extra = f", {self.failed} failed" if self.failed else ""
            print(f"[{self.done}/{self.total}] {self.desc}{extra}{': ' + note if note else ''}",
                  file=sys.stderr, flush=True)

    def close(self) -> None:
        """Remove the bar (a no-op without one)."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
