"""The guarded console (gtctlc.cli.console): writes that cannot end a command."""

from __future__ import annotations

import errno
import io
import sys

import pytest

from gtctlc.cli.console import ASCII_FALLBACK, ascii_fallback, console_failure, guarded_console


@pytest.mark.parametrize("char, spelled", [("—", "-"), ("≤", "<="), ("τ", "tau"), ("×", "x"),
                                           ("é", "e"), ("q̇"[1], ""), ("±", "+/-"), ("☃", "?"),
                                           ("²", "2"), ("µ", "u"), ("a", "a")])
def test_ascii_spellings(char, spelled):
    assert ascii_fallback(char) == spelled


def test_the_handler_keeps_what_the_encoding_has():
    text = "τ ≤ 0.5 N·m², q̇ — 6.44 %"
    assert text.encode("ascii", ASCII_FALLBACK) == b"tau <= 0.5 N.m2, q - 6.44 %"
    assert text.encode("latin-1", ASCII_FALLBACK).decode("latin-1") == "tau <= 0.5 N·m², q - 6.44 %"


class _Failing(io.StringIO):
    def __init__(self, code: int) -> None:
        super().__init__()
        self.code, self.writes = code, 0

    def write(self, text):
        self.writes += 1
        raise OSError(self.code, "boom")


@pytest.mark.parametrize("code, reported", [(errno.EPIPE, None),
                                            (errno.ENOSPC, "stdout: boom")])
def test_a_failing_stdout_is_recorded_and_then_left_alone(monkeypatch, code, reported):
    stream = _Failing(code)
    monkeypatch.setattr(sys, "stdout", stream)
    with guarded_console():
        print("one")
        print("two")
        assert sys.stdout is not stream
    assert sys.stdout is stream and stream.writes == 1  # the second print was dropped
    assert console_failure() == reported


def test_a_failing_stderr_is_reported_even_for_a_closed_pipe(monkeypatch):
    monkeypatch.setattr(sys, "stderr", _Failing(errno.EPIPE))
    with guarded_console():
        print("x", file=sys.stderr)
    assert console_failure() == "stderr: boom"


def test_a_missing_stream_becomes_a_sink(monkeypatch):
    monkeypatch.setattr(sys, "stderr", None)
    with guarded_console():
        print("nowhere", file=sys.stderr)
        assert not sys.stderr.isatty()
    assert console_failure() is None


def test_an_ascii_stream_gets_ascii(monkeypatch):
    raw = io.BytesIO()
    stream = io.TextIOWrapper(raw, encoding="ascii")
    monkeypatch.setattr(sys, "stdout", stream)
    with guarded_console():
        print("|OS − 6.44| ≤ 0.5")
    stream.flush()
    assert raw.getvalue() == b"|OS - 6.44| <= 0.5\n" and console_failure() is None
