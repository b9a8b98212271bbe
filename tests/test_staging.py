"""Staging folders: whose they are, and removed only when provably abandoned."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gtctlc.output.staging import MARKER, mark, process_start, remove_stale, stage_name

pytestmark = pytest.mark.skipif(not os.path.exists("/proc/self/stat"), reason="needs /proc")


def test_process_start_is_the_kernels_start_time():
    psutil = pytest.importorskip("psutil")
    ticks = int(process_start(os.getpid()))
    boot = psutil.boot_time()
    assert abs(boot + ticks / os.sysconf("SC_CLK_TCK") - psutil.Process().create_time()) < 0.05
    assert process_start(2**22 + 12345) is None  # above any pid_max: no such process


def _staging(parent, dest: str, pid: int, start: str, host: str | None = None, n: int = 0):
    folder = parent / f".{dest}.partial-{pid}-{start}-{n}"
    folder.mkdir()
    (folder / "metrics.json").write_text("[]")
    (folder / MARKER).write_text(json.dumps({
        "gtctlc_staging": 1, "dest": dest, "pid": pid, "start": start,
        "host": host or socket.gethostname()}))
    return folder


def _dead_process() -> tuple[int, str]:
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    start = process_start(child.pid)
    child.kill()
    child.wait()
    return child.pid, start


def _until_zombie(pid: int, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        stat = Path(f"/proc/{pid}/stat").read_text()
        if stat[stat.rindex(")") + 2] == "Z":
            return
        time.sleep(0.01)
    raise AssertionError(f"process {pid} did not become a zombie")


def test_only_provably_abandoned_staging_is_removed(tmp_path):
    dead_pid, dead_start = _dead_process()
    zombie = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    zombie_start = process_start(zombie.pid)
    alive = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        os.kill(zombie.pid, signal.SIGKILL)  # not reaped yet: a zombie
        _until_zombie(zombie.pid)
        removed = {
            _staging(tmp_path, "run", dead_pid, dead_start),
            _staging(tmp_path, "run", zombie.pid, zombie_start, n=1),
            _staging(tmp_path, "run", alive.pid, str(int(process_start(alive.pid)) + 1), n=2),
        }  # the last: a pid reused by a process started at another time
        kept = {
            _staging(tmp_path, "run", alive.pid, process_start(alive.pid), n=3),
            _staging(tmp_path, "run", os.getpid(), process_start(os.getpid()), n=4),
            _staging(tmp_path, "run", dead_pid, dead_start, host="elsewhere", n=5),
            _staging(tmp_path, "other", dead_pid, dead_start, n=6),
        }
        mismatch = tmp_path / f".run.partial-{dead_pid}-{dead_start}-7"  # marker disagrees
        mismatch.mkdir()
        (mismatch / MARKER).write_text(json.dumps({"gtctlc_staging": 1, "dest": "run",
                                                   "pid": 1, "start": dead_start}))
        no_marker = tmp_path / f".run.partial-{dead_pid}-{dead_start}-8"
        no_marker.mkdir()
        (tmp_path / f".run.partial-{dead_pid}-{dead_start}-9").write_text("a file")
        (tmp_path / f".run.partial-{dead_pid}-{dead_start}-10").symlink_to(no_marker)
        renamed = tmp_path / f".run.partial-{dead_pid}-{dead_start}-6"
        (tmp_path / f".other.partial-{dead_pid}-{dead_start}-6").rename(renamed)
        kept = (kept - {tmp_path / f".other.partial-{dead_pid}-{dead_start}-6"}) | {renamed}
        assert set(remove_stale(tmp_path)) == removed
        survivors = set(tmp_path.iterdir())
        assert kept | {mismatch, no_marker} <= survivors and not removed & survivors
        assert len(survivors) == len(kept) + 4
    finally:
        for p in (zombie, alive):
            p.kill()
            p.wait()


def test_names_and_markers_agree(tmp_path):
    dest = tmp_path / "run"
    a, b = stage_name(dest), stage_name(dest)
    assert a != b and a.parent == tmp_path
    assert a.name.startswith(f".run.partial-{os.getpid()}-{process_start(os.getpid())}-")
    a.mkdir()
    mark(a, dest)
    marker = json.loads((a / MARKER).read_text())
    assert marker["pid"] == os.getpid() and marker["dest"] == "run"
    assert remove_stale(tmp_path) == []  # this process is alive
    assert stage_name(dest, "replaced").name.startswith(".run.replaced-")


@pytest.mark.parametrize("name", ["r" * 235, "é" * 120, "run\nname", "x" * 160])
def test_staging_names_fit_in_a_file_name_and_still_prove_their_folder(tmp_path, name):
    """Issue 24 saw a 235-character --out fail on the staging name (over 255 bytes)."""
    from gtctlc.output.staging import SHORT_NAME, short_name

    dest = tmp_path / name
    staging = stage_name(dest)
    assert len(os.fsencode(staging.name)) <= 255
    assert len(os.fsencode(short_name(name))) <= SHORT_NAME
    assert short_name(name) == name or short_name(name) != short_name(name + "2")
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    start = process_start(os.getpid())
    stale = tmp_path / f".{short_name(name)}.partial-{child.pid}-{start}-0"
    stale.mkdir()
    mark_dest = {"gtctlc_staging": 1, "dest": name, "pid": child.pid, "start": start,
                 "host": socket.gethostname()}
    (stale / MARKER).write_text(json.dumps(mark_dest))
    assert remove_stale(tmp_path) == [stale]  # its marker names the whole destination
