"""Step-response metrics against closed forms and against python-control's step_info.

Closed forms on analytic responses (second order: overshoot e^{−πζ/√(1−ζ²)}, peak time
π/ω_d; first order: rise τ ln 9, settling τ ln 50; the 10/90 % and 2 % crossings of the
analytic y(t) found by root finding on y itself, not on the samples). python-control's
``step_info`` on real runs of the paper's six controllers: it assumes y₀ = 0 and takes
the final value as given, so it gets y − y₀ and yfinal = y_f − y₀; it reads the sample at
or after each crossing while gtctlc interpolates, so rise times agree within one control
step and settling times within (−dt, 0].
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from gtctlc.analysis.stepinfo import (
    rise_time,
    settled_value,
    settling_time,
    step_overshoot,
    tail_start,
)

control = pytest.importorskip("control")

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")


def second_order(t, zeta, wn):
    """Unit step response of ωn²/(s² + 2ζωn s + ωn²), 0 < ζ < 1."""
    wd = wn * math.sqrt(1 - zeta**2)
    return 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))


@pytest.mark.parametrize("zeta", [0.2, 0.5, 0.657655, 0.9])
def test_second_order_against_closed_forms(zeta):
    wn, dt = 10.0, 1e-4
    t = np.arange(0.0, 5.0 + dt / 2, dt)  # ζωn·0.95·T ≥ 9.5: y_f settled to < 1e-4
    y = second_order(t, zeta, wn)
    y_f = settled_value(y)
    assert abs(y_f - 1.0) < 1e-4 * (1 if zeta > 0.4 else 50)
    expected_os = 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    # relative to y_f, not to 1: the closed form rescaled by the (tiny) tail offset
    peak = float(np.max(y))
    assert step_overshoot(y, 0.0, y_f) == pytest.approx(100 * (peak - y_f) / y_f, abs=1e-12)
    assert step_overshoot(y, 0.0, 1.0) == pytest.approx(expected_os, abs=1e-3)
    wd = wn * math.sqrt(1 - zeta**2)
    assert t[np.argmax(y)] == pytest.approx(math.pi / wd, abs=dt)

    def crossing(level, lo, hi):
        return brentq(lambda s: second_order(np.array([s]), zeta, wn)[0] - level, lo, hi)

    t_peak = math.pi / wd
    t10, t90 = crossing(0.1 * y_f, 0.0, t_peak), crossing(0.9 * y_f, 0.0, t_peak)
    assert rise_time(t, y, 0.0, y_f) == pytest.approx(t90 - t10, abs=1e-6)
    # settling: the last time |y − y_f| = 2 % y_f, on the analytic response
    dense = np.linspace(0.0, 5.0, 500001)
    dev = np.abs(second_order(dense, zeta, wn) - y_f) - 0.02 * y_f
    k = int(np.flatnonzero(dev > 0)[-1])
    t_s = brentq(lambda s: abs(second_order(np.array([s]), zeta, wn)[0] - y_f) - 0.02 * y_f,
                 dense[k], dense[k + 1])
    assert settling_time(t, y, 0.0, y_f) == pytest.approx(t_s, abs=1e-6)


def test_first_order_closed_forms_and_a_downward_step():
    tau, dt = 0.3, 1e-4
    t = np.arange(0.0, 10.0 + dt / 2, dt)
    y = 1 - np.exp(-t / tau)
    assert rise_time(t, y, 0.0, 1.0) == pytest.approx(tau * math.log(9), abs=1e-7)
    assert settling_time(t, y, 0.0, 1.0) == pytest.approx(tau * math.log(50), abs=1e-7)
    assert step_overshoot(y, 0.0, 1.0) == 0.0
    down = 2.0 - 0.5 * second_order(t, 0.5, 10.0)  # from 2 down to 1.5
    assert step_overshoot(down, 2.0, 1.5) == pytest.approx(
        100 * math.exp(-math.pi * 0.5 / math.sqrt(0.75)), abs=1e-3)  # 16.303 %
    up = 0.5 * second_order(t, 0.5, 10.0)
    assert rise_time(t, down, 2.0, 1.5) == pytest.approx(rise_time(t, up, 0.0, 0.5), abs=1e-12)
    assert settling_time(t, down, 2.0, 1.5) == pytest.approx(
        settling_time(t, up, 0.0, 0.5), abs=1e-12)


def test_a_steady_offset_is_not_overshoot():
    """The issue's CTLC joint 3: settled 0.0152 rad past r, never above its own y_f."""
    t = np.linspace(0.0, 5.0, 5001)
    y = 1.0152 * (1 - np.exp(-t / 0.1))
    y_f = settled_value(y)
    assert step_overshoot(y, 0.0, y_f) == 0.0
    assert step_overshoot(y, 0.0, 1.0) == pytest.approx(1.52, abs=1e-6)  # vs the reference


def test_no_step_never_settling_and_never_rising():
    t = np.linspace(0.0, 1.0, 101)
    flat = np.full_like(t, 0.3)
    for f in (lambda: step_overshoot(flat, 0.3, 0.3), lambda: rise_time(t, flat, 0.3, 0.3),
              lambda: settling_time(t, flat, 0.3, 0.3)):
        assert math.isnan(f())
    half = np.where(t > 0.5, 0.5, 0.0)
    assert math.isnan(rise_time(t, half, 0.0, 1.0))  # never reaches 90 %
    assert math.isnan(settling_time(t, np.sin(40 * t), 0.0, 1.0))  # outside at the end
    assert settling_time(t, np.ones_like(t), 0.0, 1.0) == 0.0  # never outside


def test_the_tail_is_the_last_five_percent():
    assert [tail_start(n) for n in (1, 19, 20, 21, 100, 10001)] == [0, 18, 19, 19, 95, 9500]
    y = np.arange(100.0)
    assert settled_value(y) == np.mean(np.arange(95.0, 100.0))


def test_real_traces_against_python_control(paper_suite):
    from gtctlc.analysis.metrics import trace_metrics

    compared = 0
    for tr in paper_suite.traces:
        dt = tr.dt
        for j, rec in enumerate(trace_metrics(tr)):
            y = tr.q[:, j]
            y0, y_f = y[0], settled_value(y)
            info = control.step_info(y - y0, tr.t, yfinal=y_f - y0)
            where = f"{tr.controller}/{rec['joint']}"
            assert rec["overshoot_pct"] == pytest.approx(info["Overshoot"], abs=1e-9), where
            d_rise = rec["rise_time_s"] - info["RiseTime"]
            assert -dt < d_rise < dt, (where, d_rise)
            d_settle = rec["settling_time_s"] - info["SettlingTime"]
            assert -dt < d_settle <= 1e-12, (where, d_settle)
            r = tr.q_d[-1, j]
            assert rec["steady_state_error_rad"] == pytest.approx(
                r - info["SteadyStateValue"] - y0, abs=1e-12), where
            compared += 1
    assert compared == 63  # 3 scenarios × 7 controllers (the six and SMC-sgn) × 3 joints


def test_the_paper_ctc_shows_its_designed_overshoot_out_of_saturation(paper_suite):
    """K_p = ω², K_v = 2ζω with ζ = 0.657655 (6.44 % on the linearised exact model) and ω
    from the torque budget: CTC stays out of saturation and shows 6.44 ± 0.1 % on every
    joint (the former K_p = 100 saturated and gave 5.73 / 6.08 / 6.88 %)."""
    from gtctlc.analysis.metrics import trace_metrics

    zeta = -math.log(0.0644) / math.sqrt(math.pi**2 + math.log(0.0644) ** 2)
    assert 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)) == pytest.approx(6.44)
    for rec in trace_metrics(paper_suite.trace("step", "CTC")):
        assert rec["overshoot_pct"] == pytest.approx(6.44, abs=0.1), rec
        assert rec["saturation_pct"] == 0.0, rec
    for rec in trace_metrics(paper_suite.trace("step", "SMC")):  # critically damped
        assert rec["overshoot_pct"] < 1e-3 and rec["saturation_pct"] == 0.0, rec


def _ramp_on_an_uneven_grid(t0=5.0, R=0.5, seed=0):
    """y = clip((t − t0)/R, 0, 1) sampled on a random, uneven grid from t0 that holds
    t0 + R: linear interpolation between samples of the ramp is the ramp itself."""
    inner = np.random.default_rng(seed).uniform(t0, t0 + 4 * R, 600)
    t = np.unique(np.r_[t0, t0 + R, inner])
    return t, np.clip((t - t0) / R, 0.0, 1.0)


def test_crossings_of_a_ramp_on_an_uneven_grid_that_starts_late():
    """Interpolated crossings are exact on a ramp: 10 → 90 % takes 0.8 R, the 2 % band is
    entered at 0.98 R after t₀ (settling is measured from t₀ = 5 s, not from t = 0), a
    0 → 90 % rise starts at t₀ itself and a 10 → 100 % rise ends where the ramp reaches
    its final value exactly (it never exceeds it)."""
    t, y = _ramp_on_an_uneven_grid()
    assert np.ptp(np.diff(t)) > 0.5 * np.mean(np.diff(t))  # uneven indeed
    assert rise_time(t, y, 0.0, 1.0) == pytest.approx(0.8 * 0.5, abs=1e-12)
    assert settling_time(t, y, 0.0, 1.0) == pytest.approx(0.98 * 0.5, abs=1e-12)
    assert rise_time(t, y, 0.0, 1.0, low=0.0) == pytest.approx(0.9 * 0.5, abs=1e-12)
    assert rise_time(t, y, 0.0, 1.0, high=1.0) == pytest.approx(0.9 * 0.5, abs=1e-12)


def test_a_crossing_between_the_first_two_samples_is_interpolated():
    """y = 0, 0.5, 1, 1 …: 10 % is crossed at t = 0.2 and 90 % at t = 1.8."""
    t = np.arange(10.0)
    y = np.minimum(0.5 * t, 1.0)
    assert rise_time(t, y, 0.0, 1.0) == pytest.approx(1.6, abs=1e-12)
    assert rise_time(t, y, 0.0, 1.0, low=0.3, high=0.4) == pytest.approx(0.2, abs=1e-12)


def test_one_sample_and_no_sample():
    """One sample is a response like any other (its peak, settled if in the band); no
    sample has no overshoot and no settling time."""
    assert step_overshoot(np.array([1.5]), 0.0, 1.0) == 50.0
    assert settling_time(np.array([0.0]), np.array([1.0]), 0.0, 1.0) == 0.0
    assert math.isnan(settling_time(np.array([0.0]), np.array([0.5]), 0.0, 1.0))
    empty = np.array([])
    assert math.isnan(step_overshoot(empty, 0.0, 1.0))
    assert math.isnan(settling_time(empty, empty, 0.0, 1.0))


def test_a_response_on_the_edge_of_the_band_has_settled():
    """|y − y_f| ≤ band: a response that stays exactly on the band's edge (1.25 with a
    band of 0.25, both exact in binary) settled when it got there."""
    t = np.arange(5.0)
    y = np.array([0.0, 1.25, 1.25, 1.25, 1.25])
    assert settling_time(t, y, 0.0, 1.0, band=0.25) == 1.0
    y[-1] = 1.2500001
    assert math.isnan(settling_time(t, y, 0.0, 1.0, band=0.25))
