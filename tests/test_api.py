"""The top-level API: every public name from ``gtctlc``, imported lazily and fast."""

from __future__ import annotations

import subprocess
import sys

import pytest

import gtctlc
import gtctlc.errors

HEAVY = ("pinocchio", "matplotlib", "meshcat", "pandas", "scipy", "yourdfpy")
MAX_IMPORT_S = 0.1


def test_the_documented_names_import_from_the_top():
    from gtctlc import Robot, Trace, load_config, run_suite, run_sweep, simulate, tune

    assert Robot.__module__ == "gtctlc.robot.model" and Trace.__module__ == "gtctlc.sim.trace"
    assert callable(simulate) and callable(run_suite) and callable(run_sweep)
    assert callable(tune) and callable(load_config)


def test_every_name_in_all_resolves():
    for name in gtctlc.__all__:
        assert getattr(gtctlc, name) is not None, name
    assert set(gtctlc.__all__) <= set(dir(gtctlc))
    with pytest.raises(AttributeError, match="has no attribute 'nope'"):
        gtctlc.nope  # noqa: B018


def test_every_error_class_is_at_the_top():
    errors = {n for n in gtctlc.errors.__all__ if n != "did_you_mean"}
    assert errors <= set(gtctlc.__all__)
    for name in errors:
        assert getattr(gtctlc, name) is getattr(gtctlc.errors, name)


def _fresh(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout.strip()


def test_import_is_lazy_and_fast():
    loaded = _fresh(f"import sys, gtctlc; print([m for m in {HEAVY!r} if m in sys.modules])")
    assert loaded == "[]"
    code = ("import time; t = time.perf_counter(); import gtctlc; "
            "print(time.perf_counter() - t)")
    best = min(float(_fresh(code)) for _ in range(5))
    assert best < MAX_IMPORT_S, f"import gtctlc took {best:.3f} s"
