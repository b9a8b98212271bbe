"""References: derivatives by finite differences, limits, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.errors import TrajectoryError
from gtctlc.sim.reference import Quintic, Sine, Step


@pytest.mark.parametrize("ref", [
    Quintic([0.0, 1.0, -0.5], [1.0, 0.0, 0.5], duration=2.0, t0=0.5),
    Sine([0.1, 0.2], amplitude=[0.3, 0.1], frequency=[0.5, 2.0], phase=[0.0, 1.0]),
])
def test_derivatives_match_finite_differences(ref):
    t = np.linspace(0.6, 2.4, 50)
    h = 1e-6
    q, v, a = ref.evaluate(t)
    qp, vp, _ = ref.evaluate(t + h)
    qm, vm, _ = ref.evaluate(t - h)
    np.testing.assert_allclose(v, (qp - qm) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(a, (vp - vm) / (2 * h), atol=1e-5)


def test_quintic_is_rest_to_rest():
    ref = Quintic([0.0, 1.0], [1.0, -1.0], duration=1.5, t0=0.2)
    for t in (0.0, 0.2, 1.7, 3.0):
        s = ref.sample(t)
        np.testing.assert_allclose(s.v, 0, atol=1e-12)
        np.testing.assert_allclose(s.a, 0, atol=1e-12)
    np.testing.assert_allclose(ref.sample(3.0).q, [1.0, -1.0])
    np.testing.assert_allclose(ref.sample(0.95).q, [0.5, 0.0])  # symmetric midpoint


def test_step():
    ref = Step([0.0, 1.0, 2.0], 0.5, t0=0.1)
    np.testing.assert_allclose(ref.sample(0.05).q, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(ref.sample(0.1).q, [0.5, 1.5, 2.5])
    assert ref.n == 3


def test_a_reference_that_leaves_the_limits_is_an_error(puma):
    ref = Step([0.0, 0.0, 0.0], 1.0)  # joint 3 upper limit is 0.785 rad
    with pytest.raises(TrajectoryError, match=r"joint 'joint3' spans \[0, 1\] rad.*0.7854"):
        ref.check_limits(puma.lower_limits, puma.upper_limits, puma.joint_names)


@pytest.mark.parametrize("build, match", [
    (lambda: Step([0.0, 0.0], [1.0, 2.0, 3.0]),
     "has 3 values; expected a scalar or 2 values, one per joint"),
    (lambda: Step([0.0, np.nan], 1.0), "NaN"),
    (lambda: Step([0.0], 1.0, t0=-1.0), "t0"),
    (lambda: Quintic([0.0], [1.0], duration=0.0), "duration"),
    (lambda: Sine([0.0], frequency=-1.0), "frequency"),
])
def test_bad_references(build, match):
    with pytest.raises(TrajectoryError, match=match):
        build()
