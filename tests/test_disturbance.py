"""The disturbance of scenario 2: Simulink's band-limited white noise and its power."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtctlc.config import load_config
from gtctlc.sim.disturbance import band_limited_white_noise, noise_power, signal_power
from gtctlc.study.suite import run_suite

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")


def test_band_limited_white_noise_has_simulink_semantics():
    """Held for T_s, variance = power / T_s, independent draws between holds."""
    dt, ts = 1e-3, 1e-2
    power = np.array([0.5, 2.0])
    x = band_limited_white_noise(200001, dt, ts, power, np.random.default_rng(1))
    assert x.shape == (200001, 2)
    held = x[:-1].reshape(-1, 10, 2)
    assert np.all(held == held[:, :1, :])  # constant within each sample time
    draws = held[:, 0, :]  # 20000 independent draws per joint
    var = power / ts
    # sample variance of m Gaussian draws has relative std √(2/m) ≈ 1 %: allow 5 σ
    tol = 5 * math.sqrt(2 / draws.shape[0])
    np.testing.assert_allclose(draws.var(axis=0) / var, 1.0, atol=tol)
    assert abs(np.corrcoef(draws[:-1, 0], draws[1:, 0])[0, 1]) < 5 / math.sqrt(draws.shape[0])


def test_the_noise_power_formula():
    """power = power_fraction · P_signal · T_s, P_signal the mean-square torque per joint."""
    tau = np.array([[1.0, -2.0], [3.0, 2.0]])
    p_signal = signal_power(tau)
    np.testing.assert_allclose(p_signal, [5.0, 4.0])
    np.testing.assert_allclose(noise_power(p_signal, 0.4, 0.01), [0.02, 0.016])


def test_the_suite_and_the_sweep_use_the_same_noise_power():
    from gtctlc.study.cache import build_and_cache
    from gtctlc.study.sweep import signal_noise_power

    cfg = load_config("paper").with_duration(0.2).with_controllers(["CTC", "SMC"])
    suite = run_suite(cfg, scenarios=["step", "disturbance"])
    d = cfg.scenarios.disturbance
    expected = noise_power(suite.signal_power, d.power_fraction, d.sample_time)
    assert signal_noise_power(build_and_cache(cfg)) == tuple(float(x) for x in expected)
