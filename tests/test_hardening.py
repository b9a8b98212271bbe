"""The probes of issue 24 (hardening), one test or one table row each.

Each docstring (or row id) says what the issue saw on main; each test checks what must
hold now: a clear line and exit 2 for bad input, nothing lost, nothing written outside
the output folder, nothing a spreadsheet or a Markdown viewer would run. The CLI runs
in-process through ``main`` where it can, in real processes where a console, a signal
or a file descriptor is the fault.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from gtctlc.cli import main
from gtctlc.robot import shipped_urdf

from conftest import cli, namespace_available, on_tmpfs, one_error

SHORT = ["--duration", "0.05", "--quiet", "--no-animations", "--no-figures",
         "--controllers", "CTC"]



@pytest.fixture(autouse=True)
def _in_tmp_path(tmp_path, monkeypatch):
    """Every probe runs in its own empty folder (relative paths land there)."""
    monkeypatch.chdir(tmp_path)


def paper_text() -> str:
    from gtctlc.config import shipped_config

    return shipped_config("paper").read_text()


def user_arm(tmp_path: Path, urdf_edits: dict[str, str] | None = None,
             config_edits: dict[str, str] | None = None) -> Path:
    """paper.toml on a copy of the PUMA URDF (the user's arm), both edited."""
    text = shipped_urdf("puma560_3dof.urdf").read_text()
    for old, new in (urdf_edits or {}).items():
        assert old in text, old
        text = text.replace(old, new)
    (tmp_path / "arm").mkdir(exist_ok=True)
    (tmp_path / "arm" / "arm.urdf").write_text(text)
    config = paper_text().replace('urdf = "puma560_3dof.urdf"', 'urdf = "arm/arm.urdf"')
    for old, new in (config_edits or {}).items():
        assert old in config, old
        config = config.replace(old, new)
    (tmp_path / "arm.toml").write_text(config)
    return tmp_path / "arm.toml"


# ---------------------------------------------------------------------- names
@pytest.mark.parametrize("name", ["../../x", "a/b", "a\\u0000b"])
def test_the_config_name_is_not_a_path(tmp_path, capsys, name):
    """The issue saw: name = "../../x" (no --out) made the run folder anywhere the user can
    write; a / nested folders; a NUL gave a traceback."""
    (tmp_path / "deep" / "er").mkdir(parents=True)
    config = tmp_path / "deep" / "er" / "c.toml"
    config.write_text(paper_text().replace('name = "paper"', f'name = "{name}"'))
    for command in (["config", "validate", config], ["run", config, *SHORT]):
        status, out, err = cli(capsys, *command)
        assert status == 2 and out == ""
        one_error(err, r"name = '.*': expected one path component of ASCII letters, digits, "
                       r"spaces")
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["c.toml", "deep", "er"]


def test_a_controller_name_with_a_slash_is_refused_before_simulating(tmp_path, capsys):
    """The issue saw: a controller name with / passed validate and failed after simulating."""
    config = tmp_path / "c.toml"
    config.write_text(paper_text().replace("[controllers.CTC]", '[controllers."x/CTC"]\ntype = '
                                           '"CTC"').replace('"CTC", "SMC", "FSMC"',
                                                            '"x/CTC", "SMC", "FSMC"'))
    for command in (["config", "validate", config], ["run", config, *SHORT[:-2]]):
        status, out, err = cli(capsys, *command)
        assert status == 2 and out == ""
        one_error(err, r"controller name = 'x/CTC': expected one path component")
    assert list(tmp_path.iterdir()) == [config]


HOSTILE = {"joint1": "=HYPERLINK(&quot;http://evil.example/?&quot;&amp;A1,&quot;click&quot;)",
           "joint2": "&lt;img src=x onerror=alert(1)&gt;",
           "joint3": "+cmd|' /C calc'!A0"}
#: The names as the URDF's XML decodes them.
DECODED = {'=HYPERLINK("http://evil.example/?"&A1,"click")', "<img src=x onerror=alert(1)>",
           "+cmd|' /C calc'!A0"}


def _hostile_arm(tmp_path: Path) -> Path:
    return user_arm(tmp_path, {f'<joint name="{j}"': f'<joint name="{n}"'
                               for j, n in HOSTILE.items()})


def _text_cells(path: Path) -> list[str]:
    return [c for row in csv.reader(io.StringIO(path.read_text())) for c in row]


def _spreadsheet_would_run(cell: str) -> bool:
    if not cell or cell[0] not in "=+-@\t\r":
        return False
    try:
        float(cell)
        return False
    except ValueError:
        return True


def test_hostile_joint_names_are_quoted_in_every_csv_and_escaped_in_markdown(tmp_path, capsys):
    """The issue saw: joint names went unescaped into metrics.csv, sweep.csv and summary.csv
    (=HYPERLINK(…), +cmd|…) and raw HTML (<img src=x onerror=…>) into metrics.md."""
    config = _hostile_arm(tmp_path)
    status, out, err = cli(capsys, "run", config, *SHORT, "--out", "r")
    assert status == 0, err
    status, out, err = cli(capsys, "sweep", config, "--n", "2", "--duration", "0.05",
                            "--quiet", "--workers", "1", "--controllers", "CTC",
                            "--no-figures", "--out", "s")
    assert status == 0, err
    for path in (tmp_path / "r" / "metrics.csv", tmp_path / "s" / "sweep.csv",
                 tmp_path / "s" / "summary.csv", tmp_path / "s" / "plants.csv"):
        cells = _text_cells(path)
        assert not [c for c in cells if _spreadsheet_would_run(c)], path.name
        quoted = {"'" + n if _spreadsheet_would_run(n) else n for n in DECODED}
        assert quoted <= set(cells) or path.name == "plants.csv", (path.name, cells[:40])
    # numbers stay numbers: every metric still reads as one (none quoted)
    from gtctlc.analysis.metrics import METRIC_KEYS

    rows = list(csv.DictReader(io.StringIO((tmp_path / "r" / "metrics.csv").read_text())))
    assert len(rows) == 9 and all(float(r[k]) == float(r[k]) or r[k] == "nan"
                                  for r in rows for k in METRIC_KEYS)
    md = (tmp_path / "r" / "metrics.md").read_text()
    assert "<img" not in md and "&lt;img src=x onerror=alert(1)>" in md
    assert "+cmd\\|' /C calc'!A0" in md  # the | escaped: the table keeps its columns
    widths = {len(re.findall(r"(?<!\\)\|", line)) for line in md.splitlines()}
    assert len(widths) == 1
    report = (tmp_path / "r" / "report.html").read_text()
    assert "<img src=x" not in report
    # main's seed rows (per seed, mean, interval) and paired columns go the same way
    status, out, err = cli(capsys, "run", config, *SHORT, "--seeds", "2", "--out", "r2")
    assert status == 0, err
    cells = _text_cells(tmp_path / "r2" / "metrics.csv")
    assert not [c for c in cells if _spreadsheet_would_run(c)]
    assert "dist_rms_rad" in cells and "seed" in cells
    rows = list(csv.DictReader(io.StringIO((tmp_path / "r2" / "metrics.csv").read_text())))
    assert {r["joint"] for r in rows} == {"'" + n if _spreadsheet_would_run(n) else n
                                          for n in DECODED}
    md = (tmp_path / "r2" / "metrics.md").read_text()
    assert "<img" not in md and len({len(re.findall(r"(?<!\\)\|", line))
                                     for line in md.splitlines()}) == 1
    assert "<img src=x" not in (tmp_path / "r2" / "report.html").read_text()


# ---------------------------------------------------------------------- the command line
def _broken_ctlc(tmp_path: Path) -> Path:
    """paper.toml with CTLC's kp absurd: building CTLC fails (a one-line error)."""
    text = paper_text()
    line = "kp = [21.1151, 27.9730, 99.3884]       # [1/s²]"
    ctlc = text.index("[controllers.CTLC]")
    at = text.index(line, ctlc)
    (tmp_path / "c.toml").write_text(text[:at] + "kp = 1e300" + text[at + len(line):])
    return tmp_path / "c.toml"


def test_controllers_and_scenarios_limit_what_is_built_and_checked(tmp_path, capsys):
    """The issue saw: --controllers CTC,SMC,FSMC still derived (and failed on) CTLC's gains."""
    config = _broken_ctlc(tmp_path)
    status, out, err = cli(capsys, "run", config, *SHORT[:-2], "--out", "all")
    assert status == 2
    one_error(err, r"CTLC: gains kp = \[1e\+300, .* \(absurd gains\?\)")
    short = ["--duration", "0.05", "-q", "--workers", "1"]
    for command in (["run", config, *short, "--no-animations", "--no-figures",
                     "--controllers", "ctc,Smc,FSMC", "--scenarios", "STEP,model_error",
                     "--out", "r"],
                    ["sweep", config, "--n", "2", *short, "--no-figures", "--controllers",
                     "CTC,smc", "--out", "s"],
                    ["tune", config, "--controller", "fsmc", *short, "--popsize", "2",
                     "--maxiter", "1", "--out", "t"]):
        status, out, err = cli(capsys, *command)
        assert status == 0 and err == "", (command, err)
    manifest = json.loads((tmp_path / "r" / "manifest.json").read_text())
    assert manifest["controllers"] == ["CTC", "SMC", "FSMC"]
    assert manifest["scenarios"] == ["step", "model_error"]
    assert json.loads((tmp_path / "s" / "sweep.json").read_text())["controllers"] == ["CTC",
                                                                                       "SMC"]
    assert json.loads((tmp_path / "t" / "tune.json").read_text())["controller"] == "FSMC"


@pytest.mark.parametrize("command, match", [
    (["run", "--controllers", "ctcc"], r"unknown controller 'ctcc' \(did you mean 'CTC'\?\); "
                                       r"expected one of: CTC, CTLC, FSMC, GTCTLC, GTFSMC, SMC"),
    (["run", "--scenarios", "steps"], r"unknown scenario 'steps' \(did you mean 'step'\?\)"),
    (["run", "--controllers", "CTC,ctc"], r"controllers 'CTC' and 'CTC' are the same name"),
    (["sweep", "--n", "1", "--controllers", "gtfsmcc"],
     r"unknown controller 'gtfsmcc' \(did you mean 'GTFSMC'\?\)"),
    (["tune", "--controller", "smcc"], r"unknown controller 'smcc' \(did you mean 'SMC'\?\)"),
])
def test_names_on_the_command_line_get_a_did_you_mean(tmp_path, capsys, command, match):
    status, out, err = cli(capsys, *command, "--out", "x")
    assert status == 2 and out == ""
    one_error(err, match)
    assert list(tmp_path.iterdir()) == []


def test_q_is_quiet_on_every_command_that_has_quiet(capsys):
    from gtctlc.cli import parser

    p = parser()
    subs = next(a for a in p._actions if a.dest == "command").choices
    with_quiet = [name for name, sub in subs.items()
                  if any("--quiet" in a.option_strings for a in sub._actions)]
    assert with_quiet == ["run", "animate", "sweep", "tune", "bench"]
    for name in with_quiet:
        extra = {"animate": ["runs/x"], "tune": ["--controller", "CTC"]}.get(name, [])
        assert p.parse_args([name, *extra, "-q"]).quiet is True
        assert p.parse_args([name, *extra]).quiet is False


def test_workers_are_capped_at_the_cpus(tmp_path, capsys, monkeypatch):
    """The issue saw: --workers 1000 on 2 cores started 54-70 processes (5-7 GB) and was
    reported as process×1000."""
    import gtctlc.checks

    monkeypatch.setattr(gtctlc.checks, "usable_cpus", lambda: 1)
    status, out, err = cli(capsys, "sweep", "--n", "2", "--duration", "0.05", "--workers",
                           "1000", "--controllers", "CTC", "--quiet", "--no-figures",
                           "--out", "s")
    assert status == 0
    assert err == ("gtctlc: note: --workers 1000 is more than the 1 CPUs this process may "
                   "use; using 1\n")
    assert json.loads((tmp_path / "s" / "sweep.json").read_text())["backend"] == "serial×1"


# ---------------------------------------------------------------------- the console
def _gtctlc(args, cwd: Path, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "gtctlc.cli", *map(str, args)], cwd=cwd,
                            **kwargs)


def _complete(folder: Path) -> None:
    from gtctlc.output.runfolder import run_folder_problem

    assert run_folder_problem(folder) is None
    assert {"report.html", "metrics.json", "comparison.md"} <= {p.name for p in
                                                                folder.iterdir()}


RUN = ["run", "--duration", "0.05", "--no-animations", "--no-figures", "--controllers", "CTC",
       "--out", "r"]


def test_a_reader_that_stops_reading_loses_nothing(tmp_path):
    """The issue saw: gtctlc run | head -1 gave a BrokenPipeError and discarded the run."""
    proc = _gtctlc(RUN, tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    first = proc.stdout.readline()
    proc.stdout.close()  # as `head -1` does
    err = proc.communicate(timeout=300)[1].decode()
    assert proc.returncode == 0 and "Traceback" not in err and "Error" not in err, err
    assert first.decode().startswith("Step tracking (step)")
    _complete(tmp_path / "r")


@pytest.mark.parametrize("encoding", ["ascii", "latin-1"])
def test_a_console_that_cannot_encode_gets_ascii(tmp_path, encoding):
    """The issue saw: an ASCII or Latin-1 stdout gave a UnicodeEncodeError and no run."""
    done = subprocess.run([sys.executable, "-m", "gtctlc.cli", *RUN], cwd=tmp_path,
                          capture_output=True, timeout=300,
                          env={**os.environ, "PYTHONIOENCODING": encoding})
    assert done.returncode == 0, done.stderr
    out = done.stdout.decode(encoding)  # it is that encoding
    assert "overshoot ~ 6.44 %" in out or "overshoot ≈ 6.44 %" in out
    assert "d overshoot" in out and "std sigma per joint" in out  # Δ, σ spelled in ASCII
    assert "?" not in out.replace("(why: comparison.md):", "")
    _complete(tmp_path / "r")


def test_warnings_seed_intervals_and_deltas_on_an_ascii_console(tmp_path):
    """Main's console lines too (a warning on one line, the seeds' intervals, Δ columns):
    spelled in ASCII on an ASCII console, printed in full to warnings.txt (UTF-8)."""
    done = subprocess.run([sys.executable, "-m", "gtctlc.cli", "run", "panda7", "--duration",
                           "0.2", "--scenarios", "step,model_error", "--controllers", "fsmc",
                           "--seeds", "2", "--no-figures", "--no-animations", "-q", "--out",
                           "r"], cwd=tmp_path, capture_output=True, timeout=300,
                          env={**os.environ, "PYTHONIOENCODING": "ascii"})
    assert done.returncode == 0, done.stderr
    out, err = done.stdout.decode("ascii"), done.stderr.decode("ascii")
    assert err.startswith("gtctlc: warning: controllers.FSMC: softened (R9): offsets to ")
    assert err.endswith(", lambda lowered (see warnings.txt)\n") and err.count("\n") == 1
    assert "Over 2 seeds" in out and "d overshoot" in out and "?" not in out
    assert re.search(r"\d \[-?[\d.]+, -?[\d.]+\] \(j\d\)", out)  # mean [low, high] (jk)
    assert "λ lowered" in (tmp_path / "r" / "warnings.txt").read_text(encoding="utf-8")
    _complete(tmp_path / "r")


def test_the_run_folder_is_utf_8_whatever_the_locale(tmp_path):
    """A locale whose encoding is ASCII (LC_ALL=C without Python's UTF-8 mode) made
    comparison.md's '≈' a UnicodeEncodeError traceback; every text file of the run folder
    is UTF-8 (a URDF's joint name 'θ2' in metrics.csv and the trace CSV too), the console
    spelled in ASCII."""
    from gtctlc.sim.trace import Trace

    config = user_arm(tmp_path, {'<joint name="joint2"': '<joint name="θ2"'},
                      {"trace_csv = false": "trace_csv = true"})
    env = {k: v for k, v in os.environ.items() if not k.startswith(("LC_", "LANG"))}
    done = subprocess.run([sys.executable, "-m", "gtctlc.cli", "run", config, *SHORT,
                           "--out", "r"], cwd=tmp_path, capture_output=True, timeout=300,
                          env={**env, "LC_ALL": "C", "PYTHONUTF8": "0"})
    assert done.returncode == 0, done.stderr.decode()
    assert "overshoot ~ 6.44 %" in done.stdout.decode("ascii")
    folder = tmp_path / "r"
    assert "overshoot ≈ 6.44 %" in (folder / "comparison.md").read_text(encoding="utf-8")
    assert "θ2" in (folder / "metrics.csv").read_text(encoding="utf-8")
    assert Trace.load_csv(folder / "traces" / "step-CTC.csv").joint_names[1] == "θ2"
    _complete(folder)


def test_a_full_stdout_is_not_blamed_on_the_run_folder(tmp_path):
    """The issue saw: stdout to /dev/full was reported as the run folder's disk being full."""
    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "gtctlc.cli", *RUN, "--quiet"],
                              cwd=tmp_path, stdout=full, stderr=subprocess.PIPE, text=True,
                              timeout=300)
    assert done.returncode == 0
    assert done.stderr == ("gtctlc: note: the console failed (stdout: No space left on "
                           "device); what it shows is incomplete, the files written are not\n")
    _complete(tmp_path / "r")


def test_a_closed_stderr_loses_nothing_and_takes_no_file(tmp_path):
    """The issue saw: stderr closed (2>&-) ended in an AttributeError. With fd 2 closed, the
    first file opened would take it, and native code writing to stderr would write there."""
    proc = _gtctlc([*RUN[:-2], "--controllers", "CTC", "--out", "r"], tmp_path,
                   stdout=subprocess.PIPE, preexec_fn=lambda: os.close(2))
    out = proc.communicate(timeout=300)[0].decode()
    assert proc.returncode == 0 and "Results in" in out
    _complete(tmp_path / "r")
    config = (tmp_path / "r" / "config.toml").read_text()
    assert config.startswith('name = "paper"\n')


def test_a_disk_that_fills_during_a_workers_figure_is_one_line(tmp_path):
    """The issue saw: a disk filling while a worker drew a figure printed a 2 kB traceback as
    the error's one line."""
    done = on_tmpfs(tmp_path, "size=300k", "run", "--duration", "0.05", "--quiet",
                    "--no-animations", "--controllers", "CTC", "--workers", "2",
                    "--out", tmp_path / "mnt" / "r")
    assert done.returncode == 2, done.stderr
    # (under `make test`, coverage warns from the worker processes: those lines left out)
    err = "".join(line for line in done.stderr.splitlines(keepends=True)
                  if "CoverageWarning" not in line and "self.warn(" not in line)
    one_error(err, r"^gtctlc: error: cannot write run folder '.*mnt/r': No space left on "
                   r"device \(figures/\w+\.png\); nothing was left behind$")
    assert list((tmp_path / "mnt").iterdir()) == []


def test_a_failed_task_is_one_line_without_its_traceback(capsys, monkeypatch):
    import gtctlc.config
    from gtctlc.errors import TaskFailed
    from gtctlc.study.executors import TaskError

    def fail(*args, **kwargs):
        raise TaskFailed(TaskError(3, "ValueError", "bad gains",
                                   "Traceback (most recent call last):\n  File x\nValueError"))

    monkeypatch.setattr(gtctlc.config, "load_config", fail)
    status, out, err = cli(capsys, "run", *SHORT)
    assert status == 2 and err == "gtctlc: error: task 3 failed: ValueError: bad gains\n"


# ---------------------------------------------------------------------- file systems
def _run_folder(tmp_path: Path, name: str) -> Path:
    status = main(["run", *SHORT, "--out", str(tmp_path / name)])
    assert status == 0
    return tmp_path / name


def _listing(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.is_dir() or p.read_bytes()
            for p in sorted(folder.rglob("*"))}


@pytest.mark.parametrize("foreign", [False, True], ids=["gtctlc's", "with a file of mine"])
def test_force_onto_a_mount_point_replaces_its_contents(tmp_path, capsys, foreign):
    """The issue saw: --force onto a mount point (a bind mount, a container volume): an
    EBUSY traceback, and the new results lost."""
    if not namespace_available():
        pytest.skip("user namespaces (unshare --user --mount) are not available here")
    src = _run_folder(tmp_path, "src")
    if foreign:
        (src / "notes.txt").write_text("mine\n")
    before = _listing(src)
    capsys.readouterr()
    (tmp_path / "mnt").mkdir()
    script = ('mount --bind src mnt && "$@" --out mnt --force > /dev/null; echo "status $?"; '
              'grep -c " $PWD/mnt " /proc/self/mountinfo')
    done = subprocess.run(["unshare", "--user", "--map-root-user", "--mount", "sh", "-c",
                           script, "sh", sys.executable, "-m", "gtctlc.cli", "run", *SHORT],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    from gtctlc.output.runfolder import run_folder_problem

    if foreign:  # not provably gtctlc's: nothing touched
        assert done.stdout == "status 2\n1\n"
        one_error(done.stderr, r"--force will not replace run folder 'mnt': it holds files "
                               r"gtctlc did not write \(notes.txt\)")
        assert _listing(src) == before
        return
    assert done.stdout == "status 0\n1\n", done.stderr  # replaced, and still mounted
    assert done.stderr == ""
    assert run_folder_problem(src) is None and _listing(src) != before
    assert not [p for p in src.iterdir() if p.name.startswith(".")]  # no staging left
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mnt", "src"]


def test_animate_adds_videos_to_a_run_folder_that_is_a_mount_point(tmp_path, capsys):
    """gtctlc animate staged its videos beside the run folder: into a bind mount the
    renames failed (EXDEV), a traceback and an empty videos/ left in the folder. Staged
    inside the mount, they are renamed in; the folder stays provably gtctlc's."""
    pytest.importorskip("imageio_ffmpeg")
    if not namespace_available():
        pytest.skip("user namespaces (unshare --user --mount) are not available here")
    from gtctlc.output.runfolder import run_folder_problem

    src = _run_folder(tmp_path, "src")
    capsys.readouterr()
    (tmp_path / "mnt").mkdir()
    script = ('mount --bind src mnt && "$@" > /dev/null; echo "status $?"; '
              'grep -c " $PWD/mnt " /proc/self/mountinfo')
    done = subprocess.run(["unshare", "--user", "--map-root-user", "--mount", "sh", "-c",
                           script, "sh", sys.executable, "-m", "gtctlc.cli", "animate", "mnt",
                           "--video", "--width", "160", "--height", "96", "--no-gif", "-q"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.stdout == "status 0\n1\n", done.stderr  # added, and still mounted
    assert done.stderr == ""
    assert (src / "videos" / "step.mp4").stat().st_size > 0
    assert run_folder_problem(src) is None  # the manifest lists the video
    assert not [p for p in src.iterdir() if p.name.startswith(".")]  # no staging left
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mnt", "src"]


def test_a_destination_that_cannot_be_renamed_aside_keeps_the_new_results(tmp_path, capsys,
                                                                          monkeypatch):
    """Where the mount is not seen (no /proc), EBUSY at the end keeps this run's folder."""
    import errno

    import gtctlc.output.runfolder as runfolder

    _run_folder(tmp_path, "r")
    capsys.readouterr()
    real = runfolder.rename_noreplace

    def busy(src, dst):
        if Path(src) == tmp_path / "r":
            raise OSError(errno.EBUSY, os.strerror(errno.EBUSY), str(src))
        return real(src, dst)

    monkeypatch.setattr(runfolder, "rename_noreplace", busy)
    status, out, err = cli(capsys, "run", *SHORT, "--out", tmp_path / "r", "--force")
    assert status == 2
    one_error(err, r"--force cannot replace run folder '.*/r': Device or resource busy; this "
                   r"run's results are in '(.*r\.conflict-\d{8}-\d{6}-\d+)'")
    kept = Path(re.search(r"results are in '(.*)'", err)[1])
    from gtctlc.output.runfolder import run_folder_problem

    assert run_folder_problem(kept) is None and run_folder_problem(tmp_path / "r") is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r", kept.name]


@pytest.mark.parametrize("out", ["a\nb", "tab\there", "bell\x07"], ids=repr)
def test_a_control_character_in_out_is_one_line(tmp_path, capsys, out):
    """The issue saw: a newline in --out gave a traceback and left a staging folder that no
    later run removes."""
    status, printed, err = cli(capsys, "run", *SHORT, "--out", out)
    assert status == 2 and printed == ""
    one_error(err, r"run folder '.*': the path holds control characters \(\\[ntx]0?7?\); "
                   r"expected a path without them")
    assert list(tmp_path.iterdir()) == []


def test_a_long_out_name_leaves_room_for_the_staging_suffix(tmp_path, capsys):
    """The issue saw: a 235-character --out failed on the staging name (over 255 bytes)."""
    from gtctlc.output.runfolder import run_folder_problem

    name = "r" * 235
    status, out, err = cli(capsys, "run", *SHORT, "--out", name)
    assert status == 0, err
    assert run_folder_problem(tmp_path / name) is None
    assert [p.name for p in tmp_path.iterdir()] == [name]
    status, out, err = cli(capsys, "run", *SHORT, "--out", "x" * 256)
    assert status == 2
    one_error(err, r"cannot write run folder 'x+': File name too long")


# ---------------------------------------------------------------------- arms
LIFT = Path(__file__).parent / "data" / "lift_arm.urdf"


def _lift_config(tmp_path: Path, extra: str = "") -> Path:
    (tmp_path / "lift.toml").write_text(
        f'[robot]\nurdf = "{LIFT}"\nhome = [0.1, 0.0]\n{extra}\n[reference]\n'
        "amplitude = [0.1, 0.5]\n")
    return tmp_path / "lift.toml"


def test_a_urdf_without_visuals_runs_with_figures_and_tables(tmp_path, capsys):
    """The issue saw: a URDF with no <visual> validated, simulated all 18 runs, then exited
    2 at the animations and wrote nothing."""
    import warnings

    from gtctlc.errors import GtctlcWarning

    config = _lift_config(tmp_path)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        status, out, err = cli(capsys, "config", "validate", config)
        assert status == 0
        assert out.endswith("; no visual geometry: animations would be skipped)\n")
        status, out, err = cli(capsys, "run", config, "--duration", "0.2", "--quiet",
                               "--controllers", "CTC,SMC", "--out", "r")
    assert status == 0, err
    skipped = [w for w in seen if issubclass(w.category, GtctlcWarning)
               and "no visual geometry" in str(w.message)]
    assert len(skipped) == 1 and str(skipped[0].message) == (
        "lift_arm has no visual geometry (no <visual> in its URDF): the animations are "
        "skipped")
    names = {p.name for p in (tmp_path / "r").iterdir()}
    assert {"figures", "metrics.csv", "report.html", "traces"} <= names
    assert "animations" not in names
    assert sorted(p.name for p in (tmp_path / "r" / "figures").iterdir()) == [
        "disturbance.png", "model_error.png", "step.png"]
    # the lift (j1) is prismatic: the summaries' position and torque columns say so
    step = out.split("\n\n")[0].splitlines()
    assert step[2].split()[3:9] == ["m", "or", "rad", "m", "or", "rad"]  # e_ss, RMS
    assert "The noise's std σ per joint: " in out and " N, " in out and " N·m = " in out
    report = (tmp_path / "r" / "report.html").read_text()
    assert "steady_state_error_rad [m or rad]" in report and "RMS [m or rad]" in report


def test_a_urdf_without_visuals_and_video_true_skips_both_with_one_warning(tmp_path, capsys):
    """[output] video = true on an arm without visual geometry: the videos are skipped with
    the animations (one warning, kept in warnings.txt), the run folder has the rest."""
    pytest.importorskip("imageio_ffmpeg")
    config = _lift_config(tmp_path, "\n[output]\nvideo = true\n")
    status, out, err = cli(capsys, "config", "validate", config)
    assert status == 0
    assert out.endswith("; no visual geometry: animations and videos would be skipped)\n")
    import warnings

    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        status, out, err = cli(capsys, "run", config, "--duration", "0.2", "--quiet",
                               "--no-figures", "--controllers", "CTC", "--scenarios",
                               "step", "--out", "r")
    assert status == 0, err
    skipped = [str(w.message) for w in seen if "no visual geometry" in str(w.message)]
    assert skipped == ["lift_arm has no visual geometry (no <visual> in its URDF): the "
                       "animations and videos are skipped"]
    names = {p.name for p in (tmp_path / "r").iterdir()}
    assert "videos" not in names and "animations" not in names and "traces" in names
    assert skipped[0] in (tmp_path / "r" / "warnings.txt").read_text(encoding="utf-8")


def test_a_prismatic_joint_is_labelled_in_m_and_n(tmp_path, monkeypatch):
    """The issue saw: a prismatic joint labelled in rad."""
    import gtctlc.plots
    from gtctlc.output.figures import write_figures
    from gtctlc.robot import Robot
    from gtctlc.robot.units import PRISMATIC, REVOLUTE, joint_units
    from gtctlc.study.suite import run_suite

    robot = Robot.from_urdf(LIFT)
    assert joint_units(robot.model) == [PRISMATIC, REVOLUTE]
    assert PRISMATIC == ("m", "m/s", "N") and REVOLUTE == ("rad", "rad/s", "N·m")
    result = run_suite(str(_lift_config(tmp_path)), controllers=["CTC"], scenarios=["step"],
                       workers=1)
    assert [a.get_ylabel() for a in result.plot("step").axes] == ["q lift [m]",
                                                                 "q elbow [rad]"]
    drawn = []
    real = gtctlc.plots.plot_scenario

    def record(*args, **kwargs):
        fig = real(*args, **kwargs)
        drawn.append([a.get_ylabel() for a in fig.axes])
        return fig

    monkeypatch.setattr(gtctlc.plots, "plot_scenario", record)
    write_figures(result, tmp_path / "figures")
    assert drawn == [["q lift [m]", "e lift [m]", "τ lift [N]", "q elbow [rad]",
                      "e elbow [rad]", "τ elbow [N·m]"]]


@pytest.mark.parametrize("home, match", [
    (0.45, r"reference on joint 'lift' spans \[0.45, 0.55\] m, outside the joint limits "
           r"\[0, 0.5\] m"),
    (0.6, r"robot.home on joint 'lift' = 0.6 m is outside the joint limits \[0, 0.5\] m"),
])
def test_prismatic_limits_are_in_m_in_messages(tmp_path, capsys, home, match):
    config = _lift_config(tmp_path)
    config.write_text(config.read_text().replace("home = [0.1, 0.0]", f"home = [{home}, 0.0]"))
    status, out, err = cli(capsys, "config", "validate", config)
    assert status == 2
    one_error(err, match)


# ---------------------------------------------------------------------- bad input
def _deep(tmp_path: Path) -> Path:
    (tmp_path / "deep.toml").write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    return tmp_path / "deep.toml"


def _with_robot(tmp_path: Path, lines: str, name: str = "c.toml") -> Path:
    text = paper_text().replace("known_nonphysical_inertias = [\"link1\", \"link3\"]",
                                "known_nonphysical_inertias = [\"link1\", \"link3\"]\n" + lines)
    (tmp_path / name).write_text(text)
    return tmp_path / name


def _urdf_config(tmp_path: Path, urdf: str) -> Path:
    (tmp_path / "c.toml").write_text(f'[robot]\nurdf = "{urdf}"\n')
    return tmp_path / "c.toml"


def _seed(tmp_path: Path) -> Path:
    text = paper_text()
    (tmp_path / "c.toml").write_text(text.replace("\nseed = ", f"\nseed = {2**70}  # was ", 1))
    return tmp_path / "c.toml"


def _mimic(tmp_path: Path) -> Path:
    text = (Path(__file__).parent / "data" / "planar2.urdf").read_text().replace(
        '<limit lower="-3.14159" upper="3.14159" effort="50" velocity="5"/>',
        '<limit lower="-3.14159" upper="3.14159" effort="50" velocity="5"/>\n'
        '    <mimic joint="joint1" multiplier="1" offset="0"/>')
    (tmp_path / "mimic.urdf").write_text(text)
    return _urdf_config(tmp_path, str(tmp_path / "mimic.urdf"))


BAD_INPUT = [
    ("deeply nested TOML", lambda d: ["config", "validate", _deep(d)],
     r"deep.toml: its arrays or tables are nested too deeply for a config"),
    ("deeply nested bounds", lambda d: ["tune", "--controller", "CTC", "--bounds", _deep(d)],
     r"deep.toml: its arrays or tables are nested too deeply"),
    ("effort limits 1e20", lambda d: ["config", "validate", _with_robot(
        d, "effort_limits = 1e20")], r"joint 'joint1' has effort limit 1e\+20 N·m \(missing, "
                                     r"or a placeholder: expected > 0 and at most 1e\+09\)"),
    ("tune --bounds a folder", lambda d: ["tune", "--controller", "CTC", "--bounds", d],
     r"bounds file '.*' is a folder; expected a file"),
    ("tune --bounds /dev/zero", lambda d: ["tune", "--controller", "CTC", "--bounds",
                                           "/dev/zero"],
     r"bounds file '/dev/zero' is not a regular file \(a device or a pipe\)"),
    ("/dev/zero as the URDF", lambda d: ["config", "validate", _urdf_config(d, "/dev/zero")],
     r"URDF file '/dev/zero' is not a regular file \(a device or a pipe\); expected a file"),
    ("/dev/zero as the config", lambda d: ["run", "/dev/zero", *SHORT],
     r"config file '/dev/zero' is not a regular file"),
    ("a seed of 2**70 in the config", lambda d: ["config", "validate", _seed(d)],
     r"seed = 1180591620717411303424: expected an integer ≥ 0 and ≤ 9223372036854775807"),
    ("a mimic joint", lambda d: ["config", "validate", _mimic(d)],
     r"joint 'joint2' of mimic.urdf mimics 'joint1'; gtctlc drives every kept joint with a "
     r"torque of its own and does not simulate mimic joints: keep the other joints"),
    ("max_mesh_mb = 0", lambda d: ["config", "validate", _with_robot(d, "max_mesh_mb = 0")],
     r"robot.max_mesh_mb = 0.0: expected a finite number > 0 MB"),
]


@pytest.mark.parametrize("make, match", [row[1:] for row in BAD_INPUT],
                         ids=[row[0] for row in BAD_INPUT])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, make, match):
    """The issue saw tracebacks (or a misleading "not found") for each of these."""
    command = make(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    status, out, err = cli(capsys, *command)
    assert status == 2 and out == "", (out, err)
    one_error(err, match)
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


@pytest.mark.parametrize("option", ["--seed"])
@pytest.mark.parametrize("command", [["sweep", "--n", "1"], ["tune", "--controller", "CTC"]])
def test_a_seed_beyond_tomls_integers_is_refused_on_the_command_line(capsys, command, option):
    with pytest.raises(SystemExit) as exit_:
        main([*command, option, str(2**70), "--out", "x"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"'{2**70}' must be ≥ 0 and ≤ {2**63 - 1}" in err


def test_a_locked_mimic_joint_is_fine(tmp_path, capsys):
    config = _mimic(tmp_path)
    config.write_text(config.read_text() + 'joints = ["joint1"]\n')
    status, out, err = cli(capsys, "config", "validate", config)
    assert status == 0 and "1 joints" in out, err


def test_a_sweep_interrupted_before_its_first_block_keeps_its_plants(tmp_path, capsys,
                                                                   monkeypatch):
    """The issue saw: a sweep interrupted before its first block kept nothing."""
    import gtctlc.study.sweep as sweep

    def interrupted(exp):
        raise KeyboardInterrupt  # Ctrl-C during the signal controller's run

    monkeypatch.setattr(sweep, "signal_noise_power", interrupted)
    status, out, err = cli(capsys, "sweep", "--n", "3", "--duration", "0.05", "--workers",
                           "1", "--quiet", "--out", "s")
    assert status == 130
    assert err == ("gtctlc: sweep interrupted; its 0 finished runs were written to 's'\n")
    assert "0/21 runs INTERRUPTED (finished runs kept)" in out  # 3 plants × 7 laws
    meta = json.loads((tmp_path / "s" / "sweep.json").read_text())
    assert meta["interrupted"] is True and meta["finished_runs"] == 0 and meta["plants"] == 3
    assert len((tmp_path / "s" / "plants.csv").read_text().splitlines()) == 4
    from gtctlc.output.runfolder import run_folder_problem

    assert run_folder_problem(tmp_path / "s") is None


def test_reading_the_meshes_shows_a_line_before_and_after(tmp_path, capsys):
    """The issue saw a 50 MB mesh cost 17 s of silent setup: reading meshes says so."""
    stl = ("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\n"
           "vertex 0 0.1 0\nendloop\nendfacet\nendsolid t\n")
    mesh = ('<link name="wrist_centre"><visual><geometry><mesh filename="m.stl"/>'
            '</geometry></visual></link>')
    config = user_arm(tmp_path, {'<link name="wrist_centre"/>': mesh})
    (tmp_path / "arm" / "m.stl").write_text(stl)
    status, out, err = cli(capsys, "run", config, "--duration", "0.05", "--no-figures",
                           "--controllers", "CTC", "--scenarios", "step", "--out", "r")
    assert status == 0
    lines = err.splitlines()
    assert lines[0] == f"[meshes] reading 1 mesh files ({len(stl) / 1e6:.1f} MB) of arm for " \
                       "the animations"
    assert re.fullmatch(r"\[meshes\] read in \d+\.\d\d s", lines[1])
    assert (tmp_path / "r" / "animations" / "step.html").is_file()
    status, out, err = cli(capsys, "run", config, "--duration", "0.05", "--no-figures", "-q",
                           "--controllers", "CTC", "--scenarios", "step", "--out", "q")
    assert status == 0 and err == ""


def test_a_tmpdir_too_long_for_the_forkservers_socket_is_one_line(tmp_path):
    """Found while testing issue 24: with a TMPDIR over ~90 characters, starting worker
    processes failed with a traceback (the forkserver's socket path is at most 108 bytes)."""
    long = tmp_path / ("t" * max(1, 100 - len(str(tmp_path))))
    long.mkdir()
    done = subprocess.run([sys.executable, "-m", "gtctlc.cli", *RUN, "--quiet", "--workers",
                           "2"], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "TMPDIR": str(long)})
    assert done.returncode == 2
    err = "".join(line for line in done.stderr.splitlines(keepends=True)
                  if "CoverageWarning" not in line and "self.warn(" not in line)
    one_error(err, r"cannot start worker processes: AF_UNIX path too long \(the forkserver's "
                   r"socket is made in TMPDIR, '.*'\); set TMPDIR to a short folder, or use "
                   r"--workers 1$")
    assert sorted(p.name for p in tmp_path.iterdir()) == [long.name]
