"""The error hierarchy: one home, each class also a built-in, picklable, one CLI line."""

from __future__ import annotations

import inspect
import pickle

import pytest

import gtctlc.errors as errors
from gtctlc.errors import (
    ArgumentError,
    ConfigError,
    GtctlcError,
    GtctlcWarning,
    PhysicalInertiaWarning,
    SimulationDiverged,
    TaskFailed,
    did_you_mean,
)

CLASSES = [obj for _, obj in inspect.getmembers(errors, inspect.isclass)
           if obj.__module__ == errors.__name__]
BUILTINS = (ValueError, RuntimeError, OSError)


def test_every_error_is_a_gtctlc_error_and_a_builtin():
    exceptions = [c for c in CLASSES if issubclass(c, BaseException)
                  and not issubclass(c, Warning)]
    assert len(exceptions) >= 14
    for cls in exceptions:
        assert issubclass(cls, GtctlcError), cls
        assert cls is GtctlcError or issubclass(cls, BUILTINS), cls
    assert issubclass(PhysicalInertiaWarning, GtctlcWarning)
    assert issubclass(GtctlcWarning, UserWarning)


def test_every_error_class_is_listed_in_all():
    assert {c.__name__ for c in CLASSES} <= set(errors.__all__)


def test_errors_survive_a_process_pool():
    diverged = SimulationDiverged("boom", time=1.5, joint="joint2", controller="CTC")
    back = pickle.loads(pickle.dumps(diverged))
    assert (str(back), back.time, back.joint, back.controller) == ("boom", 1.5, "joint2", "CTC")

    from gtctlc.study.executors import TaskError

    failed = pickle.loads(pickle.dumps(TaskFailed(TaskError(3, "ValueError", "bad"))))
    assert failed.error.index == 3 and str(failed).startswith("task 3 failed: ValueError: bad")


@pytest.mark.parametrize("name, choices, expected", [
    ("kvv", ["kp", "kv"], " (did you mean 'kv'?); expected one of: kp, kv"),
    ("zzz", ["kp", "kv"], "; expected one of: kp, kv"),
    ("x", [], " (there is nothing to choose from)"),
    # case does not count against closeness: 'ctcc' is one letter from CTC
    ("ctcc", ["CTC", "SMC", "CTLC"], " (did you mean 'CTC'?); expected one of: CTC, CTLC, SMC"),
    ("gtfsmcc", ["GTFSMC", "FSMC"], " (did you mean 'GTFSMC'?); expected one of: FSMC, GTFSMC"),
])
def test_did_you_mean(name, choices, expected):
    assert did_you_mean(name, choices) == expected


def test_argument_and_config_errors_are_value_errors():
    assert issubclass(ArgumentError, ValueError) and issubclass(ConfigError, ValueError)
    assert not issubclass(ArgumentError, ConfigError)
