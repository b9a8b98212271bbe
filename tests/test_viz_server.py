"""The Meshcat server's hygiene: loopback only, always stopped and reaped, never orphaned;
and importing gtctlc.viz imports none of meshcat, zmq, pinocchio, IPython."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gtctlc import viz

from conftest import meshcat_servers, pid_alive

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def puma():
    """The shipped PUMA's model and visual model, and a short trace."""
    import warnings

    from gtctlc import PhysicalInertiaWarning, Robot

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PhysicalInertiaWarning)
        robot = Robot.puma560()
    t = np.arange(0.0, 0.1 + 1e-12, 1e-3)
    q = np.array([0.3, 0.6, -1.3]) + 0.3 * np.sin(t)[:, None]
    return robot.model, robot.visual_model, t, q


def _listening_addresses(pid: int) -> list[str]:
    """Local ``ip:port`` of every TCP socket the process listens on (from /proc)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    found = []
    for table, width in (("tcp", 8), ("tcp6", 32)):
        for line in Path(f"/proc/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            local, state, inode = fields[1], fields[3], fields[9]
            if state != "0A" or inode not in inodes:  # 0A = LISTEN
                continue
            hex_ip, hex_port = local.split(":")
            raw = bytes.fromhex(hex_ip)
            if width == 8:
                ip = ".".join(str(b) for b in raw[::-1])
            else:  # four little-endian 32-bit words
                words = [raw[i:i + 4][::-1] for i in range(0, 16, 4)]
                ip = ":".join(b"".join(words).hex()[i:i + 4] for i in range(0, 32, 4))
            found.append(f"{ip}:{int(hex_port, 16)}")
    return found


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_server_listens_on_loopback_only():
    with viz.MeshcatExporter() as exporter:
        pid = exporter.server_process.pid
        addresses = _listening_addresses(pid)
        assert exporter.zmq_url.startswith("tcp://127.0.0.1:")
        assert exporter.web_url.startswith("http://127.0.0.1:")
    assert len(addresses) == 2, addresses  # the ZMQ socket and the tornado file server
    assert all(a.startswith("127.0.0.1:") for a in addresses), addresses
    assert not pid_alive(pid)


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_server_stops_on_error(error, puma, tmp_path):
    model, visual, t, q = puma
    with pytest.raises(error):
        with viz.MeshcatExporter() as exporter:
            proc = exporter.server_process
            exporter.export(model, visual, t, q, tmp_path / "a.html")
            raise error("interrupted mid-suite")
    assert proc.poll() is not None  # reaped: no zombie, no orphan
    assert not pid_alive(proc.pid)
    assert meshcat_servers() == []


def test_server_dies_with_its_parent(tmp_path):
    """A python process killed by SIGKILL cannot clean up: PR_SET_PDEATHSIG does it."""
    if not sys.platform.startswith("linux"):
        pytest.skip("PR_SET_PDEATHSIG is Linux-only")
    code = ("import sys, time, gtctlc.viz as v; ex = v.MeshcatExporter().start(); "
            "print(ex.server_process.pid, flush=True); time.sleep(60)")
    parent = subprocess.Popen([sys.executable, "-c", code], cwd=REPO, stdout=subprocess.PIPE,
                              text=True)
    try:
        server_pid = int(parent.stdout.readline())
        assert pid_alive(server_pid)
    finally:
        parent.kill()
        parent.wait(timeout=10)
        parent.stdout.close()
    deadline = time.monotonic() + 10
    while pid_alive(server_pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not pid_alive(server_pid)


def test_import_is_lazy():
    code = ("import sys, gtctlc.viz; "
            "bad = [m for m in ('meshcat', 'pinocchio', 'zmq', 'IPython') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr
