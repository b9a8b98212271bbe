"""Every warning kept: recorded in full (study/warning_log), written to warnings.txt and
the report, and shown on the console as one line of at most 100 characters."""

from __future__ import annotations

import sys
import warnings

import pytest

from gtctlc.cli import main
from gtctlc.cli.run import CONSOLE_WIDTH, short_warning
from gtctlc.errors import GainSofteningWarning, GtctlcWarning
from gtctlc.warning_log import merged, recorded, warning_text

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")

PANDA7 = ["panda7", "--duration", "0.2", "--scenarios", "step", "--controllers",
          "CTC,FSMC,CTLC", "--quiet", "--no-figures", "--no-animations"]


def test_recorded_keeps_each_warning_once_and_issues_it_again():
    log: list[str] = []
    with warnings.catch_warnings(record=True) as outer:
        warnings.simplefilter("always")
        with recorded(log):
            warnings.warn("first   one\n spread", GtctlcWarning, stacklevel=1)
            warnings.warn("first   one\n spread", GtctlcWarning, stacklevel=1)
            warnings.warn("a numpy one", RuntimeWarning, stacklevel=1)
    assert log == ["GtctlcWarning: first one spread", "RuntimeWarning: a numpy one"]
    assert [str(w.message) for w in outer] == ["first   one\n spread"] * 2 + ["a numpy one"]
    assert merged(["a", "b"], ["b", "c"]) == ["a", "b", "c"]


def test_recorded_whatever_the_callers_filters_and_also_when_the_block_raises():
    log: list[str] = []
    with warnings.catch_warnings(record=True) as outer:
        warnings.simplefilter("ignore")  # the caller hides them: they are still kept
        with pytest.raises(ValueError), recorded(log):
            warnings.warn("kept", UserWarning, stacklevel=1)
            raise ValueError
    assert log == ["UserWarning: kept"] and outer == []


def test_a_warning_on_the_console_is_one_line_pointing_to_warnings_txt():
    long = GainSofteningWarning("controllers.FSMC: " + "x " * 300, "controllers.FSMC: short")
    assert short_warning(long, GainSofteningWarning, "f", 1) == \
        "gtctlc: warning: controllers.FSMC: short (see warnings.txt)\n"
    plain = short_warning(UserWarning("word " * 100), UserWarning, "f", 1)
    assert len(plain.rstrip("\n")) <= CONSOLE_WIDTH and plain.endswith("… (see warnings.txt)\n")
    try:  # a failing run leaves no folder: the console gets the full text
        raise RuntimeError
    except RuntimeError:
        assert sys.exc_info()[0] is RuntimeError
        assert short_warning(long, GainSofteningWarning, "f", 1) == \
            f"gtctlc: warning: {' '.join(str(long).split())}\n"


def test_warnings_txt_holds_every_warning_in_full(tmp_path):
    """The warnings Python saw while the suite ran (recorded here, independently of the
    run's own log), each in full, are warnings.txt's lines and the report's list."""
    from gtctlc.config import load_config
    from gtctlc.output.writer import write_run
    from gtctlc.study.suite import run_suite

    cfg = load_config("panda7").with_duration(0.2)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        result = run_suite(cfg, scenarios=["step"], controllers=["CTC", "FSMC", "CTLC"])
    texts = list(dict.fromkeys(f"{w.category.__name__}: {' '.join(str(w.message).split())}"
                               for w in seen))
    # only the controllers that run are built (config/selection): 2 of them softened
    assert [t.split(":")[1] for t in texts] == [" controllers.FSMC", " controllers.CTLC"]
    assert all(len(t) > 300 for t in texts)  # the full text, not the console's line
    folder = write_run(result, tmp_path / "run", figures=False, animations=False)
    lines = (folder / "warnings.txt").read_text().splitlines()
    assert lines[0] == "2 warnings, in full, one per line:"
    assert [x for x in lines[1:] if x] == texts
    report = (folder / "report.html").read_text()
    assert "<h2 id='warnings'>Warnings</h2>" in report and "href='#warnings'" in report
    assert report.count("<li>GainSofteningWarning: controllers.") == 2
    assert warning_text(seen[0].message, seen[0].category) in texts


def test_the_cli_shows_each_warning_on_one_line_and_keeps_it_in_full(tmp_path):
    """In its own process (pytest would catch the warnings): 2 short lines on stderr (FSMC
    and CTLC softened; the controllers that do not run are not built)."""
    import subprocess

    done = subprocess.run([sys.executable, "-m", "gtctlc.cli", "run", *PANDA7, "--out",
                           str(tmp_path / "r")], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    err = [x for x in done.stderr.splitlines() if x.startswith("gtctlc: warning")]
    assert len(err) == 2, done.stderr
    for line in err:
        assert len(line) <= CONSOLE_WIDTH and line.endswith(" (see warnings.txt)"), line
    assert err[0].startswith("gtctlc: warning: controllers.FSMC: softened (R9): offsets to ")
    kept = (tmp_path / "r" / "warnings.txt").read_text()
    assert kept.count("GainSofteningWarning: controllers.") == 2
    assert "R8 kept: λ lowered on panda_joint1, panda_joint3" in kept


def test_a_run_without_warnings_says_so(tmp_path, capsys):
    assert main(["run", "paper", "--duration", "0.1", "--scenarios", "step", "--controllers",
                 "CTC", "--quiet", "--no-figures", "--no-animations",
                 "--out", str(tmp_path / "r")]) == 0
    assert "warning" not in capsys.readouterr().err
    assert (tmp_path / "r" / "warnings.txt").read_text() == "No warnings.\n"
    assert "id='warnings'" not in (tmp_path / "r" / "report.html").read_text()
