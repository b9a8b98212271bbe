"""Branches the rest of the suite never ran (issue 16's list), each checked for what it
does: M̂'s checks, an empty batch, limits overrides, Trace.to_pandas, a one-sample window."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtctlc.analysis.metrics import joint_metrics
from gtctlc.controllers.ctlc import inertia_estimate
from gtctlc.errors import GainError, RobotError, ShapeError
from gtctlc.sim import SimulationSettings, simulate_batch
from gtctlc.sim.reference import Step
from gtctlc.sim.trace import Trace


@pytest.mark.parametrize("m_hat, match", [
    (np.ones((3, 2)), r"shape \(3, 2\); expected \(3,\) or \(3, 3\)"),
    ([[1.0, 0.5, 0], [0, 1, 0], [0, 0, 1]], r"must be finite and symmetric"),
    ([[1.0, 0, 0], [0, np.nan, 0], [0, 0, 1]], r"must be finite and symmetric"),
    ([[1.0, 2.0, 0], [2.0, 1.0, 0], [0, 0, 1]], r"must be positive definite"),
    ("heavy", r"m_hat = 'heavy' is not a vector or a square matrix"),
])
def test_a_bad_inertia_estimate_is_a_gain_error(m_hat, match):
    with pytest.raises(GainError, match=match):
        inertia_estimate(m_hat, 3)


def test_an_inertia_estimate_is_a_read_only_spd_matrix():
    full = [[2.0, 0.5, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 0.3]]  # eigenvalues > 0
    np.testing.assert_array_equal(inertia_estimate(full, 3), full)
    np.testing.assert_array_equal(inertia_estimate([1.0, 2.0, 3.0], 3), np.diag([1, 2, 3.0]))
    batch = inertia_estimate(np.array([np.eye(3), 2 * np.eye(3)]), 3)
    assert batch.shape == (2, 3, 3) and not batch.flags.writeable
    with pytest.raises(GainError, match="positive definite"):
        inertia_estimate(np.array([np.eye(3), -np.eye(3)]), 3)


def test_an_empty_batch_is_a_shape_error(planar2):
    from gtctlc.controllers import CTC

    s = SimulationSettings(duration=0.01, control_dt=1e-3)
    with pytest.raises(ShapeError, match="at least one member"):
        simulate_batch([], [], Step(np.zeros(2), 0.1), s)
    with pytest.raises(ShapeError, match="members per argument differ: plants 2, "
                                         "controllers 1"):
        simulate_batch([planar2, planar2], [CTC(planar2)], Step(np.zeros(2), 0.1), s)


def test_limit_overrides_read_back_and_bad_ones_name_the_joint(planar2):
    robot = planar2.copy()
    robot.set_limits(effort=[30.0, 12.0], lower=-1.5, upper=[1.0, 2.0], velocity=[3.0, 4.0])
    np.testing.assert_array_equal(robot.effort_limits, [30.0, 12.0])
    np.testing.assert_array_equal(robot.lower_limits, [-1.5, -1.5])
    np.testing.assert_array_equal(robot.upper_limits, [1.0, 2.0])
    np.testing.assert_array_equal(robot.velocity_limits, [3.0, 4.0])
    assert not np.array_equal(planar2.effort_limits, robot.effort_limits)  # a real copy
    with pytest.raises(RobotError, match=r"effort limit"):
        robot.set_limits(effort=[30.0, -1.0])
    with pytest.raises(RobotError, match=r"lower limit"):
        robot.set_limits(lower=[0.0, 0.0, 0.0])


def test_trace_to_pandas_is_its_columns_indexed_by_time():
    t = np.linspace(0.0, 0.2, 5)
    q = np.column_stack([t, 2 * t])
    z = np.zeros_like(q)
    tr = Trace(t=t, q=q, v=z + 1, q_d=z + 0.5, v_d=z, tau_cmd=z + 3, tau=z + 2, tau_dist=z,
               saturated=np.zeros_like(q, dtype=bool), controller="C", scenario="step",
               joint_names=["a", "b"])
    df = tr.to_pandas()
    np.testing.assert_array_equal(df.index.to_numpy(), t)
    assert df.index.name == "t"
    np.testing.assert_array_equal(df["q[b]"].to_numpy(), 2 * t)
    np.testing.assert_array_equal(df["tau[a]"].to_numpy(), np.full(5, 2.0))
    assert df["saturated[a]"].dtype == float and len(df.columns) == 8 * 2


def test_a_window_of_one_sample_has_no_chattering():
    """A joint settled only at its last sample leaves no increment: NaN, not 0."""
    t = np.linspace(0.0, 1.0, 11)
    q = np.where(t < 1.0, 0.0, 1.0)  # reaches 1 at the last sample alone
    m = joint_metrics(t, q, np.ones_like(t), np.arange(11.0))
    assert m["settling_time_s"] > 0.9
    assert math.isnan(m["chattering"]) and math.isnan(m["torque_tv_per_s"])
    one = joint_metrics(np.zeros(1), np.zeros(1), np.ones(1), np.ones(1))
    assert math.isnan(one["chattering"]) and one["peak_torque_nm"] == 1.0


# ---------------------------------------------------------------------- mutmut's survivors
def test_noise_sample_time_must_be_a_whole_multiple_of_control_dt():
    from gtctlc.errors import ArgumentError
    from gtctlc.sim.disturbance import band_limited_white_noise

    rng = np.random.default_rng(0)
    x = band_limited_white_noise(5, 1e-3, 1e-3, np.array([2e-3]), rng)  # T_s = dt: hold 1
    assert x.shape == (5, 1) and len(set(x[:, 0])) == 5
    for ts in (0.0015, 0.01 + 1e-9, 4e-4):  # off by half a step, by 1e-7 of T_s, hold 0
        with pytest.raises(ArgumentError, match=rf"noise sample_time {ts} s is not a whole "
                                                r"multiple of control_dt 0.001 s"):
            band_limited_white_noise(5, 1e-3, ts, np.array([1.0]), rng)


def test_limits_are_inclusive_and_the_joint_count_is_named(planar2):
    from gtctlc.errors import TrajectoryError

    lo, hi = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    Step([-1.0, -1.0], 2.0).check_limits(lo, hi, ["a", "b"])  # exactly -1 → 1: inside
    with pytest.raises(TrajectoryError, match=r"joint 'a' spans \[-1.5, 0.5\] rad"):
        Step([-1.5, 0.0], 2.0).check_limits(lo, hi, ["a", "b"])
    with pytest.raises(TrajectoryError, match=r"reference has 2 joints; the robot has 3 "
                                              r"\(a, b, c\)"):
        Step([0.0, 0.0], 0.1).check_limits(np.zeros(3) - 1, np.ones(3), ["a", "b", "c"])


def test_a_reference_subclass_describes_itself_by_its_class_name():
    from gtctlc.sim.reference import Reference

    class Hold(Reference):
        def __init__(self):
            self.start = np.zeros(2)

        def evaluate(self, t):
            return Step(self.start, 0.0).evaluate(t)

        def position_range(self):
            return self.start, self.start

    assert Hold().describe() == {"kind": "hold"}


def test_two_samples_and_the_speed_limit_edge():
    t = np.array([0.0, 2.0])
    m = joint_metrics(t, np.zeros(2), np.ones(2), np.array([1.0, 4.0]),
                      np.array([True, False]), np.array([1.0, 0.5]), 1.0)
    assert m["iae"] == 2.0 and m["itae"] == 2.0 and m["effort"] == 17.0  # trapezoids
    assert math.isnan(m["chattering"])  # never settles: the window, the second half, is 1 sample
    assert m["saturation_pct"] == 50.0
    assert m["velocity_limit_pct"] == 0.0  # |v| = limit is not over it
    slow = joint_metrics(t, np.zeros(2), np.ones(2), np.ones(2), None, np.array([0.6, 0.1]),
                         0.5)
    assert slow["velocity_limit_pct"] == 50.0  # a limit under 1 rad/s still counts
    one = joint_metrics(np.zeros(1), np.zeros(1), np.ones(1), np.ones(1))
    assert one["iae"] == 0.0 and one["effort"] == 0.0


def test_trace_metrics_reads_the_saturation_flags():
    from gtctlc.analysis.metrics import trace_metrics

    t = np.linspace(0.0, 1.0, 4)
    z = np.zeros((4, 1))
    tr = Trace(t=t, q=z, v=z, q_d=z + 1, v_d=z, tau_cmd=z, tau=z, tau_dist=z,
               saturated=np.array([[True], [True], [False], [False]]), controller="X",
               scenario="step", joint_names=["a"])
    assert trace_metrics(tr)[0]["saturation_pct"] == 50.0
