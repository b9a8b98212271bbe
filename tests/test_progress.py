"""Progress lines: one per named run, or a count with the failures so far."""

from __future__ import annotations

from gtctlc.progress import Progress


def test_a_line_per_named_run_with_the_time_since_the_phase_began(capsys):
    clock = iter([10.0, 10.1, 10.35, 11.0]).__next__  # the start, then each step
    p = Progress(3, clock=clock)
    p.step(True, "ok", label="step/CTC")
    p.step(False, "diverged", label="step/SMC")
    p.step(True, label="figures/step.png")
    p.close()
    assert capsys.readouterr().err.splitlines() == [
        "[1/3] step/CTC: ok (at 0.10 s)", "[2/3] step/SMC: diverged (at 0.35 s)",
        "[3/3] figures/step.png: at 1.00 s"]


def test_steps_from_several_threads_are_all_counted(capsys):
    import threading

    p = Progress(400, every=1000)
    threads = [threading.Thread(target=lambda: [p.step() for _ in range(100)])
               for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert p.done == 400 and capsys.readouterr().err.splitlines() == ["[400/400] runs"]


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
