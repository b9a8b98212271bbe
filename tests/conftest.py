"""Shared fixtures: the arms the tests run on, built once per session."""

from __future__ import annotations

import os
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest

from gtctlc.errors import PhysicalInertiaWarning
from gtctlc.robot import Robot

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
PUMA_HOME = np.array([-0.5, -0.5, -1.0])  # [rad], the paper config's home pose


def _quiet(fn, *args, **kwargs):
    """Build a robot without the (expected) PUMA inertia warnings."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PhysicalInertiaWarning)
        return fn(*args, **kwargs)


@pytest.fixture(scope="session")
def puma() -> Robot:
    """The paper's arm with motor inertia (armature) on."""
    return _quiet(Robot.puma560)


@pytest.fixture(scope="session")
def puma_bare() -> Robot:
    """The PUMA without motor inertia (rigid links only)."""
    return _quiet(Robot.puma560, armature=False)


@pytest.fixture(scope="session")
def planar2() -> Robot:
    """The 2-link planar arm of tests/data/planar2.urdf."""
    return Robot.from_urdf(DATA / "planar2.urdf")


@pytest.fixture(scope="session")
def paper_suite():
    """The shipped paper config as it ships: three scenarios, six controllers, its own
    10 s horizon, serially (shared by the tests of metrics, health and the comparison)."""
    from gtctlc.study.suite import run_suite

    return _quiet(run_suite, "paper", workers=1)


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(20111)


def random_states(robot: Robot, rng: np.random.Generator, count: int = 10):
    """Seeded random (q, v, a) inside the joint limits."""
    lo, hi = robot.lower_limits, robot.upper_limits
    for _ in range(count):
        q = rng.uniform(lo, hi)
        v = rng.uniform(-2.0, 2.0, robot.nv)
        a = rng.uniform(-5.0, 5.0, robot.nv)
        yield q, v, a


@pytest.fixture(scope="module")
def processes():
    """Two warm worker processes, shared by a test module."""
    from gtctlc.study.executors import ProcessExecutor
    from gtctlc.study.experiment import WORKER_MODULES

    ex = ProcessExecutor(2, preload=WORKER_MODULES)
    yield ex
    ex.close()


@pytest.fixture(scope="module")
def dask_client():
    """A loopback Dask cluster of two single-threaded worker processes."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def meshcat_servers() -> list[int]:
    """PIDs of live (non-zombie) meshcat server processes started by this test process."""
    done = subprocess.run(["ps", "-eo", "pid=,ppid=,stat=,args="], capture_output=True,
                          text=True, check=True)
    pids = []
    for line in done.stdout.splitlines():
        pid, ppid, stat, args = line.split(None, 3)
        if int(ppid) == os.getpid() and "meshcat" in args and not stat.startswith("Z"):
            pids.append(int(pid))
    return pids


def pid_alive(pid: int) -> bool:
    """Whether a process exists and is not a zombie."""
    done = subprocess.run(["ps", "-o", "stat=", "-p", str(pid)], capture_output=True, text=True)
    stat = done.stdout.strip()
    return bool(stat) and not stat.startswith("Z")
