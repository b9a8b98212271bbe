"""CTC and SMC on the exact model: linear error dynamics, overshoot, chattering."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtctlc.controllers import CTC, SMC
from gtctlc.controllers.ctc import ctc_damping_for_overshoot
from gtctlc.errors import GainError
from gtctlc.output.metrics import trace_metrics
from gtctlc.sim import SimulationSettings, simulate
from gtctlc.sim.reference import RefSample, Sine, Step

from conftest import PUMA_HOME


def second_order_step_error(t, kp, kv):
    """e(t) of ë + kv ė + kp e = 0 with e(0) = 1, ė(0) = 0 (underdamped closed form)."""
    wn = math.sqrt(kp)
    zeta = kv / (2 * wn)
    wd = wn * math.sqrt(1 - zeta**2)
    return np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))


def test_ctc_torque_is_m_times_a_plus_n(puma, rng):
    """The one-RNEA evaluation equals M(q)(q̈_d + K_v ė + K_p e) + N(q, q̇) from CRBA/NLE."""
    ctc = CTC(puma, kp=[100, 80, 60], kv=[13, 12, 11])
    for _ in range(10):
        q, v = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        ref = RefSample(rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3))
        a = ref.a + ctc.kv * (ref.v - v) + ctc.kp * (ref.q - q)
        expected = puma.mass_matrix(q) @ a + puma.nonlinear_effects(q, v)
        np.testing.assert_allclose(ctc.torque(0.0, q, v, ref), expected, atol=1e-9)


def test_ctc_reproduces_linear_error_dynamics(puma):
    """Exact model, no saturation: each joint follows the analytic second-order response.

    The analytic response is continuous-time; the zero-order hold adds an O(control_dt)
    lag (2.7e-3 rad at 1 ms), so the comparison runs the controller at 0.1 ms.
    """
    kp, kv = 100.0, 13.15
    ref = Step(PUMA_HOME, 1.0)
    s = SimulationSettings(duration=2.0, control_dt=1e-4, saturate=False)
    tr = simulate(puma, CTC(puma, kp, kv), ref, s)
    e_expected = second_order_step_error(tr.t, kp, kv)
    for j in range(3):
        np.testing.assert_allclose(tr.e[:, j], e_expected, atol=1e-3, rtol=0)
    zeta = kv / (2 * math.sqrt(kp))
    os_expected = 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    assert os_expected == pytest.approx(6.44, abs=0.01)  # the paper's CTC figure
    for rec in trace_metrics(tr):
        assert rec["overshoot_pct"] == pytest.approx(os_expected, abs=0.1)


def test_ctc_tracks_a_sine_on_the_exact_model(puma):
    ref = Sine(PUMA_HOME + 0.3, amplitude=0.2, frequency=0.5)
    tr = simulate(puma, CTC(puma), ref, SimulationSettings(duration=3.0, saturate=False),
                  q0=ref.start)
    assert np.max(np.abs(tr.e[1000:])) < 2e-3


def test_damping_for_overshoot_inverts_the_formula():
    kv = ctc_damping_for_overshoot(100.0, 6.44)
    zeta = kv / 20.0
    assert 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)) == pytest.approx(6.44)


def test_smc_tracks_the_step(puma):
    ref = Step(PUMA_HOME, 1.0)
    tr = simulate(puma, SMC(puma), ref, SimulationSettings(duration=4.0))
    for rec in trace_metrics(tr):
        assert abs(rec["steady_state_error_rad"]) < 1e-3
        assert rec["settling_time_s"] < 3.0


def test_smc_sgn_chatters_more_than_sat(puma):
    ref = Step(PUMA_HOME, 1.0)
    s = SimulationSettings(duration=2.0)
    sat = trace_metrics(simulate(puma, SMC(puma, phi=1.0), ref, s))
    sgn = trace_metrics(simulate(puma, SMC(puma, phi=0.0, name="SMC-sgn"), ref, s))
    for a, b in zip(sat, sgn, strict=True):
        assert b["chattering"] > 10 * a["chattering"]


@pytest.mark.parametrize("kwargs, match", [
    (dict(kp=0.0), r"kp \[1/s²\] = \[0.0, 0.0, 0.0\] must be finite and > 0"),
    (dict(kp=-5.0), r"kp.*-5.0"),
    (dict(kv=[1.0, 2.0]), r"kv.*has 2 values; expected a scalar or 3 values"),
    (dict(kv=float("nan")), r"kv.*nan"),
])
def test_bad_ctc_gains(puma, kwargs, match):
    with pytest.raises(GainError, match=match):
        CTC(puma, **kwargs)


def test_smc_rejects_negative_phi_but_accepts_zero(puma):
    SMC(puma, phi=0.0)
    with pytest.raises(GainError, match=r"phi.*≥ 0"):
        SMC(puma, phi=-0.1)
