"""Metrics on analytic signals whose overshoot, rise and settling time are known."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gtctlc.output.metrics import (
    METRIC_KEYS,
    joint_metrics,
    metrics_table,
    rise_time,
    settling_time,
    step_overshoot,
    write_metrics,
)
from gtctlc.sim.trace import Trace

T = np.linspace(0.0, 10.0, 100001)  # 0.1 ms grid


def underdamped(t, zeta, wn, y0=0.0, step=1.0):
    wd = wn * math.sqrt(1 - zeta**2)
    e = np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    return y0 + step * (1 - e)


def test_overshoot_of_second_order_step():
    for zeta in (0.2, 0.5, 0.6575, 0.9):
        y = underdamped(T, zeta, 10.0)
        expected = 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
        assert step_overshoot(y, 0.0, 1.0) == pytest.approx(expected, abs=1e-4)


def test_overshoot_of_a_downward_step_and_of_no_overshoot():
    y = underdamped(T, 0.5, 10.0, y0=2.0, step=-0.5)
    assert step_overshoot(y, 2.0, 1.5) == pytest.approx(16.303, abs=1e-3)
    assert step_overshoot(1 - np.exp(-T), 0.0, 1.0) == 0.0


def test_rise_and_settling_time_of_first_order_step():
    tau = 0.3  # y = 1 − exp(−t/τ): 10-90 % rise τ ln 9, 2 % settling τ ln 50
    y = 1 - np.exp(-T / tau)
    assert rise_time(T, y, 0.0, 1.0) == pytest.approx(tau * math.log(9), abs=1e-6)
    assert settling_time(T, y, 0.0, 1.0) == pytest.approx(tau * math.log(50), abs=1e-6)


def test_settling_time_of_a_ramp_and_never_settling():
    y = np.clip(T / 2.0, 0, 1)  # reaches 0.98 at t = 1.96 s
    assert settling_time(T, y, 0.0, 1.0) == pytest.approx(1.96, abs=1e-6)
    assert math.isnan(settling_time(T, 0.5 * np.ones_like(T), 0.0, 1.0))
    assert math.isnan(rise_time(T, 0.5 * np.ones_like(T), 0.0, 1.0))


def test_errors_effort_and_chattering_closed_forms():
    t = np.linspace(0.0, 2.0, 20001)
    q_d = np.ones_like(t)
    q = 1 - np.exp(-t)  # e = exp(−t)
    tau = 3.0 * np.ones_like(t)
    tau[::2] = -3.0  # ±3 N·m alternating every sample: |Δτ| = 6 each step
    m = joint_metrics(t, q, q_d, tau)
    assert m["iae"] == pytest.approx(1 - math.exp(-2), rel=1e-7)
    assert m["itae"] == pytest.approx(1 - 3 * math.exp(-2), rel=1e-6)
    assert m["rms_error_rad"] == pytest.approx(math.sqrt((1 - math.exp(-4)) / 4), rel=1e-4)
    assert m["steady_state_error_rad"] == pytest.approx(
        np.mean(np.exp(-t[-1001:])), rel=1e-12)
    assert m["peak_torque_nm"] == 3.0
    assert m["effort"] == pytest.approx(9.0 * 2.0, rel=1e-9)
    assert m["chattering"] == pytest.approx(6.0)
    assert m["torque_tv_per_s"] == pytest.approx(6.0 * 20000 / 2.0)
    smooth = joint_metrics(t, q, q_d, np.sin(t))
    assert smooth["chattering"] < 1e-3


def test_table_records_and_files(tmp_path):
    t = np.linspace(0, 1, 11)
    arr = np.zeros((11, 2))
    tr = Trace(t=t, q=arr, v=arr, q_d=arr + 1, v_d=arr, tau_cmd=arr, tau=arr, tau_dist=arr,
               saturated=arr.astype(bool), controller="X", scenario="step",
               joint_names=["a", "b"])
    records = metrics_table([tr, tr])
    assert len(records) == 4
    assert set(METRIC_KEYS) <= set(records[0]) and records[1]["joint"] == "b"
    paths = write_metrics(records, tmp_path)
    data = json.loads(paths[0].read_text())
    for key in ("scenario", "controller", "joint", "overshoot_pct", "rise_time_s",
                "settling_time_s", "steady_state_error_rad", "rms_error_rad", "iae", "itae",
                "peak_torque_nm", "effort", "chattering"):
        assert key in data[0]
    assert data[0]["steady_state_error_rad"] == 1.0
    assert "| scenario | controller | joint |" in paths[2].read_text()


def test_a_run_that_diverges_at_its_first_sample_gives_nan_metrics():
    from gtctlc.output.metrics import METRIC_KEYS, joint_metrics

    empty = np.empty(0)
    m = joint_metrics(empty, empty, empty, empty, empty.astype(bool))
    assert set(m) == set(METRIC_KEYS) and all(math.isnan(v) for v in m.values())
