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
    p_signal = signal_power(tau, "mean_square")
    np.testing.assert_allclose(p_signal, [5.0, 4.0])
    np.testing.assert_allclose(noise_power(p_signal, 0.4, 0.01), [0.02, 0.016])


def test_power_of_variance_by_hand():
    """variance: Σ(τ − τ̄)²/N per joint, by hand; the mean square minus the mean²."""
    tau = np.array([[1.0, -2.0, 5.0], [3.0, 2.0, 5.0], [8.0, 0.0, 5.0], [0.0, 4.0, 5.0]])
    # joint 1: mean 3, deviations −2, 0, 5, −3 → (4 + 0 + 25 + 9)/4 = 9.5
    # joint 2: mean 1, deviations −3, 1, −1, 3 → (9 + 1 + 1 + 9)/4 = 5
    # joint 3: constant: no variation, whatever its size
    np.testing.assert_allclose(signal_power(tau, "variance"), [9.5, 5.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(signal_power(tau, "mean_square"),
                               [(1 + 9 + 64 + 0) / 4, (4 + 4 + 0 + 16) / 4, 25.0])


def test_power_of_is_checked():
    from gtctlc.config import parse_config
    from gtctlc.errors import ArgumentError, ConfigError

    with pytest.raises(ArgumentError, match="power_of = 'rms': expected one of variance"):
        signal_power(np.zeros((3, 1)), "rms")
    with pytest.raises(ConfigError, match=r"scenarios.disturbance.power_of = 'varience' "
                                          r"\(did you mean 'variance'\?\); expected one "
                                          "of: mean_square, variance"):
        parse_config({"robot": {"urdf": "puma560_3dof.urdf"},
                      "scenarios": {"disturbance": {"power_of": "varience"}}})


def test_paper_toml_states_the_mean_square_and_the_default_is_the_variance(paper_suite):
    """paper.toml keeps its numbers (mean square, stated); a config that says nothing gets
    the variance: the noise std of joint j is √(0.4·var τ_j), τ the signal run's torque."""
    from gtctlc.config import parse_config

    assert load_config("paper").scenarios.disturbance.power_of == "mean_square"
    assert parse_config({"robot": {"urdf": "x.urdf"}}).scenarios.disturbance.power_of == \
        "variance"
    tau = paper_suite.trace("step", "CTC").tau  # the signal run, over the config's 10 s
    np.testing.assert_array_equal(paper_suite.signal_power, np.mean(tau**2, axis=0))
    # joint 2's mean square is mostly gravity's constant torque: the variance is 16 %
    ratio = np.var(tau[:, 1]) / paper_suite.signal_power[1]
    assert 0.15 < ratio < 0.17, ratio


def test_the_suite_and_the_sweep_use_the_same_noise_power():
    from gtctlc.study.cache import build_and_cache
    from gtctlc.study.sweep import signal_noise_power

    cfg = load_config("paper").with_duration(0.2).with_controllers(["CTC", "SMC"])
    suite = run_suite(cfg, scenarios=["step", "disturbance"])
    d = cfg.scenarios.disturbance
    expected = noise_power(suite.signal_power, d.power_fraction, d.sample_time)
    assert signal_noise_power(build_and_cache(cfg)) == tuple(float(x) for x in expected)


def _with_gain(cfg, name, key, factor):
    import dataclasses

    cc = cfg.controller(name)
    gains = {**cc.gains, key: [factor * float(x) for x in cc.gains[key]]}
    return dataclasses.replace(cfg, controllers=tuple(
        dataclasses.replace(c, gains=gains) if c.name == name else c for c in cfg.controllers))


def test_the_signal_power_is_run_once_per_process_and_config(monkeypatch):
    """signal_power_of keeps P_signal per process, keyed by what the run depends on: a
    second experiment of the config, a --duration override, another seed or another
    controller's gains hit; a changed gain of the signal controller misses."""
    import dataclasses

    from gtctlc.study import experiment
    from gtctlc.study.experiment import build_experiment
    from gtctlc.study.noise import signal_power_of

    paper = load_config("paper").with_controllers(["CTC", "SMC"])
    base = dataclasses.replace(paper, simulation=dataclasses.replace(
        paper.simulation, duration=0.25))  # its own horizon: 0.25 s
    base = _with_gain(base, "CTC", "kp", 1.0123)  # a config no other test has kept
    exp = build_experiment(base)
    fresh_run = experiment.run_one
    fresh = np.mean(fresh_run(exp, "step", "CTC", exp.robot)[0].tau ** 2, axis=0)
    made = []
    monkeypatch.setattr(experiment, "run_one", lambda *a, **k: made.append(a[1:3]) or
                        fresh_run(*a, **k))
    first = signal_power_of(exp)
    assert made == [("step", "CTC")] and np.array_equal(first, fresh)
    first[:] = 0.0  # the caller's copy
    for same in (base, base.with_duration(0.1), dataclasses.replace(base, seed=7, name="x"),
                 _with_gain(base, "SMC", "k", 2.0)):
        assert np.array_equal(signal_power_of(build_experiment(same)), fresh)
    assert len(made) == 1
    changed = build_experiment(_with_gain(base, "CTC", "kv", 1.1))
    power = signal_power_of(changed)
    assert len(made) == 2 and not np.array_equal(power, fresh)
    np.testing.assert_array_equal(power, np.mean(
        fresh_run(changed, "step", "CTC", changed.robot)[0].tau ** 2, axis=0))


def test_a_shorter_run_sees_the_same_noise_as_the_configs_own_horizon(paper_suite):
    """DESIGN: the signal is measured once per config over its own horizon, never over a
    --duration override; a 3 s run gets the first 3 s of the 10 s run's noise."""
    cfg = load_config("paper").with_duration(3.0)
    short = run_suite(cfg, scenarios=["disturbance"], controllers=["CTC", "GTFSMC"],
                      workers=1)
    full = paper_suite.disturbance
    assert short.disturbance.shape == (3001, 3) and full.shape == (10001, 3)
    np.testing.assert_array_equal(short.disturbance, full[:3001])
    np.testing.assert_array_equal(short.signal_power, paper_suite.signal_power)
    # the power is CTC's mean-square torque over the 10 s step, and the std its √(0.4·P)
    tau = paper_suite.trace("step", "CTC").tau
    np.testing.assert_allclose(paper_suite.signal_power, np.mean(tau**2, axis=0), rtol=1e-12)
    np.testing.assert_allclose(np.sqrt(0.4 * paper_suite.signal_power),
                               [4.6232, 18.1174, 3.1837], atol=5e-4)  # the memo's numbers


def test_a_given_signal_power_is_used_as_is():
    """scenarios.disturbance.signal_power: no signal run; Simulink's noise by hand."""
    import dataclasses

    cfg = load_config("paper").with_duration(0.5)
    p = [1.0, 4.0, 9.0]
    d = dataclasses.replace(cfg.scenarios.disturbance, signal_power=p)
    cfg = dataclasses.replace(cfg, scenarios=dataclasses.replace(cfg.scenarios, disturbance=d))
    result = run_suite(cfg, scenarios=["disturbance"], controllers=["SMC"], workers=1)
    draws = np.random.default_rng(cfg.seed).standard_normal((51, 3))  # 501 samples / 10
    expected = np.repeat(draws * np.sqrt(0.4 * np.array(p)), 10, axis=0)[:501]
    np.testing.assert_allclose(result.disturbance, expected, rtol=1e-12)
    assert [t.controller for t in result.traces] == ["SMC"]  # CTC never ran


@pytest.mark.parametrize("value, match", [
    ([1.0, -2.0, 3.0], r"signal_power \[N²·m²\] = \[1.0, -2.0, 3.0\] must be finite and ≥ 0"),
    ([1.0, 2.0], r"signal_power \[N²·m²\] has 2 values; expected a scalar or 3 values")])
def test_a_bad_signal_power_is_a_config_error(value, match):
    import dataclasses

    from gtctlc.errors import ConfigError

    cfg = load_config("paper").with_duration(0.1)
    d = dataclasses.replace(cfg.scenarios.disturbance, signal_power=value)
    cfg = dataclasses.replace(cfg, scenarios=dataclasses.replace(cfg.scenarios, disturbance=d))
    with pytest.raises(ConfigError, match=match):
        run_suite(cfg, scenarios=["disturbance"], controllers=["SMC"], workers=1)


def test_the_run_folders_config_carries_the_power_and_reproduces_the_noise(tmp_path):
    from gtctlc.cli import main

    out = tmp_path / "run"
    assert main(["run", "paper", "--duration", "0.3", "--scenarios", "disturbance",
                 "--controllers", "SMC", "--no-figures", "--no-animations", "--quiet",
                 "--out", str(out)]) == 0
    saved = np.load(out / "traces" / "disturbance.npz")
    again = load_config(out / "config.toml")
    np.testing.assert_array_equal(again.scenarios.disturbance.signal_power,
                                  saved["signal_power"])
    rerun = run_suite(again, scenarios=["disturbance"], controllers=["SMC"], workers=1)
    np.testing.assert_array_equal(rerun.disturbance, saved["tau_dist"])


def test_the_variance_sets_the_noise_of_a_config_that_says_nothing():
    """A config without power_of: P_signal = var τ of the signal run, the noise's variance
    0.4·P_signal (its sample variance within 5 σ of it)."""
    from gtctlc.config import parse_config

    data = load_config("paper").to_dict()
    del data["scenarios"]["disturbance"]["power_of"]
    data["simulation"]["duration"] = 2.0
    data["controllers"] = {"order": ["CTC"], "CTC": data["controllers"]["CTC"]}
    cfg = parse_config(data, source=load_config("paper").source)
    result = run_suite(cfg, scenarios=["step", "disturbance"], workers=1)
    tau = result.trace("step", "CTC").tau
    expected = np.mean((tau - tau.mean(axis=0)) ** 2, axis=0)
    np.testing.assert_allclose(result.signal_power, expected, rtol=1e-12)
    draws = result.disturbance[::10]  # one per sample time T_s = 10 ms: 201 draws
    tol = 5 * math.sqrt(2 / draws.shape[0])
    np.testing.assert_allclose(draws.var(axis=0) / (0.4 * expected), 1.0, atol=tol)
