"""The trapezoidal velocity profile: phases and peak velocity against hand formulas, the
triangle, derivatives by finite differences, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtctlc.errors import TrajectoryError
from gtctlc.sim.trapezoid import Trapezoid

# Each case: the profile, and per joint by hand (blend t_a [s], duration T [s], peak
# velocity v [rad/s], acceleration a [rad/s²]) for travels D.
CASES = {
    # D = 1, v_max = 1, a_max = 2: t_a = v/a = 0.5, T = D/v + v/a = 1.5, cruise at 1.
    # D = 0.1 < v²/a = 0.5: a triangle, t_a = √(D/a) = √0.05, peak √(D·a) = √0.2 < 1.
    # D = −2: t_a = 0.5, T = 2.5, travelling down.
    "time optimal": (lambda: Trapezoid.time_optimal([0.0, 0.0, 0.5], [1.0, 0.1, -1.5],
                                                    1.0, 2.0, t0=0.25),
                     [(0.5, 1.5, 1.0, 2.0), (math.sqrt(0.05), 2 * math.sqrt(0.05),
                                             math.sqrt(0.2), 2.0), (0.5, 2.5, 1.0, 2.0)]),
    # T = 2, a = 2, D = 1: v = (aT − √(a²T² − 4aD))/2 = (4 − √8)/2, t_a = v/a.
    # D = 2 with a = 2 = 4D/T²: exactly the triangle, v = 2, t_a = 1.
    "timed by acceleration": (lambda: Trapezoid.timed([0.0, 1.0], [1.0, 3.0], 2.0,
                                                      max_acceleration=2.0),
                              [((4 - math.sqrt(8)) / 4, 2.0, (4 - math.sqrt(8)) / 2, 2.0),
                               (1.0, 2.0, 2.0, 2.0)]),
    # T = 2, v = 0.75, D = 1: t_a = T − D/v = 2/3, a = v/t_a = 1.125.
    "timed by velocity": (lambda: Trapezoid.timed([0.2], [1.2], 2.0, max_velocity=0.75),
                          [(2 / 3, 2.0, 0.75, 1.125)]),
    # T = 3, D = −1.5: blends of T/3 = 1, v = 1.5·|D|/T = 0.75, a = v/t_a = 0.75.
    "timed by thirds": (lambda: Trapezoid.timed([0.0], [-1.5], 3.0, t0=0.5),
                        [(1.0, 3.0, 0.75, 0.75)]),
}


@pytest.mark.parametrize("case", CASES)
def test_phases_and_peak_velocity_match_the_hand_formulas(case):
    build, joints = CASES[case]
    ref = build()
    D = ref.goal - ref.start
    for j, (ta, T, v, a) in enumerate(joints):
        assert ref.blend[j] == pytest.approx(ta, rel=1e-12)
        assert ref.duration[j] == pytest.approx(T, rel=1e-12)
        assert ref.peak_velocity[j] == pytest.approx(v, rel=1e-12)
        assert ref.acceleration[j] == pytest.approx(a, rel=1e-12)
        assert abs(D[j]) == pytest.approx(v * (T - ta), rel=1e-12)  # the area under v
    t = np.linspace(0.0, ref.t0 + ref.duration.max() + 0.5, 200001)
    q, v_d, a_d = ref.evaluate(t)
    s = np.sign(D)
    for j, (ta, T, v, a) in enumerate(joints):
        tau = t - ref.t0
        assert np.max(np.abs(v_d[:, j])) == pytest.approx(v, rel=1e-4)
        assert set(np.unique(np.round(np.abs(a_d[:, j]), 12))) <= {0.0, round(a, 12)}
        # the phase ends, by hand: ½a·t_a² at the end of the blend, D − ½a·t_a² at the
        # start of the deceleration, the goal at T and after
        q_at = ref.evaluate(np.array([ref.t0 + ta, ref.t0 + T - ta, ref.t0 + T, t[-1]])).q
        np.testing.assert_allclose(q_at[:, j] - ref.start[j], s[j] * np.array(
            [0.5 * a * ta**2, abs(D[j]) - 0.5 * a * ta**2, abs(D[j]), abs(D[j])]),
            atol=1e-12)
        still = (tau < 0) | (tau >= T)
        assert np.all(v_d[still, j] == 0) and np.all(a_d[still, j] == 0)  # rest to rest
        middle = (tau > ta + 1e-9) & (tau < T - ta - 1e-9)
        np.testing.assert_allclose(v_d[middle, j], s[j] * v, rtol=1e-12)  # the cruise


@pytest.mark.parametrize("case", CASES)
def test_derivatives_match_finite_differences(case):
    ref = CASES[case][0]()
    t = np.linspace(0.0, ref.t0 + ref.duration.max() + 0.3, 777)
    h = 1e-6
    q, v, a = ref.evaluate(t)
    qp, vp, _ = ref.evaluate(t + h)
    qm, vm, _ = ref.evaluate(t - h)
    np.testing.assert_allclose(v, (qp - qm) / (2 * h), atol=1e-6)  # q is C¹ everywhere
    edges = ref.t0 + np.concatenate([[0.0], ref.blend, ref.duration - ref.blend,
                                     ref.duration])
    smooth = np.min(np.abs(t[:, None] - edges[None]), axis=1) > 2 * h  # a jumps at edges
    np.testing.assert_allclose(a[smooth], ((vp - vm) / (2 * h))[smooth], atol=1e-6)


def test_a_short_move_becomes_a_triangle_below_the_velocity_bound():
    """|D| < v_max²/a_max: no cruise; the peak is √(|D|·a_max), reached at mid-move."""
    ref = Trapezoid.time_optimal([0.0], [0.3], max_velocity=2.0, max_acceleration=3.0)
    ta = math.sqrt(0.3 / 3.0)
    assert ref.duration[0] == pytest.approx(2 * ta, rel=1e-12)
    assert ref.peak_velocity[0] == pytest.approx(math.sqrt(0.9), rel=1e-12)
    assert math.sqrt(0.9) < 2.0  # below the bound
    mid = ref.sample(ta)
    assert mid.q[0] == pytest.approx(0.15, rel=1e-12) and mid.v[0] == pytest.approx(
        math.sqrt(0.9), rel=1e-12)


def test_a_joint_that_does_not_move_stays_put():
    ref = Trapezoid.time_optimal([0.4, 0.0], [0.4, 1.0], 1.0, 1.0)
    q, v, a = ref.evaluate(np.linspace(0, 3, 31))
    assert np.all(q[:, 0] == 0.4) and not np.any(v[:, 0]) and not np.any(a[:, 0])
    assert ref.describe()["kind"] == "trapezoid" and ref.point_to_point


@pytest.mark.parametrize("build, match", [
    (lambda: Trapezoid.timed([0.0, 0.0], [1.0, 0.2], 2.0, max_acceleration=0.5,
                             names=["shoulder", "elbow"]),
     r"trapezoid on joint 'shoulder' needs max_acceleration ≥ 1 rad/s² to travel 1 rad in "
     r"duration = 2 s \(the triangle\)"),
    (lambda: Trapezoid.timed([0.0], [1.0], 2.0, max_velocity=0.5),
     r"joint 1 cruises at max_velocity = 0.5 rad/s: to travel 1 rad in duration = 2 s it "
     r"must lie in \(0.5, 1\] rad/s"),
    (lambda: Trapezoid.timed([0.0], [1.0], 2.0, max_velocity=1.5), r"\(0.5, 1\] rad/s"),
    (lambda: Trapezoid.timed([0.0], [1.0], 2.0, 1.0, 1.0), r"not both"),
    (lambda: Trapezoid.timed([0.0], [1.0], 0.0), r"duration = 0.0 must be a finite value"),
    (lambda: Trapezoid.timed([0.0], [1.0], 1.0, t0=-1.0), r"t0 = -1.0 must be"),
    (lambda: Trapezoid.time_optimal([0.0], [1.0], -1.0, 1.0),
     r"max_velocity \[rad/s\] = \[-1.0\] must be finite and > 0"),
    (lambda: Trapezoid.time_optimal([0.0, 0.0], [1.0, 1.0, 1.0], 1.0, 1.0),
     r"goal has 3 values; expected a scalar or 2 values"),
    (lambda: Trapezoid([0.0], [1.0], blend=0.8, duration=1.0),
     r"blend 0.8 s and duration 1 s; expected 0 < blend ≤ duration/2"),
])
def test_bad_trapezoids(build, match):
    with pytest.raises(TrajectoryError, match=match):
        build()
