"""Branches the rest of the suite never ran (issue 16's list), each checked for what it
does: M̂'s checks, an empty batch, limits overrides, Trace.to_pandas, a one-sample window."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtctlc.controllers.ctlc import inertia_estimate
from gtctlc.errors import GainError, RobotError, ShapeError
from gtctlc.output.metrics import joint_metrics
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
