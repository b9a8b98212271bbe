"""The faults of issue 12, one test each: what a new user, and then a fault, does to gtctlc.

Every test was a probe that once went wrong (its docstring says what the issue observed);
each now checks what must hold. Signals go to real ``gtctlc`` processes, and the process tree
is read from /proc before and after; the rest runs in-process through ``main``.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import time
import tomllib
from pathlib import Path

import pytest
import tomli_w

from gtctlc.output.runfolder import MANIFEST, run_folder_problem
from gtctlc.robot import shipped_urdf

from conftest import cli, descendants, gtctlc_process, on_tmpfs, one_error, pid_alive

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")

SHORT = ["--duration", "0.05", "--quiet", "--no-animations", "--no-figures",
         "--controllers", "CTC"]
#: SIGTERM and Ctrl-C (SIGINT, sent to the process group) take one path through gtctlc:
#: coverage measures it under SIGTERM (conftest: ``no_cover``).
SIGNALS = [pytest.param(signal.SIGTERM, id="SIGTERM"),
           pytest.param(signal.SIGINT, id="SIGINT", marks=pytest.mark.no_cover),
           pytest.param(signal.SIGHUP, id="SIGHUP", marks=pytest.mark.no_cover)]
#: Signals a terminal sends to the whole foreground process group: Ctrl-C, a hang-up.
GROUP_SIGNALS = (signal.SIGINT, signal.SIGHUP)
#: Long enough that a signal lands mid-run (the signal is sent as soon as work starts).
LONG_RUN = ["--duration", "4", "--no-animations", "--no-figures", "--workers", "2",
            "--controllers", "CTC,GTCTLC"]



def _listing(folder: Path) -> list:
    return sorted((p.relative_to(folder), p.is_dir() or p.read_bytes())
                  for p in folder.rglob("*"))


@pytest.fixture(autouse=True)
def _in_tmp_path(tmp_path, monkeypatch):
    """Every probe runs in its own empty folder (relative --out paths land there)."""
    monkeypatch.chdir(tmp_path)


# ---------------------------------------------------------------------- --force
def test_force_onto_source_folder(tmp_path, capsys):
    """The issue saw: --force onto a folder holding src/main.py: src/ deleted, traceback."""
    (tmp_path / "proj" / "src").mkdir(parents=True)
    (tmp_path / "proj" / "src" / "main.py").write_text("print('mine')\n")
    before = _listing(tmp_path)
    status, out, err = cli(capsys, "run", *SHORT, "--out", tmp_path / "proj", "--force")
    assert status == 2 and out == ""
    one_error(err, r"--force will not replace run folder '.*proj': it has no manifest.json")
    assert _listing(tmp_path) == before


def test_force_onto_a_file(tmp_path, capsys):
    """The issue saw: --force onto a plain file: replaced by a run folder."""
    (tmp_path / "notes").write_text("my notes\n")
    for command in (["run", *SHORT], ["sweep", "--n", "1", "--duration", "0.05", "--quiet",
                                      "--workers", "1", "--controllers", "CTC"]):
        status, out, err = cli(capsys, *command, "--out", tmp_path / "notes", "--force")
        assert status == 2 and out == ""
        one_error(err, r"--force will not replace .*'.*notes': it is a file, not a gtctlc run "
                        r"folder")
    assert (tmp_path / "notes").read_text() == "my notes\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes"]


# ---------------------------------------------------------------------- concurrency
def test_two_runs_at_once(tmp_path, capsys):
    """The issue saw: two runs at once to one --out: both ok, the first lost. Both pass the
    start check (the folder is absent), both simulate, one renames first."""
    args = ["run", "--out", "same", "--duration", "1", "--quiet", "--no-animations",
            "--no-figures", "--workers", "1", "--scenarios", "step,model_error"]
    runs = {c: gtctlc_process([*args, "--controllers", c], tmp_path) for c in ("CTC", "SMC")}
    done = {c: (*p.communicate(timeout=300), p.returncode) for c, p in runs.items()}
    (winner,) = [c for c, (_, _, rc) in done.items() if rc == 0]
    (loser,) = [c for c, (_, _, rc) in done.items() if rc == 2]
    same = tmp_path / "same"
    assert f"Results in {same} " in done[winner][0]
    assert json.loads((same / MANIFEST).read_text())["controllers"] == [winner]
    err = done[loser][1]
    one_error(err, r"run folder 'same' was created by another run while this one ran; "
                    r"nothing was overwritten")
    kept = Path(re.search(r"results are in '(.*)'", err)[1])
    assert "Results in" not in done[loser][0]  # the loser names no folder of the winner's
    assert json.loads((kept / MANIFEST).read_text())["controllers"] == [loser]
    assert run_folder_problem(kept) is None and run_folder_problem(same) is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["same", kept.name]


# ---------------------------------------------------------------------- signals
def _signal_when(proc: subprocess.Popen, ready, sig: int, timeout: float = 240):
    """Send ``sig`` once ``ready(stderr_so_far, proc)`` holds; return (stdout, stderr, the
    process tree just before the signal). SIGINT and SIGHUP go to the process group, as
    Ctrl-C and a closed terminal do (the process must lead its own session); other
    signals to the process."""
    import selectors

    seen, deadline = "", time.monotonic() + timeout
    sel = selectors.DefaultSelector()
    sel.register(proc.stderr, selectors.EVENT_READ)
    while not ready(seen, proc):
        assert time.monotonic() < deadline and proc.poll() is None, seen
        if sel.select(0.05):
            seen += proc.stderr.readline()
    tree = descendants(proc.pid)
    if sig in GROUP_SIGNALS:
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    return out, seen + err, tree


def _no_orphans(tree: list[int]) -> None:
    deadline = time.monotonic() + 20
    while [p for p in tree if pid_alive(p)] and time.monotonic() < deadline:
        time.sleep(0.1)
    assert [p for p in tree if pid_alive(p)] == []


def _workers_running(seen: str, proc) -> bool:
    """The pool's workers exist (forked by the forkserver: grandchildren)."""
    tree = descendants(proc.pid)
    return len(tree) - len([p for p in tree if _parent(p) == proc.pid]) >= 2


def _parent(pid: int) -> int | None:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return int(stat[stat.rindex(")") + 2:].split()[1])


@pytest.mark.parametrize("sig", SIGNALS)
def test_interrupted_run(tmp_path, capsys, sig, own_tmpdir):
    """The issue saw, on SIGTERM to gtctlc run: exit -15, staging left, orphaned workers
    (and tested SIGINT, Ctrl-C, too). Issue 24 saw, on SIGHUP (a closed terminal): the
    staging folder, a pymp-* folder in TMPDIR and a leaked-semaphore warning left."""
    proc = gtctlc_process(["run", "--out", "r", "--quiet", *LONG_RUN], tmp_path,
                          start_new_session=True, env=own_tmpdir)
    out, err, tree = _signal_when(proc, _workers_running, sig)
    _cleanly_interrupted(tmp_path, own_tmpdir, proc, err, tree, sig)
    assert proc.returncode == 128 + sig and not (tmp_path / "r").exists()


@pytest.fixture()
def own_tmpdir():
    """The environment with TMPDIR an empty folder of the test's, where multiprocessing
    makes its pymp-* folder (short: the forkserver's socket path must fit in 108 bytes)."""
    import shutil
    import tempfile

    folder = tempfile.mkdtemp(prefix="gt")
    yield {**os.environ, "TMPDIR": folder}
    shutil.rmtree(folder, ignore_errors=True)


def _cleanly_interrupted(tmp_path: Path, env: dict, proc, err: str, tree: list[int],
                         sig: int, processes: int = 3) -> None:
    """Status 128 + sig, one line (no leaked-semaphore warning), nothing left: no run
    folder, no staging folder, no pymp-* folder in TMPDIR, none of the ``processes`` (at
    least) that ran below it (workers, ffmpeg)."""
    name = signal.Signals(sig).name
    assert proc.returncode == 128 + sig
    assert err == f"gtctlc: interrupted by {name}; no partial run folder was left behind\n"
    assert list(tmp_path.iterdir()) == []
    _no_orphans(tree)
    # (not the whole folder: a worker terminated mid-way through tempfile's first probe of
    # TMPDIR can leave that 8-letter probe file, which is Python's, not a gtctlc folder)
    assert list(Path(env["TMPDIR"]).glob("pymp-*")) == []
    assert len(tree) >= processes


def _gtctlc_lines(err: str) -> list[str]:
    """stderr's lines without what coverage (under `make test`) writes from the worker
    processes it measures: its warnings, and the traceback of its own SIGTERM handler
    when a worker is terminated before coverage has started in it (coverage's
    ``assert self._collectors``)."""
    lines, kept, block = err.splitlines(), [], []
    for line in lines:
        if block or line.startswith(("Process ", "Traceback (most recent call last)")):
            block.append(line)
            if not line.startswith((" ", "Traceback", "Process ")):  # the exception line
                if not any("/coverage/" in b for b in block):
                    kept.extend(block)
                block = []
            continue
        if "CoverageWarning" not in line and "self.warn(" not in line:
            kept.append(line)
    return kept + block


@pytest.mark.parametrize("sig", SIGNALS)
def test_interrupted_while_writing(tmp_path, capsys, sig, own_tmpdir):
    """Issue 24 saw: Ctrl-C while the run folder was written took 3-7 s, while the workers
    went on drawing figures (14 s measured on main under load, 0.5-0.7 s now)."""
    proc = gtctlc_process(["run", "--out", "r", "--duration", "3", "--no-animations",
                           "--workers", "2", "--controllers", "CTC,GTCTLC"], tmp_path,
                          start_new_session=True, env=own_tmpdir)
    out, err, tree = _signal_when(proc, lambda seen, p: "metrics, comparison" in seen, sig)
    last = err.splitlines()[-1] + "\n"
    # progress only (and, under `make test`, coverage's warnings from the worker processes;
    # an empty line where the test's read of stderr split a progress line, seen once)
    assert all(line.startswith("[") for line in _gtctlc_lines(err)[:-1] if line), err
    _cleanly_interrupted(tmp_path, own_tmpdir, proc, last, tree, sig)


def _video_config(tmp_path: Path) -> Path:
    """The paper's config with [output] video = true (1280 x 720: a frame takes 0.1-0.3 s)."""
    from gtctlc.config.shipped import shipped_configs

    text = shipped_configs()["paper"].read_text()
    assert "\n[output]\n" in text
    (tmp_path.parent / "video.toml").write_text(text.replace("\n[output]\n",
                                                             "\n[output]\nvideo = true\n"))
    return tmp_path.parent / "video.toml"


@pytest.mark.parametrize("sig", SIGNALS)
def test_interrupted_while_writing_the_videos(tmp_path, capsys, sig, own_tmpdir):
    """`gtctlc run` with [output] video = true, signalled while ffmpeg encodes: as for the
    rest of the folder, one line, nothing left (ffmpeg killed, not waited for: it
    runs in its own process group, so a Ctrl-C or a hang-up does not reach it)."""
    pytest.importorskip("imageio_ffmpeg")
    proc = gtctlc_process(["run", _video_config(tmp_path), "--out", "r", "--duration", "0.5",
                           "--no-figures", "--no-animations", "--scenarios", "step",
                           "--controllers", "CTC,SMC"], tmp_path, start_new_session=True,
                          env=own_tmpdir)
    out, err, tree = _signal_when(proc, lambda seen, p: "] videos/step.mp4" in seen, sig)
    last = err.splitlines()[-1] + "\n"
    assert all(line.startswith("[") for line in _gtctlc_lines(err)[:-1]), err
    _cleanly_interrupted(tmp_path, own_tmpdir, proc, last, tree, sig, processes=2)  # ffmpeg×2


def test_animate_hung_up_leaves_the_run_folder_as_it_was(tmp_path, capsys, own_tmpdir):
    """`gtctlc animate RUN --video` and a closed terminal (SIGHUP to the group): exit 129,
    one line, the folder byte for byte as it was, no staging folder, no ffmpeg left."""
    pytest.importorskip("imageio_ffmpeg")
    assert cli(capsys, "run", "--out", "r", "--duration", "0.5", "--quiet", "--no-figures",
               "--scenarios", "step", "--controllers", "CTC,SMC")[0] == 0
    before = _listing(tmp_path)
    proc = gtctlc_process(["animate", "r", "--video"], tmp_path, start_new_session=True,
                          env=own_tmpdir)
    out, err, tree = _signal_when(proc, lambda seen, p: "] videos/step.mp4" in seen,
                                  signal.SIGHUP)
    assert proc.returncode == 129 and out == ""
    assert err.splitlines()[-1] == ("gtctlc: interrupted by SIGHUP; no partial run folder "
                                    "was left behind")
    assert _listing(tmp_path) == before
    _no_orphans(tree)
    assert len(tree) >= 2  # the MP4's and the GIF's ffmpeg were running


@pytest.mark.parametrize("sig", SIGNALS)
def test_interrupted_sweep(tmp_path, capsys, sig):
    """The issue saw, on SIGTERM to gtctlc sweep: nothing kept, orphaned workers (and
    tested SIGINT, Ctrl-C, too)."""
    # 600 plants in several blocks (at most 256 plants each, a multiple of the workers),
    # so the signal, sent once the first block is reported, lands while later ones run
    args = ["sweep", "--n", "600", "--out", "sw", "--workers", "2", "--duration", "0.2",
            "--controllers", "CTC,GTCTLC", "--no-figures"]
    proc = gtctlc_process(args, tmp_path, start_new_session=True)
    out, err, tree = _signal_when(proc, lambda seen, p: "] sweep" in seen, sig)
    assert proc.returncode == 128 + sig
    last = err.splitlines()[-1]
    finished = int(re.fullmatch(rf"gtctlc: sweep interrupted by {signal.Signals(sig).name}; its "
                                r"(\d+) finished runs were written to 'sw'", last)[1])
    # progress only (and, under `make test`, coverage's warnings from the worker processes;
    # an empty line where the test's read of stderr split a progress line, seen once)
    assert all(line.startswith("[") for line in _gtctlc_lines(err)[:-1] if line), err
    # the finished blocks are kept, and not every block finished
    assert 0 < finished < 1200, finished
    assert "INTERRUPTED (finished runs kept)" in out
    rows = (tmp_path / "sw" / "sweep.csv").read_text().splitlines()
    assert len(rows) == 1 + 3 * finished  # header, then one row per run and joint
    assert run_folder_problem(tmp_path / "sw") is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sw"]
    _no_orphans(tree)


@pytest.mark.parametrize("sig", SIGNALS)
def test_interrupted_tune(tmp_path, capsys, sig):
    """The issue saw, on SIGINT (Ctrl-C) to gtctlc tune: best gains discarded (and tested
    SIGTERM too)."""
    args = ["tune", "--controller", "CTC", "--out", "tu", "--workers", "2", "--duration",
            "0.2", "--popsize", "3", "--maxiter", "200", "--write-config", "tuned.toml"]
    proc = gtctlc_process(args, tmp_path, start_new_session=True)
    out, err, tree = _signal_when(proc, lambda seen, p: "generation 1/200" in seen, sig)
    assert proc.returncode == 128 + sig
    assert re.fullmatch(rf"gtctlc: tune interrupted by {signal.Signals(sig).name} after \d+ "
                        r"evaluations; the best gains so far.* are in '.*tu'",
                        err.splitlines()[-1]), err
    meta = json.loads((tmp_path / "tu" / "tune.json").read_text())
    assert meta["interrupted"] is True and meta["nfev"] >= 6
    history_best = min(meta["history"])
    assert meta["after"]["J"] <= history_best + 1e-12  # the best candidate seen is kept
    if meta["improved"]:
        assert meta["after"]["J"] < meta["before"]["J"]
        assert meta["tuned"] != meta["start"]
    assert "INTERRUPTED" in (tmp_path / "tu" / "tuned.toml").read_text()
    assert "INTERRUPTED" in (tmp_path / "tuned.toml").read_text().splitlines()[0]
    assert run_folder_problem(tmp_path / "tu") is None
    _no_orphans(tree)


def test_sigkill_then_the_next_run(tmp_path, capsys):
    """The issue saw: SIGKILL, then the next run into the same parent."""
    proc = gtctlc_process(["run", "--out", "killed", *LONG_RUN], tmp_path, measured=False)
    _, _, tree = _signal_when(proc, lambda seen, p: any(tmp_path.glob(".killed.partial-*"))
                              and _workers_running(seen, p), signal.SIGKILL)
    _no_orphans(tree)  # the workers end with their parent, though its clean-up never ran
    (stale,) = tmp_path.glob(".killed.partial-*")
    status, out, err = cli(capsys, "run", *SHORT, "--out", tmp_path / "next")
    assert status == 0
    assert err == (f"gtctlc: removed {str(stale)!r}, the staging folder of a run that was "
                   "killed\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["next"]


# ---------------------------------------------------------------------- file systems
def test_out_on_a_read_only_file_system(tmp_path, capsys):
    """The issue saw: --out on a read-only file system: traceback after simulating."""
    done = on_tmpfs(tmp_path, "ro,size=1m", "run", *SHORT, "--out", tmp_path / "mnt" / "run")
    assert done.returncode == 2 and done.stdout == ""  # refused before simulating
    one_error(done.stderr, r"cannot write run folder '.*mnt/run': Read-only file system")


def test_out_under_a_file(tmp_path, capsys):
    """The issue saw: --out under a file: traceback after simulating."""
    (tmp_path / "afile").write_text("x")
    status, out, err = cli(capsys, "run", *SHORT, "--out", tmp_path / "afile" / "run")
    assert status == 2 and out == ""  # refused before simulating
    one_error(err, r"cannot create run folder '.*afile/run': '.*afile' is a file, not a folder")


def test_out_on_a_full_disk(tmp_path, capsys):
    """The issue saw: --out on a full disk: traceback."""
    done = on_tmpfs(tmp_path, "size=64k", "run", "--duration", "1", "--quiet",
                     "--no-animations", "--no-figures", "--controllers", "CTC",
                     "--out", tmp_path / "mnt" / "run")
    assert done.returncode == 2, done.stderr
    one_error(done.stderr, r"cannot write run folder '.*mnt/run': No space left on device"
                            r"( \(.+\))?; nothing was left behind$")
    assert "Traceback" not in done.stderr
    assert list((tmp_path / "mnt").iterdir()) == []  # the namespace's tmpfs is gone: its
    # mount point outside is empty, and nothing was written beside it


# ---------------------------------------------------------------------- sizes and arms
def test_duration_1e9(tmp_path, capsys):
    """The issue saw: --duration 1e9 (and --n, --mc 1e9): a MemoryError; such a config
    validates."""
    status, out, err = cli(capsys, "run", "--duration", "1e9", "--out", tmp_path / "r")
    assert status == 2 and out == ""
    one_error(err, r"1e\+12 samples per run: .* over the bound of 4 GiB "
                    r"\(gtctlc.sim.settings.MEMORY_BOUND\)")
    config = tmp_path / "long.toml"
    config.write_text(shipped_config_text().replace("duration = 10.0 ", "duration = 1e9 "))
    status, out, err = cli(capsys, "config", "validate", config)
    assert status == 2
    one_error(err, r"simulation: duration = 1e\+09 s .* over the bound of 4 GiB")
    assert list(tmp_path.iterdir()) == [config]
    for command, match in ((["sweep", "--n", 10**9], r"sweep: 1000000000 plants × 7 "
                            r"controllers × 3 joints is 2.1e\+10 table rows"),  # six + SMC-sgn
                           (["tune", "--controller", "CTC", "--mc", 10**9],
                            r"1000000000 plants would need about 954 GiB")):
        status, out, err = cli(capsys, *command, "--workers", "1", "--out", tmp_path / "x")
        assert status == 2
        one_error(err, match + r".* over the bound of 4 GiB")
    assert list(tmp_path.iterdir()) == [config]


def shipped_config_text() -> str:
    from gtctlc.config import shipped_config

    return shipped_config("paper").read_text()


def _user_puma(tmp_path, edits: dict[str, str] | None = None, ack: bool = True) -> Path:
    """paper.toml on a copy of the PUMA URDF (the user's arm), edited."""
    text = shipped_urdf("puma560_3dof.urdf").read_text()
    for old, new in (edits or {}).items():
        assert old in text
        text = text.replace(old, new)
    (tmp_path / "arm").mkdir(exist_ok=True)
    (tmp_path / "arm" / "arm.urdf").write_text(text)
    config = shipped_config_text().replace('urdf = "puma560_3dof.urdf"',
                                           'urdf = "arm/arm.urdf"')
    if not ack:
        config = config.replace('known_nonphysical_inertias = ["link1", "link3"]', "")
    (tmp_path / "arm.toml").write_text(config)
    return tmp_path / "arm.toml"


def test_nan_mass(tmp_path, capsys):
    """The issue saw: mass="nan" in a URDF: parser noise, 0 kg, "ok"."""
    config = _user_puma(tmp_path, {'<mass value="17.4"/>': '<mass value="nan"/>'})
    for command in (["config", "validate", config], ["run", config, *SHORT, "--out",
                                                     tmp_path / "r"]):
        status, out, err = cli(capsys, *command)
        assert status == 2 and out == ""
        one_error(err, r"link 'link2' of arm.urdf: mass = nan kg; expected a finite number")
    assert not (tmp_path / "r").exists()


def test_zero_mass_ctc_only(tmp_path, capsys):
    """The issue saw: zero-mass links, CTC only: validates, every joint diverges."""
    config = _user_puma(tmp_path, {'<mass value="17.4"/>': '<mass value="0"/>',
                                   '<mass value="4.8"/>': '<mass value="0"/>'}, ack=False)
    urdf = tmp_path / "arm" / "arm.urdf"
    urdf.write_text(re.sub(r'<inertia [^>]*/>', '<inertia ixx="0" ixy="0" ixz="0" iyy="0" '
                                               'iyz="0" izz="0"/>', urdf.read_text()))
    text = config.read_text().replace("armature = [0.784, 2.325, 0.577]", "")
    config.write_text(text.replace('order = ["CTC", "SMC", "FSMC", "CTLC", "GTFSMC", "GTCTLC"]',
                                   'order = ["CTC"]'))
    for command in (["config", "validate", config],
                    ["run", config, *SHORT, "--out", tmp_path / "r"]):
        status, out, err = cli(capsys, *command)
        assert status == 2 and out == ""
        one_error(err, r"arm: M\(q\) at the home pose .* is singular: joint\(s\) joint1, "
                        r"joint2, joint3 move no mass, inertia or armature")


def test_mesh_file_etc_shadow(tmp_path, capsys):
    """The issue saw: mesh file:///etc/shadow: C++ source path, the file opened."""
    from test_urdf_checks import OpenWatch

    secret = tmp_path / "secret.stl"  # stands for /etc/shadow: nobody else opens it
    secret.write_text("solid s\nendsolid s\n")
    for target in ("/etc/shadow", str(secret)):
        mesh = (f'<link name="wrist_centre"><visual><geometry><mesh filename="file://{target}"/>'
                '</geometry></visual></link>')
        config = _user_puma(tmp_path, {'<link name="wrist_centre"/>': mesh})
        watch = OpenWatch(secret)
        try:
            status, out, err = cli(capsys, "config", "validate", config)
            assert not watch.opened()
        finally:
            watch.close()
        assert status == 2 and ".cpp" not in err and "From file" not in err
        one_error(err, rf"mesh 'file://{target}' of link 'wrist_centre' in arm.urdf leads to "
                        rf"'{target}', outside the URDF's folder")


def test_a_missing_mesh(tmp_path, capsys):
    """The meshes are read on first use (only animations draw them): a missing one fails
    `config validate` and a run with animations, before any simulation; a run without
    animations never needs it."""
    mesh = ('<link name="wrist_centre"><visual><geometry><mesh filename="gone.stl"/>'
            '</geometry></visual></link>')
    config = _user_puma(tmp_path, {'<link name="wrist_centre"/>': mesh})
    for command in (["config", "validate", config], ["run", config, "--duration", "0.05",
                                                     "--quiet", "--out", tmp_path / "r"]):
        status, out, err = cli(capsys, *command)
        assert status == 2 and out == "", command
        one_error(err, r"Pinocchio cannot build a model from '.*arm.urdf': Mesh gone.stl "
                        r"could not be found\.$")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm", "arm.toml"]
    status, out, err = cli(capsys, "run", config, *SHORT, "--out", tmp_path / "r")
    assert status == 0 and err == "", err


def test_every_command_on_the_shipped_puma(tmp_path, capsys):
    """The issue saw: every command on the shipped PUMA: two warnings first."""
    for command in (["config", "validate", "paper"], ["config", "show", "paper"],
                    ["run", *SHORT, "--out", tmp_path / "r"]):
        status, out, err = cli(capsys, *command)
        assert status == 0 and err == "", (command, err)
    data = tomllib.loads(shipped_config_text())
    data["controllers"]["CTC"]["kp"] = -100.0
    config = tmp_path / "bad.toml"
    config.write_text(tomli_w.dumps(data))
    status, out, err = cli(capsys, "config", "validate", config)
    assert status == 2
    one_error(err, r"CTC kp \[1/s²\] = \[-100.0, -100.0, -100.0\] must be finite and > 0")
    # A user's arm still warns, each warning once, on one line (a real process: pytest
    # would record the warnings instead of printing them).
    user = _user_puma(tmp_path, ack=False)
    proc = gtctlc_process(["tune", user, "--controller", "CTC", "--workers", "1", "--duration",
                           "0.05", "--popsize", "2", "--maxiter", "1", "--quiet", "--out",
                           tmp_path / "t"], tmp_path)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert err.splitlines() == [
        "gtctlc: warning: link 'link1' of arm.urdf: principal inertia moments (0, 0, 0.35) "
        "kg·m² break the triangle inequality (0 + 0 < 0.35): not a physical rigid body; kept "
        "as given (list it in robot.known_nonphysical_inertias to acknowledge it)",
        "gtctlc: warning: link 'link3' of arm.urdf: principal inertia moments (0.0125, 0.066, "
        "0.086) kg·m² break the triangle inequality (0.0125 + 0.066 < 0.086): not a physical "
        "rigid body; kept as given (list it in robot.known_nonphysical_inertias to acknowledge "
        "it)"]
