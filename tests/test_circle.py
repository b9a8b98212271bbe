"""The task-space circle through IK: the frame's path by Pinocchio's forward kinematics
against the circle written out here (centre, radius, plane, speed), q̇_d against J⁺ẋ_d,
q̈_d through the frame's classical acceleration, derivatives by finite differences, a
redundant and a 2-joint arm, and the circles an arm cannot follow."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from gtctlc.errors import RobotError, TrajectoryError
from gtctlc.robot import Robot

from conftest import DATA, PUMA_HOME

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
FRAME = "wrist_centre"
#: 0.1 m from the wrist's home position towards the base axis, horizontal: the circle
#: stays inside the PUMA's reach (home is 0.85 m from the shoulder, the reach 0.87 m).
CENTRE = [-0.0776, 0.0631, 0.0]
PERIOD, RAMP = 2.0, 1.0
TIMES = np.arange(3001) * 1e-3


def _circle(robot, frame=FRAME, home=PUMA_HOME, centre=CENTRE, normal=(0.0, 0.0, 1.0),
            period=PERIOD, ramp=RAMP, times=TIMES):
    from gtctlc.sim.circle import TaskCircle

    return TaskCircle(robot, frame, home, centre, normal, period=period, ramp=ramp,
                      times=times)


@pytest.fixture(scope="module")
def circle(puma):
    return _circle(puma)


def _fk(robot, q, frame=FRAME):
    """The frame's world position for each pose, by Pinocchio directly."""
    fid = robot.model.getFrameId(frame)
    out = []
    for qk in np.atleast_2d(q):
        pin.framesForwardKinematics(robot.model, robot.data, qk)
        out.append(robot.data.oMf[fid].translation.copy())
    return np.array(out)


def _path_by_hand(t, p0, offset, normal, period=PERIOD, ramp=RAMP):
    """The circle as the docstring defines it, written out: θ̇ = Ω(3s² − 2s³) over the
    ramp, then Ω; p = c + r(cos θ·u + sin θ·w), u from the centre to p₀, w = n̂ × u."""
    t = np.asarray(t, float)
    W = 2 * math.pi / period
    s = np.minimum(t / ramp, 1.0)
    theta = np.where(t < ramp, W * ramp * (s**3 - s**4 / 2), W * (t - ramp / 2))
    offset = np.asarray(offset, float)
    r = np.linalg.norm(offset)
    u = -offset / r
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    w = np.cross(n, u)
    c = p0 + offset
    return c + r * (np.cos(theta)[:, None] * u + np.sin(theta)[:, None] * w)


def _path_rates_by_hand(t, p0, offset, normal, h=1e-5, **kw):
    """ṗ and p̈ of the hand-written circle by central differences."""
    p = [_path_by_hand(t + d, p0, offset, normal, **kw) for d in (-h, 0.0, h)]
    return (p[2] - p[0]) / (2 * h), (p[2] - 2 * p[1] + p[0]) / h**2


def test_the_frame_goes_round_the_circle_written_out(puma, circle):
    q, v, _ = circle.evaluate(TIMES)
    p = _fk(puma, q)
    p0 = _fk(puma, PUMA_HOME)[0]
    np.testing.assert_allclose(p, _path_by_hand(TIMES, p0, CENTRE, [0, 0, 1]), atol=1e-12)
    centre = p0 + CENTRE
    np.testing.assert_allclose(np.linalg.norm(p - centre, axis=1), 0.1000, atol=5e-5)
    np.testing.assert_allclose(np.linalg.norm(p - centre, axis=1), circle.radius, atol=1e-12)
    np.testing.assert_allclose(p[:, 2], p0[2], atol=1e-12)  # in the horizontal plane
    np.testing.assert_allclose(circle.centre, centre, atol=1e-15)
    # counter-clockwise about +z: the angle from the centre grows
    ang = np.unwrap(np.arctan2(p[:, 1] - centre[1], p[:, 0] - centre[0]))
    assert np.all(np.diff(ang) >= 0) and ang[-1] - ang[0] == pytest.approx(
        2 * math.pi / PERIOD * (3.0 - RAMP / 2), rel=1e-9)
    np.testing.assert_allclose(q[0], PUMA_HOME, atol=1e-15)  # starts at home, at rest
    np.testing.assert_allclose(v[0], 0.0, atol=1e-15)


def test_joint_rates_are_the_pseudo_inverse_of_the_task_rates(puma, circle):
    """q̇_d = J⁺ẋ_d with J from Pinocchio and ẋ_d by differences of the hand-written
    circle; q̈_d gives the frame the circle's acceleration (Pinocchio's classical
    acceleration of the frame at q_d, q̇_d, q̈_d)."""
    fid = puma.model.getFrameId(FRAME)
    t = np.array([0.1234, 0.5, 0.9876, 1.5, 2.2222, 2.999])
    q, v, a = circle.evaluate(t)
    p0 = _fk(puma, PUMA_HOME)[0]
    pd, pdd = _path_rates_by_hand(t, p0, CENTRE, [0, 0, 1])
    for k in range(t.size):
        J = pin.computeFrameJacobian(puma.model, puma.data, q[k], fid, LWA)[:3]
        np.testing.assert_allclose(v[k], np.linalg.pinv(J) @ pd[k], atol=1e-8)
        pin.forwardKinematics(puma.model, puma.data, q[k], v[k], a[k])
        acc = pin.getFrameClassicalAcceleration(puma.model, puma.data, fid, LWA).linear
        np.testing.assert_allclose(acc, pdd[k], atol=2e-5)  # h² of the differences


def test_derivatives_match_finite_differences_off_and_on_the_grid(circle):
    t = np.array([0.0003, 0.4567, 0.99995, 1.00005, 1.7, 2.5])  # off the 1 ms grid
    h = 1e-5
    (q, v, a), (qp, vp, _), (qm, vm, _) = (circle.evaluate(t + d) for d in (0.0, h, -h))
    np.testing.assert_allclose(v, (qp - qm) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(a, (vp - vm) / (2 * h), atol=1e-6)
    q, v, a = circle.evaluate(TIMES)  # on the grid: central differences at 1 ms
    np.testing.assert_allclose(v[1:-1], (q[2:] - q[:-2]) / 2e-3, atol=1e-5)
    ok = np.abs(TIMES[1:-1] - RAMP) > 2e-3  # θ⃛ jumps where the ramp ends
    np.testing.assert_allclose(a[1:-1][ok], ((v[2:] - v[:-2]) / 2e-3)[ok], atol=1e-4)
    assert circle.describe() == {
        "kind": "circle", "frame": FRAME, "start": PUMA_HOME.tolist(),
        "start_point": circle.start_point.tolist(), "centre": circle.centre.tolist(),
        "radius": circle.radius, "normal": [0.0, 0.0, 1.0], "period": PERIOD, "ramp": RAMP}


def test_a_redundant_arm_follows_the_minimum_norm_flow():
    """UR5, 6 joints, a 3-D task: q̇_d in J's row space (no null-space motion), J q̇_d = ẋ_d,
    and q_d's differences agree with q̇_d (the grid solution follows that flow)."""
    robot = Robot.from_example_robot_data("ur5")
    home = np.array([0.0, -1.5, 1.5, -1.5, -1.5, 0.0])
    times = TIMES[:2001]
    circle = _circle(robot, "tool0", home, [0.0, 0.0, 0.08], [1.0, 0.0, 0.0], times=times)
    q, v, a = circle.evaluate(times)
    p0 = _fk(robot, home, "tool0")[0]
    np.testing.assert_allclose(_fk(robot, q, "tool0"),
                               _path_by_hand(times, p0, [0, 0, 0.08], [1, 0, 0]), atol=1e-12)
    fid = robot.model.getFrameId("tool0")
    pd, _ = _path_rates_by_hand(times, p0, [0, 0, 0.08], [1, 0, 0])
    for k in range(0, times.size, 250):
        J = pin.computeFrameJacobian(robot.model, robot.data, q[k], fid, LWA)[:3]
        np.testing.assert_allclose(J @ v[k], pd[k], atol=1e-8)
        np.testing.assert_allclose(v[k] - np.linalg.pinv(J) @ (J @ v[k]), 0.0, atol=1e-10)
    np.testing.assert_allclose(v[1:-1], (q[2:] - q[:-2]) / 2e-3, atol=1e-5)
    np.testing.assert_allclose(a[1:-1], (v[2:] - v[:-2]) / 2e-3, atol=2e-3)


def test_a_two_joint_arm_solves_in_the_plane_of_its_circle():
    robot = Robot.from_urdf(DATA / "planar2.urdf")  # joints about x: the arm moves in y-z
    home = np.array([0.5, 1.0])
    circle = _circle(robot, "tip", home, [0.0, -0.1, 0.0], [1.0, 0.0, 0.0])
    q, v, _ = circle.evaluate(TIMES)
    p0 = _fk(robot, home, "tip")[0]
    np.testing.assert_allclose(_fk(robot, q, "tip"),
                               _path_by_hand(TIMES, p0, [0, -0.1, 0], [1, 0, 0]), atol=1e-12)
    np.testing.assert_allclose(v[1:-1], (q[2:] - q[:-2]) / 2e-3, atol=1e-5)
    with pytest.raises(TrajectoryError, match=r"a circle of normal \[0.0, 1.0, 0.0\] is not "
                                              r"in the plane the 2 joints of .* move frame "
                                              r"'tip' in"):
        _circle(robot, "tip", home, [0.0, 0.0, 0.1], [0.0, 1.0, 0.0])  # out of its plane


@pytest.mark.parametrize("kwargs, match", [
    (dict(centre=[0.0776, -0.0631, 0.0]),  # away from the base: beyond the reach
     r"the circle is out of reach of frame 'wrist_centre' at t = 0.\d+ s: its point "
     r"\[.*\] m stays .* m away \(the IK must come within 1e-06 m\)"),
    (dict(centre=[-0.0776, 0.0631, 0.01]), r"centre = \[-0.0776, 0.0631, 0.01\] m is not in "
                                           r"the plane of normal = \[0.0, 0.0, 1.0\]"),
    (dict(centre=[0.0, 0.0, 0.0]), "expected both nonzero"),
    (dict(normal=[0.0, 0.0]), r"normal = \[0.0, 0.0\]: expected 3 finite numbers"),
    (dict(period=0.0), r"circle period = 0.0: expected a finite value > 0 s"),
    (dict(ramp=-1.0), r"circle ramp = -1.0: expected a finite value > 0 s"),
    (dict(times=np.array([0.5, 1.0])), "an ascending grid from 0 s"),
])
def test_circles_the_puma_cannot_follow(puma, kwargs, match):
    with pytest.raises(TrajectoryError, match=match):
        _circle(puma, **{"times": TIMES[:1001], **kwargs})


def test_a_singular_pose_and_an_unknown_frame_are_refused(puma):
    robot = Robot.from_urdf(DATA / "planar2.urdf")
    with pytest.raises(TrajectoryError, match=r"singular pose at t = 0 s \(q = \[0.0, 0.0\] "
                                              r"rad: the frame 'tip'.*condition number"):
        _circle(robot, "tip", np.zeros(2), [0.0, 0.0, -0.1], [1.0, 0.0, 0.0])  # outstretched
    with pytest.raises(RobotError, match=r"unknown frame 'wrist_center'.*did you mean"):
        _circle(puma, "wrist_center")


def test_times_off_the_solved_grid_are_refused(circle):
    with pytest.raises(TrajectoryError, match=r"solved on \[0, 3\] s; t = \[0, 3.5\] s"):
        circle.evaluate(np.array([0.0, 3.5]))
    assert np.all(np.isfinite(circle.sample(3.0005).q))  # within one step of the end
