"""The top-level API: every public name from ``gtctlc``, imported lazily.

The import time itself is measured in benchmarks/bench_import.py, not asserted here.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

import gtctlc
import gtctlc.errors

HEAVY = ("pinocchio", "matplotlib", "meshcat", "pandas", "scipy", "yourdfpy")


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


def test_import_is_lazy():
    """`import gtctlc` loads none of the heavy modules (its time is measured in benchmarks/)."""
    loaded = _fresh(f"import sys, gtctlc; print([m for m in {HEAVY!r} if m in sys.modules])")
    assert loaded == "[]"
