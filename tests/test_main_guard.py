"""run_suite in a plain script: outside the main guard it runs serially with one warning;
under the guard it uses its worker processes. Real scripts, run in a subprocess."""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap

import pytest

from gtctlc.study.main_guard import _guarded

SUITE = """\
import warnings
from gtctlc import PhysicalInertiaWarning, load_config, run_suite
warnings.simplefilter("ignore", PhysicalInertiaWarning)  # the PUMA's, known (test_robot)
cfg = load_config("paper").with_duration(0.1)
{call}
"""
CALL = ('result = run_suite(cfg, controllers=["CTC", "SMC"], scenarios=["step"], workers=2)\n'
        'print("workers", result.workers, len(result.traces))')


def _run(tmp_path, body: str) -> subprocess.CompletedProcess:
    script = tmp_path / "script.py"
    script.write_text(body)
    return subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)


def test_an_unguarded_script_runs_serially_with_one_warning(tmp_path):
    done = _run(tmp_path, SUITE.format(call=CALL))
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["workers", "1", "2"]
    assert done.stderr.count("GtctlcWarning") == 1, done.stderr
    assert 'if __name__ == "__main__":' in done.stderr and "running serially" in done.stderr
    assert "Traceback" not in done.stderr and "BrokenProcessPool" not in done.stderr
    assert len(done.stderr.splitlines()) <= 2, done.stderr  # the warning and its line


def test_a_guarded_script_uses_its_workers(tmp_path):
    body = SUITE.format(call='if __name__ == "__main__":\n' + textwrap.indent(CALL, "    "))
    done = _run(tmp_path, body)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["workers", "2", "2"]
    assert "GtctlcWarning" not in done.stderr, done.stderr


def test_a_package_main_run_with_dash_m_uses_its_workers(tmp_path):
    """`python -m pkg` runs pkg/__main__.py, which multiprocessing never re-imports in a
    worker: the unguarded call is safe there (as in `python -m gtctlc.cli run`)."""
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "__main__.py").write_text(SUITE.format(call=CALL))
    done = subprocess.run([sys.executable, "-m", "pkg"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["workers", "2", "2"]
    assert "GtctlcWarning" not in done.stderr and "Traceback" not in done.stderr, done.stderr


@pytest.mark.parametrize(("source", "line", "guarded"), [
    ("run()\n", 1, False),
    ('if __name__ == "__main__":\n    run()\n', 2, True),
    ('if "__main__" == __name__:\n    main()\n', 2, True),
    ('if __name__ == "__main__":\n    pass\nelse:\n    run()\n', 4, False),
    ('if __name__ != "__main__":\n    run()\n', 2, False),
    ('if debug:\n    run()\n', 2, False),
    ('def main():\n    run()\n\nif __name__ == "__main__":\n    main()\n', 5, True),
])
def test_the_guard_is_read_from_the_source(source, line, guarded):
    assert _guarded(ast.parse(source), line) is guarded
