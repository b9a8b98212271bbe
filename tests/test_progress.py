"""Progress lines: one per named run, or a count with the failures so far."""

from __future__ import annotations

from gtctlc.study.progress import Progress


def test_a_line_per_named_run(capsys):
    p = Progress(2)
    p.step(True, "ok (0.10 s)", label="step/CTC")
    p.step(False, "diverged (0.20 s)", label="step/SMC")
    p.close()
    assert capsys.readouterr().err.splitlines() == [
        "[1/2] step/CTC: ok (0.10 s)", "[2/2] step/SMC: diverged (0.20 s)"]


def test_count_lines_every_so_often_with_the_failures(capsys):
    p = Progress(4, desc="sweep", every=2)
    for ok in (True, False, True, True):
        p.step(ok)
    assert capsys.readouterr().err.splitlines() == [
        "[2/4] sweep, 1 failed", "[4/4] sweep, 1 failed"]


def test_quiet_says_nothing(capsys):
    p = Progress(1, quiet=True)
    p.step(False, "x", label="y")
    assert capsys.readouterr().err == "" and (p.done, p.failed) == (1, 1)
