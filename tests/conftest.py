"""Shared fixtures: the arms the tests run on, built once per session."""

from __future__ import annotations

import os
import subprocess
import sys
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


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    """Headless Chromium with the network off (tests/browser.py), one per test module."""
    from browser import open_browser

    chromium = open_browser(tmp_path_factory.mktemp("profile"))
    yield chromium
    chromium.close()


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


@pytest.fixture(scope="session")
def dask_client():
    """A loopback Dask cluster of two single-threaded worker processes, started once (the
    modules that use it run on one worker: pytest_collection_modifyitems)."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def ur5_models():
    """(model, visual model) of example-robot-data's full UR5 (6 revolute joints, Collada
    meshes), loaded straight from its URDF."""
    import importlib.metadata

    import pinocchio as pin

    for f in importlib.metadata.files("example-robot-data") or []:
        if str(f).endswith("robots/ur_description/urdf/ur5_robot.urdf"):
            urdf = Path(f.locate())
            # package://example-robot-data/... resolves from the folder holding it: share/
            return pin.buildModelsFromUrdf(str(urdf), package_dirs=[str(urdf.parents[4])],
                                           geometry_types=pin.GeometryType.VISUAL)
    pytest.skip("example-robot-data ships no ur5_robot.urdf")


def step_lags(model, n_arms: int, duration: float = 1.0, dt: float = 1e-3):
    """(t [s], q_d, [q per arm]) [rad]: first-order lags of different speeds (time
    constants 0.05, 0.10, … s) from a spread-out home pose to a 0.5 rad step."""
    t = np.arange(0.0, duration + 1e-12, dt)
    home = np.linspace(-0.6, 0.6, model.nq)
    target = home + 0.5
    q_d = np.tile(target, (t.size, 1))
    qs = [home + (target - home) * (1 - np.exp(-t / (0.05 + 0.05 * i)))[:, None]
          for i in range(n_arms)]
    return t, q_d, qs


def _shares_a_fixture(item) -> bool:
    """Whether a test uses a fixture built once per module (a worker pool, a browser, a
    module's suite): its module's tests that do then run on one worker."""
    defs = getattr(item, "_fixtureinfo", None)
    return defs is not None and any(
        d.scope in ("module", "package") for name in item.fixturenames
        for d in defs.name2fixturedefs.get(name, ()))


def pytest_addoption(parser) -> None:
    parser.addoption("--measure-all", action="store_true",
                     help="measure coverage in every test, those marked no_cover too")


def pytest_collection_modifyitems(config, items) -> None:
    """Under ``pytest -n 2 --dist loadgroup`` (``make test``): the tests that share the
    session-scoped paper suite run on one worker, and so do a module's tests that share a
    module-scoped fixture (a suite, a worker pool, a browser), so that it is built once,
    and the modules that use the session's Dask cluster; every other test goes to
    whichever worker is free."""
    with_dask = {item.module.__name__ for item in items
                 if "dask_client" in getattr(item, "fixturenames", ())}
    for item in items:
        shares_suite = "paper_suite" in getattr(item, "fixturenames", ())
        if shares_suite:  # `make mutate` leaves these out (-m "not paper_suite"): slow
            item.add_marker(pytest.mark.paper_suite)
            item.add_marker(pytest.mark.xdist_group("paper_suite"))
        elif _shares_a_fixture(item) or "dask_client" in item.fixturenames:
            dask = item.module.__name__ in with_dask
            item.add_marker(pytest.mark.xdist_group("dask" if dask else item.module.__name__))
        if config.getoption("measure_all"):  # no test left unmeasured
            for node in item.listchain():
                node.own_markers[:] = [m for m in node.own_markers if m.name != "no_cover"]


#: Coverage (pyproject: ``patch = ["subprocess"]``) measures every Python process a test
#: starts that finds this variable in its environment.
MEASURED = "COVERAGE_PROCESS_CONFIG"


def unmeasured_env(env=None) -> dict[str, str]:
    """``env`` (default: this process's) without coverage's variable: a Python process
    started with it is not measured."""
    return {k: v for k, v in (os.environ if env is None else env).items() if k != MEASURED}


@pytest.fixture(autouse=True)
def _no_cover_covers_subprocesses(request, monkeypatch):
    """pytest-cov's ``no_cover`` mark stops measuring the test's own process; here it also
    leaves unmeasured the processes the test starts (a CLI run, a notebook's kernel).

    ``make test`` marks so the slow tests whose lines and branches other tests already
    measure (a second signal on the same path, a notebook calling what the tests call
    directly): measuring them costs about twice their time and adds nothing to the
    report. That it adds nothing was checked by a run that measured every test
    (``make test ARGS=--measure-all``, which ignores the mark): the same lines and
    branches, to the last one (README, on ``make test``).
    """
    if request.node.get_closest_marker("no_cover"):
        monkeypatch.delenv(MEASURED, raising=False)


@pytest.fixture(autouse=True)
def _signal_handlers_restored():
    """Each test leaves this process's SIGINT, SIGHUP and SIGTERM handlers as it found
    them: code under test that ignores a signal in-process (a worker initializer run
    serially) must not make a later test's subprocess start with it ignored."""
    import signal

    kept = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGHUP, signal.SIGTERM)}
    yield
    for s, handler in kept.items():
        if signal.getsignal(s) != handler and handler is not None:
            signal.signal(s, handler)


def pid_alive(pid: int) -> bool:
    """Whether a process exists and is not a zombie."""
    done = subprocess.run(["ps", "-o", "stat=", "-p", str(pid)], capture_output=True, text=True)
    stat = done.stdout.strip()
    return bool(stat) and not stat.startswith("Z")


def descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (children, grandchildren …), read from /proc."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            parent = int(stat[stat.rindex(")") + 2:].split()[1])
            children.setdefault(parent, []).append(int(entry))
    found, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


def gtctlc_process(args, cwd, measured: bool = True, **kwargs) -> subprocess.Popen:
    """``python -m gtctlc.cli ARGS`` in cwd, stdout and stderr piped (text); unless
    ``measured``, left out of coverage (a process killed by SIGKILL never writes what
    was measured)."""
    import sys

    if not measured:
        kwargs["env"] = unmeasured_env(kwargs.get("env"))
    return subprocess.Popen([sys.executable, "-m", "gtctlc.cli", *map(str, args)], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            **kwargs)


def cli(capsys, *args) -> tuple[int, str, str]:
    """``gtctlc ARGS`` in this process: (exit status, stdout, stderr)."""
    from gtctlc.cli import main

    status = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return status, out, err


def one_error(err: str, match: str) -> None:
    """``err`` is one ``gtctlc: error: …`` line that matches ``match``."""
    import re

    assert err.count("\n") == 1 and err.startswith("gtctlc: error: "), err
    assert re.search(match, err), err


def namespace_available() -> bool:
    """Whether user and mount namespaces can be made here (unshare)."""
    try:
        return subprocess.run(["unshare", "--user", "--map-root-user", "--mount", "true"],
                              capture_output=True, timeout=30).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def on_tmpfs(tmp_path, options: str, *args) -> subprocess.CompletedProcess:
    """gtctlc ARGS with a fresh tmpfs (mount options) at tmp_path/mnt, in a user and mount
    namespace of its own (no root needed, nothing mounted outside it)."""
    if not namespace_available():
        pytest.skip("user namespaces (unshare --user --mount) are not available here")
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    script = f'mount -t tmpfs -o {options} tmpfs "$1" && shift && exec "$@"'
    return subprocess.run(["unshare", "--user", "--map-root-user", "--mount", "sh", "-c", script,
                           "sh", str(mnt), sys.executable, "-m", "gtctlc.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)


#: A user's module of toy laws (tests/test_user.py, the registry's recipe test): a PD plus
#: the model's gravity with its declarations and two rules, and classes that fail.
TOY_LAWS = '''
import numpy as np
from gtctlc.controllers.base import Controller, gain_vector
from gtctlc.controllers.registry import Gain
from gtctlc.gains.derive import AutoGains


def pd_rule(given, ctx):
    kp = np.asarray(given.get("kp", 50.0)) * np.ones(ctx.facts.n)
    return {"kp": kp, "kd": 2 * np.sqrt(kp * ctx.facts.inertia_diag)}


class PDG(Controller):
    """tau = g(q) + kp e + kd de on the nominal model."""
    uses_model = True
    declared_gains = (Gain("kp", "N·m/rad", 50.0), Gain("kd", "N·m·s/rad", 10.0))
    gain_rule = staticmethod(pd_rule)

    def __init__(self, model, kp=50.0, kd=10.0, *, name="PDG"):
        super().__init__(model.nv, name)
        self.model = model
        self.kp = gain_vector(kp, self.n, "kp [N·m/rad]")
        self.kd = gain_vector(kd, self.n, "kd [N·m·s/rad]")

    def torque(self, t, q, v, ref):
        g = np.array([self.model.gravity(row) for row in np.atleast_2d(q)])
        return g + self.kp * (ref.q - q) + self.kd * (ref.v - v)

    def gains(self):
        return {"kp": self.kp.tolist(), "kd": self.kd.tolist()}

    def rebuild(self, gains):
        return type(self)(self.model, name=self.name, **gains)


def pdg_gains(given, ctx):
    """The recipe's row rule: kd = 2*sqrt(kp*M_jj), critically damped per joint."""
    out = AutoGains()
    kp = np.asarray(given.get("kp", 100.0)) * np.ones(ctx.facts.n)
    if "kp" not in given:
        out.put("kp", kp, "kp = 100 N·m/rad")
    out.put("kd", 2 * np.sqrt(kp * ctx.facts.inertia_diag), "kd = 2·√(kp·M_jj)")
    return out


class Broken(PDG):
    def torque(self, t, q, v, ref):
        return 1 / 0


class Undeclared(Controller):
    def torque(self, t, q, v, ref):
        return q * 0


class Fussy(PDG):
    def __init__(self, model, kp=50.0, kd=10.0, *, name="Fussy"):
        raise ValueError("kp must be below 40")
'''


@pytest.fixture
def toy_laws(tmp_path, monkeypatch):
    """The module ``toy_laws`` (TOY_LAWS) on sys.path; forgotten after the test, with the
    user families read from it."""
    from gtctlc.controllers import user

    (tmp_path / "toy_laws.py").write_text(TOY_LAWS)
    monkeypatch.syspath_prepend(str(tmp_path))
    user.clear()
    yield tmp_path
    sys.modules.pop("toy_laws", None)
    user.clear()
