"""What Pinocchio's C++ parsers say: urdfdom's stderr lines, and messages without C++ paths.

urdfdom (the URDF parser inside Pinocchio) reports what it could not read on the
process's stderr, as ``Error:`` lines followed by the C++ source location, and then often
carries on: a ``mass="nan"`` becomes 0 kg. Python's ``sys.stderr`` never sees these lines,
so :func:`native_stderr` captures file descriptor 2 itself around a parse; the caller
turns ``Error:`` lines into a :class:`~gtctlc.errors.RobotError`. Messages shown to a user
never carry the parser's source paths (:func:`without_source_paths`).
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["native_stderr", "urdfdom_errors", "without_source_paths"]

#: One capture at a time: file descriptor 2 belongs to the whole process.
_LOCK = threading.Lock()
_SOURCE_PATH = re.compile(r"\S*/\S+\.(?:cpp|cc|cxx|hpp|hxx|h)\b(?::\d+)?")
_LOCATION_LINE = re.compile(r"^\s*(?:at line\b|From file:|in function:|at line:)", re.I)


class NativeOutput:
    """The bytes the C++ code wrote to stderr during a :func:`native_stderr` block."""

    def __init__(self) -> None:
        self.text = ""


@contextmanager
def native_stderr() -> Iterator[NativeOutput]:
    """Capture what native code writes to file descriptor 2 inside the block.

    Lines that are not urdfdom errors are written back to stderr afterwards, unchanged,
    so nothing is hidden; the urdfdom errors are the caller's to report
    (:func:`urdfdom_errors`).
    """
    out = NativeOutput()
    with _LOCK, tempfile.TemporaryFile() as sink:
        sys.stderr.flush()
        saved = os.dup(2)
        os.dup2(sink.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            out.text = sink.read().decode("utf-8", errors="replace")
            rest = [line for line in out.text.splitlines(keepends=True)
                    if not line.startswith("Error:") and not _LOCATION_LINE.match(line)]
            if rest:
                os.write(2, "".join(rest).encode())


def urdfdom_errors(text: str) -> list[str]:
    """urdfdom's ``Error:`` messages in captured stderr, each once, in order, without their
    C++ source locations."""
    found: list[str] = []
    for line in text.splitlines():
        if line.startswith("Error:"):
            message = without_source_paths(line.removeprefix("Error:"))
            if message and message not in found:
                found.append(message)
    return found


def without_source_paths(message: str) -> str:
    """A native message on one line, without C++ source paths, functions and line numbers.

    Coal's and Pinocchio's exceptions read ``From file: /project/src/….cpp / in function:
    … / at line: 91 / message: …``: only the message part is kept.
    """
    lines = [line.strip() for line in message.splitlines()]
    kept = [line.removeprefix("message:").strip() for line in lines
            if line and not _LOCATION_LINE.match(line)]
    return " ".join(_SOURCE_PATH.sub("<parser source>", " ".join(kept)).split())
