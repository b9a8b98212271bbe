"""The paper's scenarios: the shared disturbance, the model-error plant, the suite."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from gtctlc.config import load_config, shipped_config
from gtctlc.controllers import CTC, SMC
from gtctlc.sim.disturbance import band_limited_white_noise
from gtctlc.study.experiment import build_experiment
from gtctlc.study.suite import run_suite


@pytest.fixture(scope="module")
def suite():
    cfg = load_config("paper").with_duration(0.5)
    return run_suite(cfg)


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


def test_disturbance_power_is_the_requested_fraction_of_the_signal(suite):
    exp = suite.experiment
    d = exp.config.scenarios.disturbance
    signal = suite.trace("step", d.signal_controller)
    p_signal = np.mean(signal.tau**2, axis=0)
    np.testing.assert_allclose(suite.signal_power, p_signal, rtol=1e-12)
    noise = suite.disturbance
    draws = noise[:: int(round(d.sample_time / exp.settings.control_dt))]
    ratio = np.mean(draws**2, axis=0) / (d.power_fraction * p_signal)
    # mean of m squared Gaussian draws: relative std √(2/m); m = 51 here, allow 4 σ
    assert np.all(np.abs(ratio - 1) < 4 * math.sqrt(2 / draws.shape[0]))


def test_the_same_noise_reaches_every_controller(suite):
    traces = [t for t in suite.traces if t.scenario == "disturbance"]
    assert len(traces) == 6
    for tr in traces:
        np.testing.assert_array_equal(tr.tau_dist, suite.disturbance)
    assert np.any(suite.disturbance != 0)
    for tr in suite.traces:
        if tr.scenario != "disturbance":
            assert not np.any(tr.tau_dist)


def test_same_seed_same_numbers():
    cfg = load_config("paper").with_duration(0.2).with_controllers(["CTC", "GTFSMC"])
    a = run_suite(cfg, scenarios=["disturbance"])
    b = run_suite(cfg, scenarios=["disturbance"])
    for ta, tb in zip(a.traces, b.traces, strict=True):
        np.testing.assert_array_equal(ta.q, tb.q)
    assert repr(a.records) == repr(b.records)  # NaN-safe exact comparison


def test_model_error_plant_differs_while_ctc_smc_keep_the_nominal_model():
    exp = build_experiment(load_config("paper"))
    plant = exp.plant("model_error")
    q = exp.home
    assert not np.allclose(plant.mass_matrix(q), exp.robot.mass_matrix(q))
    assert not np.allclose(plant.gravity(q), exp.robot.gravity(q))
    for name in ("CTC", "SMC"):
        ctrl = exp.controller(name)
        assert isinstance(ctrl, CTC | SMC)
        assert ctrl.model is exp.robot
        np.testing.assert_array_equal(ctrl.model.mass_matrix(q), exp.robot.mass_matrix(q))
    # and the nominal robot itself was not modified by building the plant
    fresh = build_experiment(load_config("paper")).robot
    np.testing.assert_array_equal(fresh.mass_matrix(q), exp.robot.mass_matrix(q))


def test_model_error_degrades_ctc(suite):
    """CTC is exact on the nominal plant and not on the perturbed one."""
    nominal = suite.trace("step", "CTC")
    perturbed = suite.trace("model_error", "CTC")
    assert np.sqrt(np.mean((perturbed.q - nominal.q) ** 2)) > 1e-3


def test_fuzzy_controllers_are_never_handed_a_robot(suite):
    exp = suite.experiment
    for name in ("FSMC", "CTLC", "GTFSMC", "GTCTLC"):
        ctrl = exp.controller(name)
        assert not ctrl.uses_model
        assert not any(type(v).__name__ == "Robot" for v in vars(ctrl).values())


def test_suite_runs_every_scenario_and_controller(suite):
    labels = {t.label for t in suite.traces}
    assert len(labels) == 18 and not suite.failures
    recs = suite.records
    assert len(recs) == 18 * 3 and all(r["status"] == "ok" for r in recs)
    assert set(suite.table.index.get_level_values("scenario")) == {
        "step", "disturbance", "model_error"}


def test_parallel_suite_equals_serial_suite():
    """Two worker processes give the same traces, noise and table as one process."""
    cfg = load_config("paper").with_duration(0.3)
    a = run_suite(cfg, controllers=["SMC", "GTCTLC"], workers=1)
    b = run_suite(cfg, controllers=["SMC", "GTCTLC"], workers=2)
    assert [t.label for t in a.traces] == [t.label for t in b.traces]
    for ta, tb in zip(a.traces, b.traces, strict=True):
        np.testing.assert_array_equal(ta.q, tb.q)
        np.testing.assert_array_equal(ta.tau, tb.tau)
    np.testing.assert_array_equal(a.disturbance, b.disturbance)
    assert repr(a.records) == repr(b.records)


@pytest.mark.parametrize("workers", [1, 2])
def test_diverged_signal_controller_stops_the_disturbance_scenario(tmp_path, workers):
    """Serial and parallel alike: no noise power from a diverged signal run."""
    import tomli_w

    from gtctlc.errors import ConfigError

    data = tomllib.loads(shipped_config("paper").read_text())
    data["controllers"]["CTC"]["kp"] = 1e7  # with no saturation: a sampled-data blow-up
    data["simulation"]["saturate"] = False
    data["simulation"]["duration"] = 0.2
    path = tmp_path / "blowup.toml"
    path.write_text(tomli_w.dumps(data))
    with pytest.raises(ConfigError, match="signal controller 'CTC' diverged"):
        run_suite(load_config(path), controllers=["CTC", "SMC"], workers=workers)


def test_a_run_that_diverges_at_its_first_sample_gives_nan_metrics():
    from gtctlc.output.metrics import METRIC_KEYS, joint_metrics

    empty = np.empty(0)
    m = joint_metrics(empty, empty, empty, empty, empty.astype(bool))
    assert set(m) == set(METRIC_KEYS) and all(math.isnan(v) for v in m.values())
