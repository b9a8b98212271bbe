"""Metrics of a trace: errors, effort, post-transient chattering, saturation and speed,
against closed forms (the step-response metrics themselves: tests/test_stepinfo.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtctlc.analysis.metrics import (
    METRIC_KEYS,
    joint_metrics,
    metrics_table,
    post_transient_start,
)
from gtctlc.sim.trace import Trace


def test_errors_and_effort_closed_forms():
    t = np.linspace(0.0, 2.0, 20001)
    q_d = np.ones_like(t)
    q = 1 - np.exp(-t)  # e = exp(−t)
    tau = 3.0 * np.ones_like(t)
    m = joint_metrics(t, q, q_d, tau)
    assert m["iae"] == pytest.approx(1 - math.exp(-2), rel=1e-7)
    assert m["itae"] == pytest.approx(1 - 3 * math.exp(-2), rel=1e-6)
    assert m["rms_error_rad"] == pytest.approx(math.sqrt((1 - math.exp(-4)) / 4), rel=1e-4)
    assert m["steady_state_error_rad"] == pytest.approx(
        np.mean(np.exp(-t[-1001:])), rel=1e-12)
    assert m["peak_torque_nm"] == 3.0
    assert m["effort"] == pytest.approx(9.0 * 2.0, rel=1e-9)


def _ramp_run(T: float, chatter_after: bool):
    """q ramps 0 → 1 over 1 s, then holds: it enters the ±2 % band at t = 0.98 s. τ
    alternates ±3 N·m sample by sample either before or after that, smooth elsewhere."""
    t = np.arange(0.0, T + 5e-4, 1e-3)
    q = np.clip(t, 0.0, 1.0)
    tau = 0.5 * np.sin(t)
    sign = np.where(np.arange(t.size) % 2 == 0, 3.0, -3.0)
    window = t >= 0.98 if chatter_after else t < 0.98
    tau = np.where(window, sign, tau)
    return t, q, np.ones_like(t), tau


@pytest.mark.parametrize("T", [2.0, 10.0])
def test_chattering_is_measured_after_the_settling_time(T):
    """DESIGN: a long quiet tail must not dilute a chattering steady state, nor a
    chattering transient inflate a quiet one; the window starts at the settling time."""
    t, q, q_d, tau = _ramp_run(T, chatter_after=True)
    m = joint_metrics(t, q, q_d, tau)
    assert m["settling_time_s"] == pytest.approx(0.98, abs=1e-9)
    assert m["chattering"] == pytest.approx(6.0, rel=1e-12)  # |Δτ| = 6 every step
    k0 = post_transient_start(t, m["settling_time_s"])
    assert t[k0] == pytest.approx(0.98, abs=1e-9)
    assert m["torque_tv_per_s"] == pytest.approx(6.0 * (t.size - 1 - k0) / (t[-1] - t[k0]))
    t, q, q_d, tau = _ramp_run(T, chatter_after=False)
    quiet = joint_metrics(t, q, q_d, tau)
    assert quiet["chattering"] < 1e-3  # the transient's ±3 N·m does not count


def test_the_window_of_a_joint_that_never_settles_is_the_second_half():
    t = np.linspace(0.0, 2.0, 2001)
    q = 0.5 + 0.4 * np.sin(7 * t)  # never settles
    tau = np.where(t < 1.0, 0.0, np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0))
    m = joint_metrics(t, q, np.ones_like(t), tau)
    assert math.isnan(m["settling_time_s"])
    assert post_transient_start(t, math.nan) == 1000
    assert m["chattering"] == pytest.approx(2.0, rel=1e-12)


def test_saturation_and_velocity_limit_shares():
    t = np.linspace(0.0, 1.0, 1001)
    v = np.where(t < 0.25, 3.0, 0.5)  # over 2 rad/s on the first 250 samples
    sat = t < 0.1
    m = joint_metrics(t, t, np.ones_like(t), np.ones_like(t), sat, v, 2.0)
    assert m["saturation_pct"] == pytest.approx(100 * 100 / 1001)
    assert m["velocity_limit_pct"] == pytest.approx(100 * 250 / 1001)
    for limit in (None, 0.0, math.inf):  # no URDF limit: not measured
        assert math.isnan(joint_metrics(t, t, t, t, sat, v, limit)["velocity_limit_pct"])


def test_zero_and_downward_steps():
    t = np.linspace(0.0, 3.0, 3001)
    still = joint_metrics(t, 0.2 + 1e-6 * np.sin(t), np.full_like(t, 0.2), np.zeros_like(t))
    for key in ("overshoot_pct", "overshoot_vs_reference_pct", "rise_time_s",
                "settling_time_s"):
        assert math.isnan(still[key]), key  # no step commanded: no step metrics
    assert abs(still["steady_state_error_rad"]) < 1e-6
    down = 1.0 - 0.98 * (1 - np.exp(-t / 0.2))  # 1 → 0.02 (r = 0): settles short of r
    m = joint_metrics(t, down, np.zeros_like(t), np.zeros_like(t))
    # the tail still creeps by e^{-14}: its last samples pass the tail mean by ~1e-5 %
    assert m["overshoot_pct"] < 1e-4 and m["overshoot_vs_reference_pct"] == 0.0
    assert m["rise_time_s"] == pytest.approx(0.2 * math.log(9), abs=2e-3)
    assert m["steady_state_error_rad"] == pytest.approx(-0.02, abs=1e-4)


def test_a_run_that_diverges_at_its_first_sample_gives_nan_metrics():
    from gtctlc.analysis.metrics import joint_metrics

    empty = np.empty(0)
    m = joint_metrics(empty, empty, empty, empty, empty.astype(bool))
    assert set(m) == set(METRIC_KEYS) and all(math.isnan(v) for v in m.values())


# ---------------------------------------------------------------------- random signals
def _trapezoid_by_hand(y, t):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_metrics_of_random_signals_against_numpy(seed):
    """Random e, τ (never settling: the window is the second half): RMS, mean-abs (as
    ∫|e|), totals, chattering as RMS of Δτ and TV as Σ|Δτ| per second, by hand; RMS and
    mean |Δτ| differ for these signals, so one cannot pass for the other."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(200, 900))
    t = np.sort(rng.uniform(0.0, 3.0, n))
    t[0] = 0.0
    q_d = np.ones(n)
    q = rng.normal(0.5, 0.3, n)
    tau = rng.normal(0.0, 5.0, n) * rng.choice([0.1, 1.0, 4.0], n)
    sat = rng.uniform(size=n) < 0.3
    m = joint_metrics(t, q, q_d, tau, sat)
    e = q_d - q
    assert math.isnan(m["settling_time_s"])
    d = np.diff(tau[n // 2:])
    assert m["chattering"] == pytest.approx(np.sqrt(np.mean(d**2)), rel=1e-12)
    assert m["chattering"] > 1.05 * np.mean(np.abs(d))
    assert m["torque_tv_per_s"] == pytest.approx(np.abs(d).sum() / (t[-1] - t[n // 2]),
                                                 rel=1e-12)
    assert m["rms_error_rad"] == pytest.approx(np.sqrt(np.mean(e**2)), rel=1e-12)
    assert m["rms_error_rad"] > 1.01 * np.mean(np.abs(e))
    assert m["iae"] == pytest.approx(_trapezoid_by_hand(np.abs(e), t), rel=1e-12)
    assert m["itae"] == pytest.approx(_trapezoid_by_hand(t * np.abs(e), t), rel=1e-12)
    assert m["effort"] == pytest.approx(_trapezoid_by_hand(tau**2, t), rel=1e-12)
    assert m["peak_torque_nm"] == np.max(np.abs(tau))
    tail = n - math.ceil(0.05 * n)
    assert m["steady_state_error_rad"] == pytest.approx(np.mean(e[tail:]), rel=1e-12)
    assert m["saturation_pct"] == pytest.approx(100 * np.count_nonzero(sat) / n, rel=1e-12)


@pytest.mark.parametrize("direction", [1.0, -1.0], ids=["up", "down"])
def test_chattering_window_from_the_settling_time_on_random_torque(direction):
    """q ramps y₀ → y₀ ± 1 in D = 1.0003 s (enters the 2 % band at 0.98·D = 0.98029 s,
    between samples 980 and 981); τ random: chattering and TV over samples 981 … N by
    hand, upward and downward alike."""
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 2.0 + 5e-4, 1e-3)
    q = 0.3 + direction * np.clip(t / 1.0003, 0.0, 1.0)
    tau = rng.normal(0.0, 2.0, t.size) ** 3
    m = joint_metrics(t, q, np.full_like(t, q[-1]), tau)
    assert m["settling_time_s"] == pytest.approx(0.98 * 1.0003, abs=1e-9)
    assert m["rise_time_s"] == pytest.approx(0.8 * 1.0003, abs=1e-9)
    assert m["overshoot_pct"] == 0.0
    d = np.diff(tau[981:])
    assert m["chattering"] == pytest.approx(np.sqrt(np.mean(d**2)), rel=1e-12)
    assert m["torque_tv_per_s"] == pytest.approx(np.abs(d).sum() / (t[-1] - t[981]),
                                                 rel=1e-12)


def test_a_downward_step_overshoot_is_measured_downward():
    """1 → 0 with a 20 % dip below 0: overshoot 20 %, and none for the same dip upward."""
    t = np.linspace(0.0, 2.0, 2001)
    dip = 0.2 * np.sin(np.pi * np.clip(t - 0.5, 0.0, 0.5) / 0.5)
    down = np.where(t < 0.5, 1.0 - 2 * t, 0.0) - dip
    m = joint_metrics(t, down, np.zeros_like(t), np.zeros_like(t))
    assert m["overshoot_pct"] == pytest.approx(20.0, abs=1e-3)
    assert m["overshoot_vs_reference_pct"] == pytest.approx(20.0, abs=1e-3)
    up = np.where(t < 0.5, 1.0 - 2 * t, 0.0) + dip  # the bump stays on the start's side
    assert joint_metrics(t, up, np.zeros_like(t), np.zeros_like(t))["overshoot_pct"] == 0.0


def test_velocity_limits_come_from_the_trace_settings():
    t = np.linspace(0.0, 1.0, 11)
    arr = np.zeros((11, 2))
    v = np.column_stack([np.full(11, 3.0), np.full(11, 1.0)])
    tr = Trace(t=t, q=arr, v=v, q_d=arr + 1, v_d=arr, tau_cmd=arr, tau=arr, tau_dist=arr,
               saturated=arr.astype(bool), controller="X", scenario="step",
               joint_names=["a", "b"], settings={"velocity_limits": [2.0, 2.0]})
    assert [r["velocity_limit_pct"] for r in metrics_table([tr])] == [100.0, 0.0]


def test_a_run_that_starts_late():
    """On t = 5 … 7 s (steps of 0.25 s, exact in binary): the post-transient window
    starts at the first sample at or after t₀ + the settling time, ITAE weighs the
    error by the time since t₀ (∫₀² s·1 ds = 2 for e ≡ 1), and no saturation flags mean
    0 % saturated."""
    t = 5.0 + 0.25 * np.arange(9)
    assert post_transient_start(t, 0.5) == 2
    assert post_transient_start(t, 0.6) == 3
    assert post_transient_start(t, 0.0) == 0
    m = joint_metrics(t, np.zeros(9), np.ones(9), np.zeros(9))
    assert m["iae"] == pytest.approx(2.0, abs=1e-12)
    assert m["itae"] == pytest.approx(2.0, abs=1e-12)
    assert m["saturation_pct"] == 0.0


def test_one_increment_in_the_window():
    """Three samples of a joint with no step: the window is the second half (samples
    1 and 2), one increment Δτ = 4 − 1 = 3 N·m over 0.5 s: RMS 3, TV 6 N·m/s."""
    t = np.array([0.0, 0.5, 1.0])
    m = joint_metrics(t, np.zeros(3), np.zeros(3), np.array([0.0, 1.0, 4.0]))
    assert math.isnan(m["settling_time_s"])
    assert m["chattering"] == pytest.approx(3.0, abs=1e-12)
    assert m["torque_tv_per_s"] == pytest.approx(6.0, abs=1e-12)


# ---------------------------------------------------------- chattering over the transient
def test_transient_chattering_tells_switching_from_a_fast_smooth_torque():
    """Two transients of the same ramp (settles at 0.98 s): a smooth torque that sweeps
    ±50 N·m five times in 0.98 s (large Δτ, Δ²τ of order τ''·dt²) and one switching
    between ±3 N·m every sample (Δ²τ = ±12 = 4·3 N·m); the post-transient window is quiet
    in both."""
    t, q, q_d, _ = _ramp_run(2.0, chatter_after=True)
    k0 = 980
    smooth = np.where(t < 0.98, 50.0 * np.sin(2 * np.pi * t / 0.196), 0.0)
    m = joint_metrics(t, q, q_d, smooth)
    assert post_transient_start(t, m["settling_time_s"]) == k0
    assert m["transient_torque_tv_per_s"] > 900.0  # 4·50 N·m per 0.196 s period: 1020
    # (2π/0.196)²·50·dt²/√2 = 0.036 N·m, and one kink at 0.98 s (|Δ²τ| ≈ 1.6 N·m)
    assert m["transient_torque_d2_rms"] < 0.1
    switching = np.where(t < 0.98, np.where(np.arange(t.size) % 2 == 0, 3.0, -3.0), 0.0)
    s = joint_metrics(t, q, q_d, switching)
    d2 = [switching[k + 2] - 2 * switching[k + 1] + switching[k] for k in range(k0 - 1)]
    assert s["transient_torque_d2_rms"] == pytest.approx(math.sqrt(np.mean(np.square(d2))))
    assert s["transient_torque_d2_rms"] == pytest.approx(12.0, rel=2e-3)  # the last Δ² ends at 0
    assert s["torque_d2_rms"] == 0.0 and m["torque_d2_rms"] == 0.0  # after it: flat


def test_a_transient_with_no_sample_before_the_settling_time():
    t = np.linspace(0.0, 1.0, 11)
    m = joint_metrics(t, np.ones(11), np.ones(11), np.arange(11.0))  # no step: first half
    assert post_transient_start(t, math.nan) == 5
    assert m["transient_torque_tv_per_s"] == pytest.approx(5.0 / 0.5)  # Σ|Δτ| = 5 in 0.5 s
    assert m["transient_torque_d2_rms"] == 0.0  # a ramp has no second difference
    one = joint_metrics(np.array([0.0, 1.0]), np.zeros(2), np.zeros(2), np.array([0.0, 1.0]))
    assert one["transient_torque_tv_per_s"] == 1.0  # k0 = 1: one increment in 1 s
    assert math.isnan(one["transient_torque_d2_rms"])  # no second difference in 2 samples


@pytest.fixture(scope="module")
def real_runs():
    """Real 1.5 s step runs of the PUMA: a smooth law (FSMC) and SMC with φ = 0 (sgn)."""
    import tomllib
    import warnings

    from gtctlc.config import parse_config, shipped_config
    from gtctlc.study.suite import run_suite

    data = tomllib.loads(shipped_config("paper").read_text())
    smc = data["controllers"]["SMC"]
    data["controllers"]["sgn"] = {"type": "SMC", "lam": smc["lam"], "k": smc["k"], "phi": 0.0}
    data["controllers"]["order"] = ["FSMC", "sgn"]
    data["simulation"]["duration"] = 1.5
    data["scenarios"]["disturbance"]["signal_controller"] = "sgn"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cfg = parse_config(data, source=shipped_config("paper"))
        return run_suite(cfg, scenarios=["step"]).traces


def test_transient_chattering_by_a_plain_loop_on_real_runs(real_runs):
    """Σ|Δτ| per second and RMS Δ²τ before the settling time, and RMS Δ²τ after it, by
    a loop over the samples of each real trace."""
    for tr in real_runs:
        for j, rec in enumerate(metrics_table([tr])):
            tau, t = tr.tau[:, j], tr.t
            k0 = next((k for k in range(t.size) if t[k] >= rec["settling_time_s"] - 1e-12),
                      t.size // 2) if math.isfinite(rec["settling_time_s"]) else t.size // 2
            tv = sum(abs(tau[k + 1] - tau[k]) for k in range(k0)) / (t[k0] - t[0])
            before = [tau[k + 2] - 2 * tau[k + 1] + tau[k] for k in range(k0 - 1)]
            after = [tau[k + 2] - 2 * tau[k + 1] + tau[k] for k in range(k0, t.size - 2)]
            assert rec["transient_torque_tv_per_s"] == pytest.approx(tv, rel=1e-9)
            assert rec["transient_torque_d2_rms"] == pytest.approx(
                math.sqrt(sum(x * x for x in before) / len(before)), rel=1e-9)
            assert rec["torque_d2_rms"] == pytest.approx(
                math.sqrt(sum(x * x for x in after) / len(after)), rel=1e-9)
    fsmc, sgn = (metrics_table([tr]) for tr in real_runs)
    # K·sgn(S) switches by ±K: |Δ²τ| up to 4K (K = 78, 117, 68 N·m); FSMC's Δ²τ is at
    # most 0.6 N·m (joint 2, whose fuzzy term sits on its plateau part of the transient)
    for a, b in zip(fsmc, sgn, strict=True):
        assert b["transient_torque_d2_rms"] > 200.0 > 300 * a["transient_torque_d2_rms"]
        assert b["torque_d2_rms"] > 200.0 > 1e4 * a["torque_d2_rms"]


# ---------------------------------------------------------------------- tracking metrics
def test_ise_and_max_error_closed_forms():
    """e = e^(−t) on [0, 2]: ISE = ∫e² = (1 − e^(−4))/2, max |e| = 1 (at t = 0)."""
    t = np.linspace(0.0, 2.0, 20001)
    m = joint_metrics(t, 1 - np.exp(-t), np.ones_like(t), np.zeros_like(t))
    assert m["ise"] == pytest.approx((1 - math.exp(-4)) / 2, rel=1e-7)
    assert m["max_abs_error_rad"] == 1.0
    down = joint_metrics(t, np.sin(3 * t), np.zeros_like(t), np.zeros_like(t))
    assert down["max_abs_error_rad"] == pytest.approx(1.0, abs=1e-7)  # |sin| peaks at π/6


@pytest.fixture(scope="module")
def tracking_trace(puma):
    """CTC on the exact PUMA tracking a sum of sines from rest at home for 0.5 s."""
    from gtctlc.controllers.ctc import CTC
    from gtctlc.sim.engine import simulate
    from gtctlc.sim.periodic import SumOfSines
    from gtctlc.sim.settings import SimulationSettings

    from conftest import PUMA_HOME

    ref = SumOfSines(PUMA_HOME, [[0.2, 0.1, 0.2], 0.05], [0.5, 2.0])
    ctc = CTC(puma, kp=[20.0, 30.0, 40.0], kv=[6.0, 8.0, 10.0])
    return simulate(puma, ctc, ref, SimulationSettings(duration=0.5, control_dt=1e-3),
                    q0=PUMA_HOME + [0.01, -0.02, 0.0])  # off the reference: e ≠ 0


def test_tracking_metrics_against_plain_loops_on_a_real_trace(tracking_trace):
    """ISE, IAE, ITAE (trapezoids by hand), RMS, max |e| and effort, sample by sample; the
    step metrics are NaN on every joint of a sum of sines, and the record names it."""
    tr = tracking_trace
    assert tr.settings["reference"]["kind"] == "sines"
    records = metrics_table([tr])
    for j, rec in enumerate(records):
        e, tau, t = tr.q_d[:, j] - tr.q[:, j], tr.tau[:, j], tr.t
        ise = iae = itae = effort = 0.0
        for k in range(t.size - 1):
            h = t[k + 1] - t[k]
            ise += 0.5 * (e[k] ** 2 + e[k + 1] ** 2) * h
            iae += 0.5 * (abs(e[k]) + abs(e[k + 1])) * h
            itae += 0.5 * ((t[k] - t[0]) * abs(e[k]) + (t[k + 1] - t[0]) * abs(e[k + 1])) * h
            effort += 0.5 * (tau[k] ** 2 + tau[k + 1] ** 2) * h
        rms = math.sqrt(sum(x * x for x in e) / e.size)
        assert rec["reference"] == "sines"
        assert rec["ise"] == pytest.approx(ise, rel=1e-12)
        assert rec["iae"] == pytest.approx(iae, rel=1e-12)
        assert rec["itae"] == pytest.approx(itae, rel=1e-12)
        assert rec["effort"] == pytest.approx(effort, rel=1e-12)
        assert rec["rms_error_rad"] == pytest.approx(rms, rel=1e-12)
        assert rec["max_abs_error_rad"] == max(abs(x) for x in e)
        for key in ("overshoot_pct", "overshoot_vs_reference_pct", "rise_time_s",
                    "settling_time_s"):
            assert math.isnan(rec[key]), key
    assert max(r["max_abs_error_rad"] for r in records) >= 0.02  # it did start off


def test_step_metrics_stay_for_a_point_to_point_move_and_an_unlabelled_trace():
    """A trapezoid ends at rest on its goal: the step metrics describe it. A trace that
    does not say its reference (an old .npz) is read as a step."""
    t = np.linspace(0.0, 3.0, 3001)
    q_d = np.clip(t, 0.0, 1.0)
    arr = np.column_stack([q_d, q_d])
    q = arr * 0.98
    base = dict(t=t, q=q, v=arr * 0, q_d=arr, v_d=arr * 0, tau_cmd=arr * 0, tau=arr * 0,
                tau_dist=arr * 0, saturated=arr.astype(bool), controller="X",
                scenario="step", joint_names=["a", "b"])
    for settings, kind in (({"reference": {"kind": "trapezoid"}}, "trapezoid"), ({}, "step")):
        rec = metrics_table([Trace(**base, settings=settings)])[0]
        assert rec["reference"] == kind
        assert rec["steady_state_error_rad"] == pytest.approx(0.02, rel=1e-9)
        assert rec["rise_time_s"] == pytest.approx(0.8, abs=2e-3)
    rec = metrics_table([Trace(**base, settings={"reference": {"kind": "circle"}})])[0]
    assert math.isnan(rec["rise_time_s"]) and rec["max_abs_error_rad"] == pytest.approx(0.02)
