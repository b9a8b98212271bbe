"""The input checks every layer uses: per-joint vectors, numbers, integers."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.checks import integer, is_finite_number, joint_vector, number
from gtctlc.errors import ArgumentError, GainError, RobotError, ShapeError


def test_a_scalar_is_broadcast_and_a_vector_copied():
    np.testing.assert_array_equal(joint_vector(2, 3, "x"), [2.0, 2.0, 2.0])
    given = np.array([1.0, 2.0])
    out = joint_vector(given, 2, "x", readonly=True)
    assert out is not given and given.flags.writeable and not out.flags.writeable
    assert joint_vector(0.5, None, "x").ndim == 0  # any length: a scalar stays a scalar


@pytest.mark.parametrize("value, kwargs, error, match", [
    ([1.0, 2.0], {}, ArgumentError,
     r"^x has 2 values; expected a scalar or 3 values, one per joint$"),
    ([1.0, 2.0], dict(names=["a", "b", "c"]), ArgumentError, r"one per joint \(a, b, c\)$"),
    (1.0, dict(broadcast=False, shape_error=ShapeError), ShapeError,
     r"x has shape \(\); expected 3 values, one per joint"),
    ([[1.0], [2.0]], dict(error=RobotError), RobotError, r"x has shape \(2, 1\)"),
    ("abc", dict(error=GainError), GainError, r"x = 'abc' is not a number or list of numbers"),
    (True, {}, ArgumentError, r"x = True is not a number"),
    ([1.0, np.nan, 1.0], {}, ArgumentError, r"x = \[1.0, nan, 1.0\] contains NaN or inf"),
    ([1.0, 0.0, 1.0], dict(sign="positive"), ArgumentError,
     r"x = \[1.0, 0.0, 1.0\] must be finite and > 0 on every joint"),
    (-1.0, dict(sign="nonnegative"), ArgumentError, r"must be finite and ≥ 0"),
])
def test_joint_vector_errors(value, kwargs, error, match):
    with pytest.raises(error, match=match):
        joint_vector(value, 3, "x", **kwargs)


def test_numbers_and_integers():
    assert is_finite_number(1) and is_finite_number(2.5)
    assert not any(map(is_finite_number, (True, float("nan"), float("inf"), "1", None)))
    assert number(3, "w", sign="positive") == 3.0
    with pytest.raises(ArgumentError, match=r"^w = -1.0: expected a finite number ≥ 0 kg$"):
        number(-1.0, "w", sign="nonnegative", unit="kg")
    assert integer(None, "seed", optional=True) is None
    with pytest.raises(GainError, match=r"^n = 0: expected an integer ≥ 1$"):
        integer(0, "n", error=GainError, minimum=1)
    with pytest.raises(ArgumentError, match=r"expected an integer ≥ 0 or None"):
        integer(1.5, "seed", optional=True)
