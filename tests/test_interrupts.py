"""SIGTERM like Ctrl-C: the first signal raises in the main thread, later ones wait."""

from __future__ import annotations

import os
import signal

import pytest

from gtctlc.cli.interrupts import (
    Interrupted,
    exit_status,
    interrupted,
    received,
    signals_as_interrupts,
)


@pytest.mark.parametrize("signum, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_the_first_signal_raises_and_sets_the_exit_status(signum, status):
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    cleaned = False
    with pytest.raises(Interrupted) as info:
        with signals_as_interrupts():
            try:
                os.kill(os.getpid(), signum)
                for _ in range(10**6):  # the handler runs between bytecodes
                    pass
                pytest.fail("the signal did not interrupt")
            finally:
                os.kill(os.getpid(), signum)  # a second one during the clean-up: noted only
                for _ in range(10**5):
                    pass
                cleaned = True
    assert cleaned and isinstance(info.value, KeyboardInterrupt) and info.value.signum == signum
    assert received() == signum and exit_status() == status
    assert interrupted() == f"interrupted by {signal.Signals(signum).name}"
    assert {s: signal.getsignal(s) for s in before} == before  # handlers restored


def test_without_a_signal_the_status_is_ctrl_cs():
    with signals_as_interrupts():
        pass
    assert received() is None and exit_status() == 130 and interrupted() == "interrupted"
