"""The noise's size in the report and on the console (gtctlc.output.noise), by hand."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.config import load_config
from gtctlc.output.noise import noise_html, noise_line, noise_rows
from gtctlc.study.suite import run_suite

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")


@pytest.fixture(scope="module")
def disturbed():
    cfg = load_config("paper").with_duration(1.0)
    return run_suite(cfg, scenarios=["disturbance"], controllers=["CTC"], workers=1)


def test_noise_std_per_joint_by_hand(disturbed):
    """σ = √(0.4·P_signal), P_signal = mean(τ²) of CTC's 10 s step (paper.toml's
    mean_square): on joint 2 √(0.4·820.6) = 18.12 N·m = 9.72 % of 186.4 N·m."""
    import dataclasses

    from gtctlc.study.experiment import run_one

    exp = disturbed.experiment  # the signal is CTC's step over the config's own 10 s
    own = dataclasses.replace(exp, settings=dataclasses.replace(exp.settings, duration=10.0))
    full = run_one(own, "step", "CTC", exp.robot)[0]
    p_signal = np.mean(full.tau**2, axis=0)
    rows = noise_rows(disturbed)
    assert [r["joint"] for r in rows] == ["joint1", "joint2", "joint3"]
    sigma = np.sqrt(0.4 * p_signal)
    np.testing.assert_allclose([r["signal_power"] for r in rows], p_signal, rtol=1e-12)
    np.testing.assert_allclose([r["std_nm"] for r in rows], sigma, rtol=1e-12)
    np.testing.assert_allclose([r["std_pct_of_limit"] for r in rows],
                               100 * sigma / np.array([97.6, 186.4, 89.4]), rtol=1e-12)
    assert rows[1]["std_nm"] == pytest.approx(18.12, abs=0.01)
    held = disturbed.disturbance  # over 1 s: 100 draws of T_s = 10 ms, each held 10 samples
    np.testing.assert_allclose([r["std_measured_nm"] for r in rows], held.std(axis=0))
    assert np.all(np.abs(held.std(axis=0) / sigma - 1) < 5 * np.sqrt(1 / (2 * 100)))


def test_noise_in_the_report_and_on_the_console(disturbed):
    page = noise_html(disturbed)
    assert "power_of = \"mean_square\"" in page and "σ / effort limit [%]" in page
    assert "18.12" in page
    line = noise_line(disturbed)
    assert line.startswith("The noise's std σ per joint: 4.62, 18.1, 3.18 N·m = 4.74, 9.72, ")
    assert line.endswith("(power_of = mean_square).")


def test_no_noise_no_table():
    result = run_suite(load_config("paper").with_duration(0.05), scenarios=["step"],
                       controllers=["CTC"], workers=1)
    assert noise_rows(result) == [] and noise_html(result) == "" and noise_line(result) == ""
