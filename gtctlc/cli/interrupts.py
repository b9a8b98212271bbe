"""SIGTERM and SIGHUP handled like Ctrl-C: one exception in the main thread, then a clean
shutdown.

Inside :func:`signals_as_interrupts`, the first SIGINT, SIGTERM or SIGHUP (the terminal
closed) raises
:class:`Interrupted` (a ``KeyboardInterrupt``) in the main thread, so that every layer
that already stops cleanly on Ctrl-C does the same on SIGTERM: executors cancel their
pending tasks and terminate their worker processes, a staging folder is removed, a sweep
keeps its finished runs, a tuning its best gains so far. Later signals are noted and
ignored, so that this clean-up is not cut short (SIGKILL still ends the process at
once). :func:`exit_status` is then ``128 + signal``: 130 for SIGINT, 143 for SIGTERM, 129
for SIGHUP.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["Interrupted", "exit_status", "interrupted", "received", "signals_as_interrupts"]

_HANDLED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
_received: list[int] = []


class Interrupted(KeyboardInterrupt):
    """A SIGINT, SIGTERM or SIGHUP, raised where the main thread was.

    Attributes:
        signum: The signal's number.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def received() -> int | None:
    """The first signal caught in the current :func:`signals_as_interrupts` block, or None
    (a KeyboardInterrupt raised some other way)."""
    return _received[0] if _received else None


def interrupted() -> str:
    """``"interrupted by SIGTERM"`` (or SIGINT), or ``"interrupted"`` when no signal was
    caught."""
    signum = received()
    return "interrupted" if signum is None else f"interrupted by {signal.Signals(signum).name}"


def exit_status() -> int:
    """128 + the caught signal's number (143 for SIGTERM); 130 when none was caught."""
    signum = received()
    return 128 + (signum if signum is not None else int(signal.SIGINT))


def _handler(signum: int, frame) -> None:
    first = not _received
    _received.append(signum)
    if first:
        raise Interrupted(signum)


@contextmanager
def signals_as_interrupts() -> Iterator[None]:
    """Within the block, SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted` (the first
    only).

    Outside the main thread (where Python cannot install handlers) this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _received.clear()
    previous = {s: signal.getsignal(s) for s in _HANDLED}
    for s in _HANDLED:
        signal.signal(s, _handler)
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
