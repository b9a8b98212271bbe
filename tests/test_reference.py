"""References: derivatives by finite differences, limits, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.errors import TrajectoryError
from gtctlc.sim.periodic import FourierSeries, SumOfSines
from gtctlc.sim.reference import Quintic, Sine, Step


@pytest.mark.parametrize("ref", [
    Quintic([0.0, 1.0, -0.5], [1.0, 0.0, 0.5], duration=2.0, t0=0.5),
    Sine([0.1, 0.2], amplitude=[0.3, 0.1], frequency=[0.5, 2.0], phase=[0.0, 1.0]),
    SumOfSines([0.1, 0.2], [[0.3, 0.1], 0.05], [0.5, [1.0, 2.0]], [0.0, [1.0, -0.5]]),
    FourierSeries([0.1, 0.2], 0.3, [[0.2, -0.1], [0.1, -0.1]], [[0.05, 0.1], [0.0, 0.2]]),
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


@pytest.mark.parametrize("build, match", [
    (lambda: Step("x"), r"step start = 'x' is not a number"),
    (lambda: Step([0.0, 0.0], [1.0, 2.0, 3.0]), r"^step amplitude has 3 values"),
    (lambda: Step([0.0], 1.0, t0=np.nan), r"step time t0 = nan must be a finite value ≥ 0 s"),
    (lambda: Quintic("x", 1.0, 1.0), r"quintic start = 'x' is not a number"),
    (lambda: Quintic([0.0, 0.0], [1.0, 2.0, 3.0], 1.0),
     r"^quintic goal has 3 values; expected a scalar or 2 values"),
    (lambda: Quintic([0.0], [1.0], duration=np.inf),
     r"quintic duration = inf must be a finite value > 0 s"),
    (lambda: Quintic([0.0], [1.0], duration=-0.5), r"quintic duration = -0.5 must be"),
    (lambda: Quintic([0.0], [1.0], 1.0, t0=-1e-3),
     r"quintic t0 = -0.001 must be a finite value ≥ 0 s"),
    (lambda: Quintic([0.0], [1.0], 1.0, t0=np.nan), r"quintic t0 = nan must be"),
    (lambda: Sine("x"), r"sine centre = 'x' is not a number"),
    (lambda: Sine([0.0, 0.0], amplitude=[1.0, 2.0, 3.0]), r"^sine amplitude has 3 values"),
    (lambda: Sine([0.0, 0.0], frequency=[1.0, 2.0, 3.0]), r"^sine frequency has 3 values"),
    (lambda: Sine([0.0, 0.0], phase=[1.0, 2.0, 3.0]), r"^sine phase has 3 values"),
    (lambda: Sine([0.0, 0.0], frequency=[1.0, 0.0]),
     r"sine frequency \[1.0, 0.0\] must be > 0 Hz"),
])
def test_bad_references_name_the_argument(build, match):
    with pytest.raises(TrajectoryError, match=match):
        build()


def test_the_edges_of_the_valid_ranges_are_accepted():
    """t0 = 0 and short transfers are valid; a tiny positive frequency too."""
    assert Quintic([0.0], [1.0], duration=0.5, t0=0.0).duration == 0.5
    assert Quintic([0.0], [1.0], duration=1e-3).t0 == 0.0
    assert Step([0.0], 1.0, t0=0.0).t0 == 0.0
    assert Sine([0.0], frequency=1e-6).frequency.tolist() == [1e-6]


def test_defaults_and_descriptions():
    """Each reference's defaults (docstrings) and its describe() record, key by key."""
    step = Step([0.1, 0.2])
    assert step.describe() == {"kind": "step", "start": [0.1, 0.2], "amplitude": [1.0, 1.0],
                               "t0": 0.0}
    np.testing.assert_array_equal(step.sample(0.0).q, [1.1, 1.2])  # the step is at t0 = 0
    quintic = Quintic([0.0, 1.0], 2.0, 0.5)
    assert quintic.describe() == {"kind": "quintic", "start": [0.0, 1.0], "goal": [2.0, 2.0],
                                  "duration": 0.5, "t0": 0.0}
    np.testing.assert_allclose(quintic.sample(0.25).q, [1.0, 1.5], rtol=1e-15)  # s = ½
    sine = Sine([0.3])
    assert sine.describe() == {"kind": "sine", "start": [0.3], "amplitude": [0.5],
                               "frequency": [0.5], "phase": [0.0]}
    np.testing.assert_allclose(sine.sample(0.5).q, [0.3 + 0.5 * np.sin(np.pi / 2)],
                               rtol=1e-15)
    shifted = Sine([0.0], amplitude=2.0, frequency=3.0, phase=0.5).sample(0.1)
    w = 2 * np.pi * 3.0
    np.testing.assert_allclose([shifted.q[0], shifted.v[0], shifted.a[0]],
                               [2 * np.sin(w * 0.1 + 0.5), 2 * w * np.cos(w * 0.1 + 0.5),
                                -2 * w**2 * np.sin(w * 0.1 + 0.5)], rtol=1e-12)
    lo, hi = Sine([0.3, 0.0], amplitude=[-0.2, 0.1]).position_range()
    np.testing.assert_allclose(lo, [0.1, -0.1])
    np.testing.assert_allclose(hi, [0.5, 0.1])
    lo, hi = Quintic([0.0, 1.0], [1.0, -1.0], 1.0).position_range()
    assert lo.tolist() == [0.0, -1.0] and hi.tolist() == [1.0, 1.0]


@pytest.mark.parametrize("build", [lambda: Step(0.25, 0.5, t0=0.1),
                                   lambda: Quintic(0.25, 0.75, duration=0.2, t0=0.1),
                                   lambda: Sine(0.25, amplitude=0.5, frequency=2.5)])
def test_a_scalar_start_is_a_one_joint_reference(build):
    """A scalar start pose stands for one joint: every per-joint attribute is (1,), every
    sample (N, 1), as for a list of one."""
    ref = build()
    assert ref.n == 1
    for name in ("start", "final", "amplitude", "goal", "frequency", "phase"):
        if hasattr(ref, name):
            assert getattr(ref, name).shape == (1,), name
    lo, hi = ref.position_range()
    assert lo.shape == hi.shape == (1,)
    t = np.linspace(0.0, 0.4, 5)
    sample = ref.evaluate(t)
    for part in sample:
        assert part.shape == (5, 1)
    assert sample.q[0, 0] == 0.25  # every reference starts at its start pose at t = 0


def test_quintic_against_its_closed_form_peaks():
    """D = 0.8 rad over T = 2 s: q̇ peaks at mid-move at 15/8·D/T; q̈ at s = ½ ∓ √3/6 at
    ±10/√3·D/T²; q(s) = D·(10s³ − 15s⁴ + 6s⁵) at s = 0.3 by hand."""
    D, T, t0 = 0.8, 2.0, 0.5
    ref = Quintic([0.1], [0.1 + D], duration=T, t0=t0)
    assert ref.sample(t0 + T / 2).v[0] == pytest.approx(15 / 8 * D / T, rel=1e-12)
    s = 0.5 - np.sqrt(3) / 6
    assert ref.sample(t0 + s * T).a[0] == pytest.approx(10 / np.sqrt(3) * D / T**2, rel=1e-12)
    assert ref.sample(t0 + (1 - s) * T).a[0] == pytest.approx(-10 / np.sqrt(3) * D / T**2,
                                                              rel=1e-12)
    assert ref.sample(t0 + 0.3 * T).q[0] == pytest.approx(
        0.1 + D * (10 * 0.3**3 - 15 * 0.3**4 + 6 * 0.3**5), rel=1e-14)
    t = np.linspace(0.0, 3.0, 30001)
    _, v, a = ref.evaluate(t)
    assert np.max(np.abs(v)) == pytest.approx(15 / 8 * D / T, rel=1e-8)
    assert np.max(np.abs(a)) == pytest.approx(10 / np.sqrt(3) * D / T**2, rel=1e-6)
