"""The console, which results never depend on.

A run's folder is complete before its summary is printed (:mod:`gtctlc.cli.run`), and
inside :func:`guarded_console` no write to the console can end the command:

* a standard stream that is closed when gtctlc starts (``2>&-``) is opened on
  ``/dev/null`` first, so that no file gtctlc opens later gets its descriptor (and
  native code's messages for fd 2 never land in a run folder's file);
* a write that fails (``| head -1``: ``EPIPE``; ``> /dev/full``: ``ENOSPC``; ``EIO``) is
  recorded, and later writes to that stream are dropped; its descriptor is pointed at
  ``/dev/null`` so that the interpreter's last flush is quiet too;
* text the stream cannot encode (an ASCII or Latin-1 terminal) falls back to ASCII, each
  character that cannot be written by its nearest ASCII spelling (``—`` → ``-``,
  ``≤`` → ``<=``, ``τ`` → ``tau``, ``q̇`` → ``q``), else ``?``.

:func:`console_failure` then says what failed, for the one line the command prints
about it on stderr (if stderr still works); the exit status stays the command's own.
"""

from __future__ import annotations

import codecs
import contextlib
import errno
import io
import os
import sys
import unicodedata
from collections.abc import Iterator
from typing import Any

__all__ = ["ASCII_FALLBACK", "ascii_fallback", "console_failure", "guarded_console"]

#: Name of the codec error handler that spells what an encoding lacks in ASCII.
ASCII_FALLBACK = "gtctlc-ascii"
_SPELLED = {"—": "-", "–": "-", "−": "-", "‐": "-", "·": ".", "…": "...", "≈": "~",
            "≤": "<=", "≥": ">=", "≠": "!=", "×": "x", "±": "+/-", "→": "->", "←": "<-",
            "²": "2", "³": "3", "¹": "1", "µ": "u", "°": "deg", "‘": "'", "’": "'",
            "“": '"', "”": '"', "τ": "tau", "λ": "lambda", "α": "alpha", "ζ": "zeta",
            "ω": "omega", "φ": "phi", "Σ": "sum", "∫": "int", "√": "sqrt", "Δ": "d",
            "θ": "theta", "Λ": "Lambda", "Γ": "Gamma", "ε": "eps", "σ": "sigma", "γ": "gamma",
            "ė": "e", "█": "#", "▏": "|", "▎": "|", "▍": "|", "▌": "|", "▋": "|", "▊": "|",
            "▉": "|"}


def ascii_fallback(char: str) -> str:
    """The nearest ASCII spelling of one character (``?`` when there is none)."""
    if char in _SPELLED:
        return _SPELLED[char]
    bare = "".join(c for c in unicodedata.normalize("NFKD", char)
                   if not unicodedata.combining(c))
    return bare if bare and bare.isascii() else ("" if unicodedata.combining(char) else "?")


def _spell(exc: UnicodeError) -> tuple[str, int]:
    if not isinstance(exc, UnicodeEncodeError):
        raise exc
    return "".join(ascii_fallback(c) for c in exc.object[exc.start:exc.end]), exc.end


codecs.register_error(ASCII_FALLBACK, _spell)


class _Guarded(io.TextIOBase):
    """A standard stream whose writes cannot raise (see the module docstring)."""

    def __init__(self, stream: Any, name: str) -> None:
        super().__init__()
        self.stream, self.name = stream, name
        self.failure: OSError | None = None
        with contextlib.suppress(AttributeError, ValueError, io.UnsupportedOperation):
            stream.reconfigure(errors=ASCII_FALLBACK)

    def write(self, text: str) -> int:
        if self.failure is None:
            try:
                self.stream.write(text)
            except UnicodeEncodeError:  # a stream that could not take the handler
                encoding = getattr(self.stream, "encoding", None) or "ascii"
                self._call(self.stream.write, text.encode(encoding, ASCII_FALLBACK).decode(
                    encoding))
            except (OSError, ValueError) as exc:
                self._fail(exc)
        return len(text)

    def flush(self) -> None:
        if self.failure is None:
            self._call(self.stream.flush)

    def _call(self, fn, *args) -> None:
        try:
            fn(*args)
        except (OSError, ValueError) as exc:
            self._fail(exc)

    def _fail(self, exc: Exception) -> None:
        self.failure = (exc if isinstance(exc, OSError)
                        else OSError(errno.EBADF, "the stream is closed"))
        with contextlib.suppress(OSError, ValueError, AttributeError, io.UnsupportedOperation):
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, self.stream.fileno())  # the interpreter's last flush goes nowhere
            os.close(null)

    def isatty(self) -> bool:
        try:
            return bool(self.stream.isatty()) and self.failure is None
        except (OSError, ValueError, AttributeError):
            return False

    def fileno(self) -> int:
        return int(self.stream.fileno())

    @property
    def encoding(self) -> str:  # type: ignore[override]
        return getattr(self.stream, "encoding", None) or "utf-8"

    def writable(self) -> bool:
        return True


def _open_standard_descriptors() -> None:
    """Open /dev/null on fds 0, 1, 2 where they are closed, so no later file takes them."""
    for fd, flags in ((0, os.O_RDONLY), (1, os.O_WRONLY), (2, os.O_WRONLY)):
        try:
            os.fstat(fd)
        except OSError:
            opened = os.open(os.devnull, flags)
            if opened != fd:
                os.dup2(opened, fd)
                os.close(opened)


_guards: list[_Guarded] = []


@contextlib.contextmanager
def guarded_console() -> Iterator[None]:
    """Within the block, ``sys.stdout`` and ``sys.stderr`` never raise (module docstring)."""
    _open_standard_descriptors()
    saved = sys.stdout, sys.stderr
    _guards[:] = [_Guarded(s if s is not None else open(os.devnull, "w"), name)  # noqa: SIM115
                  for s, name in ((sys.stdout, "stdout"), (sys.stderr, "stderr"))]
    sys.stdout, sys.stderr = _guards  # type: ignore[assignment]
    try:
        yield
    finally:
        for guard in _guards:
            guard.flush()
        sys.stdout, sys.stderr = saved


def console_failure() -> str | None:
    """What went wrong with the console in the last :func:`guarded_console` block, e.g.
    ``"stdout: No space left on device"``, or None. A closed pipe on stdout (a reader
    that stopped reading, ``| head``) is the reader's choice and not reported."""
    for guard in _guards:
        exc = guard.failure
        if exc is not None and not (guard.name == "stdout" and exc.errno == errno.EPIPE):
            return f"{guard.name}: {exc.strerror or exc}"
    return None
