"""A non-editable install: the URDF, the shipped configs and the animation player travel
inside the wheel."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import unmeasured_env

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w",
                    str(out), str(ROOT)], check=True, capture_output=True, env=unmeasured_env())
    (path,) = out.glob("gtctlc-*.whl")
    return path


def test_wheel_holds_the_arm_and_the_configs(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "gtctlc/urdf/puma560_3dof.urdf" in names
    for cfg in ("paper", "ur5", "panda", "double_pendulum"):
        assert f"gtctlc/config/shipped/{cfg}.toml" in names
    for preset in ("puma-1khz", "cobot-500hz"):  # the realism presets are data too
        assert f"gtctlc/config/presets/{preset}.toml" in names
    assert {"gtctlc/viz/static/player.js", "gtctlc/viz/static/player.css"} <= names
    assert not any(n.startswith(("tests/", "notebooks/", "benchmarks/")) for n in names)
    for init in sorted((ROOT / "gtctlc").rglob("__init__.py")):  # every subpackage travels
        assert init.relative_to(ROOT).as_posix() in names, init


def test_installed_copy_finds_its_data(wheel, tmp_path):
    """Installed outside the source tree, the package loads the PUMA and validates a config."""
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--quiet",
                    "--target", str(target), str(wheel)], check=True, capture_output=True,
                   env=unmeasured_env())
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import gtctlc, gtctlc.robot; "
            "assert gtctlc.__file__.startswith(sys.argv[1]), gtctlc.__file__; "
            "from gtctlc.viz.assets import player_js; assert 'GTCTLC_PLAYER' in player_js(); "
            "from gtctlc.cli import main; sys.exit(main(['config', 'validate', 'paper']))")
    # (an installed copy lies outside the measured source: coverage could not use it)
    env = {k: v for k, v in unmeasured_env().items() if k != "PYTHONPATH"}
    run = subprocess.run([sys.executable, "-c", code, str(target)], cwd=tmp_path, env=env,
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "paper: ok (puma560_3dof, 3 joints, 7 controllers)" in run.stdout  # six + SMC-sgn


_FAKE_PIP = """#!/bin/sh
# stands for the venv's python: pip and setuptools are noisy, and fail on demand
echo "WARNING: Location 'file:///somewhere' is ignored: it is neither a file nor a directory."
echo "  BuildBackendWarning: Package 'x' is absent from the packages configuration." >&2
[ -e "$(dirname "$0")/../fail" ] && { echo "ERROR: no matching distribution" >&2; exit 1; }
exit 0
"""


def _fake_venv(folder: Path) -> None:
    """A copy of the Makefile beside a venv whose python is noisy and whose gtctlc prints
    one line: what `make run` shows, without installing anything."""
    import shutil

    shutil.copy(ROOT / "Makefile", folder / "Makefile")
    (folder / "pyproject.toml").write_text("[project]\nname = 'x'\n")
    bin_ = folder / ".venv" / "bin"
    bin_.mkdir(parents=True)
    (bin_ / "python").write_text(_FAKE_PIP)
    (bin_ / "gtctlc").write_text('#!/bin/sh\necho "gtctlc $*"\n')
    for exe in bin_.iterdir():
        exe.chmod(0o755)


def test_make_run_prints_gtctlcs_output_alone(tmp_path):
    """Issue 30 saw: the first `make run` printed 40+ lines of setuptools and pip warnings."""
    _fake_venv(tmp_path)
    # as from a shell, not from inside `make test` (whose make would print its directory)
    env = {k: v for k, v in os.environ.items() if k not in ("MAKELEVEL", "MAKEFLAGS", "MFLAGS")}
    done = subprocess.run(["make", "run", "ARGS=--duration 1"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert (done.stdout, done.stderr) == ("gtctlc run --duration 1\n", "")
    assert "BuildBackendWarning" in (tmp_path / ".venv" / "pip.log").read_text()  # kept
    # a failing install shows what pip said, and make fails
    (tmp_path / ".venv" / "fail").touch()
    os.utime(tmp_path / ".venv" / ".installed", (0, 0))  # older than pyproject: reinstall
    done = subprocess.run(["make", "run"], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode != 0
    assert "ERROR: no matching distribution" in done.stdout + done.stderr
    assert "make: pip failed (log: .venv/pip.log)" in done.stdout
    assert "gtctlc run" not in done.stdout
