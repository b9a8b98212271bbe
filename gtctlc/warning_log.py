"""Every warning of a run, kept: recorded in full while the run works, shown as usual.

:func:`recorded` records, in full and once each, every warning issued inside it (by any
module: the rules' softening, a link inertia, the main guard, NumPy …), whatever the
caller's filters say, and issues each one again on the way out (also when the block
raises), through the caller's filters and display: a command line shows them as it
shows any warning, and the run folder keeps their full text (``warnings.txt``).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Iterator
from contextlib import contextmanager

__all__ = ["merged", "recorded", "warning_text"]


def warning_text(message: Warning | str, category: type[Warning]) -> str:
    """A warning as one line of full text: its category, a colon, its message."""
    return f"{category.__name__}: {' '.join(str(message).split())}"


def merged(*logs: Iterable[str]) -> list[str]:
    """The texts of several logs, in order, each once."""
    return list(dict.fromkeys(text for log in logs for text in log))


@contextmanager
def recorded(log: list[str]) -> Iterator[list[str]]:
    """Append to ``log`` the full text (:func:`warning_text`) of every warning issued in
    the block, once each, then issue them again as they came.

    Args:
        log: The list to append to (it is also what the block gets).
    """
    caught: list[warnings.WarningMessage] = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            yield log
    finally:
        for w in caught:
            text = warning_text(w.message, w.category)
            if text not in log:
                log.append(text)
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno,
                                   source=w.source)
