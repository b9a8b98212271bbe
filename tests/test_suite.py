"""The paper's scenarios: the shared disturbance, the model-error plant, the suite."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from gtctlc.config import load_config, shipped_config
from gtctlc.errors import ArgumentError
from gtctlc.study.suite import run_suite


@pytest.fixture(scope="module")
def suite():
    cfg = load_config("paper").with_duration(0.5)
    return run_suite(cfg)


def test_disturbance_power_is_the_requested_fraction_of_the_signal(suite, paper_suite):
    """The noise rebuilt from the seed and DESIGN's formula equals the sample bit for bit:
    Simulink's band-limited white noise, a standard normal draw per joint every T_s, held,
    scaled to variance = power / T_s with power = fraction · mean(τ_signal²) · T_s, the
    signal being CTC's undisturbed step over the config's own 10 s, not this 0.5 s."""
    exp = suite.experiment
    d = exp.config.scenarios.disturbance
    signal = paper_suite.trace("step", d.signal_controller)  # the 10 s run
    assert signal.t[-1] == pytest.approx(10.0)
    p_signal = np.mean(signal.tau**2, axis=0)
    np.testing.assert_allclose(suite.signal_power, p_signal, rtol=1e-12)
    hold = int(round(d.sample_time / exp.settings.control_dt))
    rows = exp.settings.n_steps + 1
    draws = np.random.default_rng(exp.config.seed).standard_normal((-(-rows // hold), 3))
    variance = d.power_fraction * p_signal * d.sample_time / d.sample_time
    expected = np.repeat(draws * np.sqrt(variance), hold, axis=0)[:rows]
    np.testing.assert_allclose(suite.disturbance, expected, rtol=1e-12, atol=0)
    assert hold > 1 and np.all(suite.disturbance[:hold] == suite.disturbance[0])


def test_the_same_noise_reaches_every_controller(suite):
    traces = [t for t in suite.traces if t.scenario == "disturbance"]
    assert len(traces) == 7  # the paper's six and the sign-switching SMC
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


def test_model_error_degrades_ctc(suite):
    """CTC is exact on the nominal plant and not on the perturbed one."""
    nominal = suite.trace("step", "CTC")
    perturbed = suite.trace("model_error", "CTC")
    assert np.sqrt(np.mean((perturbed.q - nominal.q) ** 2)) > 1e-3


def test_suite_runs_every_scenario_and_controller(suite):
    labels = {t.label for t in suite.traces}
    assert len(labels) == 21 and not suite.failures
    recs = suite.records
    assert len(recs) == 21 * 3
    # 0.5 s is too short for the undisturbed steps to settle; nothing else is flagged but
    # the sign-switching SMC, which chatters (and saturates), as the reference must
    for r in recs:
        allowed = {"unsettled"} | ({"chattering", "saturated"} if r["controller"] == "SMC-sgn"
                                   else set())
        assert r["status"] != "diverged" and set(r["flags"]) <= allowed, r
    assert all("chattering" in r["flags"] for r in recs if r["controller"] == "SMC-sgn")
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
    # K_v·control_dt = 2.2 > 2: the sampled velocity loop's pole is −1.2, and with no
    # saturation it blows up (the gains are sane at t = 0: ≤ 83× the effort limits)
    data["controllers"]["CTC"]["kv"] = 2200.0
    data["simulation"]["saturate"] = False
    data["simulation"]["duration"] = 0.2
    path = tmp_path / "blowup.toml"
    path.write_text(tomli_w.dumps(data))
    with pytest.raises(ConfigError, match="signal controller 'CTC' diverged"):
        run_suite(load_config(path), controllers=["CTC", "SMC"], workers=workers)


def test_animate_shows_a_standalone_comparison_and_leaves_nothing_behind(suite, tmp_path,
                                                                         monkeypatch):
    import html
    import tempfile

    pytest.importorskip("IPython")
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    shown = suite.animate("step")
    page = html.unescape(shown.data.split('srcdoc="', 1)[1].split('" style=', 1)[0])
    assert "<script src" not in page and "GTCTLC_PLAYER.start(" in page
    assert all(f'"label":"{c}"' in page for c in suite.controllers())
    assert list(scratch.iterdir()) == []  # no gtctlc-anim-* folder left
    one = html.unescape(suite.animate("model_error", "GTFSMC").data)
    assert '"label":"GTFSMC"' in one and '"label":"CTC"' not in one
    kept = tmp_path / "kept.html"
    suite.animate("step", ["CTC", "SMC"], path=kept)
    assert kept.is_file() and list(scratch.iterdir()) == []
    with pytest.raises(ArgumentError, match="no run step/nope"):
        suite.animate("step", "nope")


def test_suite_result_renders_as_tables_in_jupyter(suite):
    import re

    shown = suite._repr_html_()
    tables = re.findall(r"<table>.*?</table>", shown)
    assert len(tables) == len(suite.scenarios())
    for scenario, html in zip(suite.scenarios(), tables, strict=True):
        rows = re.findall(r"<tr[^>]*>(.*?)</tr>", html)
        assert len(rows) == 1 + len(suite.controllers())  # the header, then the controllers
        key, heading = {"step": ("rms_error_rad", "RMS [rad]"),
                        "disturbance": ("dist_rms_rad", "dist RMS [rad]"),
                        "model_error": ("delta_rms_error_rad", "Δ RMS [rad]")}[scenario]
        assert heading in rows[0] and "effort [N²·m²·s]" in rows[0]
        worst, joint = max((r[key], r["joint"]) for r in suite.records
                           if r["scenario"] == scenario and r["controller"] == "CTC")
        assert f">{worst:.4g} ({joint})<" in rows[1]


def test_the_suite_memory_guard_counts_a_realistic_loop_and_its_ideal_twin(monkeypatch):
    """0.2 s = 201 samples on 3 joints: an ideal run's trace 179 B per sample, a realistic
    run's 334 B (its trace with q_meas, v_meas: 227, its loop's arrays: 107); 2
    controllers × (step, disturbance) = 4 runs; gtctlc run adds the 4 ideal ones."""
    from gtctlc.errors import ConfigError
    from gtctlc.sim import settings as sim_settings
    from gtctlc.study.experiment import build_experiment
    from gtctlc.study.realism_pair import with_realism
    from gtctlc.study.suite import check_suite_memory

    ideal_cfg = load_config("paper").with_duration(0.2).with_controllers(["CTC", "FSMC"])
    loop = {"sensing": {"position_noise": 1e-4}, "jitter": 2e-4}
    ideal, real = build_experiment(ideal_cfg), build_experiment(with_realism(ideal_cfg, loop))
    scenarios = ["step", "disturbance"]
    monkeypatch.setattr(sim_settings, "MEMORY_BOUND", 201 * 4 * 334)
    check_suite_memory(real, scenarios)
    check_suite_memory(ideal, scenarios, beside_ideal=True)  # no twin for an ideal loop
    with pytest.raises(ConfigError, match=r"a suite of 4 runs and its 4 under the ideal "
                       r"loop would need 403 KiB of traces \(334 B per sample on 3 joints in "
                       r"a realistic loop: .*; 179 B per sample on 3 joints for the 4 others"):
        check_suite_memory(real, scenarios, beside_ideal=True)  # 201 · 4 · (334 + 179) B = 403 KiB
    monkeypatch.setattr(sim_settings, "MEMORY_BOUND", 201 * 4 * 334 - 1)
    with pytest.raises(ConfigError, match=r"a suite of 4 runs would need"):
        check_suite_memory(real, scenarios)
    monkeypatch.setattr(sim_settings, "MEMORY_BOUND", 201 * 300)  # one run: 179 < 300 < 334
    build_experiment(ideal_cfg)
    with pytest.raises(ConfigError, match=r"one run would need 65\.\d KiB of traces \(334 B"):
        build_experiment(with_realism(ideal_cfg, loop))


def test_gtctlc_run_refuses_a_realistic_suite_whose_ideal_twin_does_not_fit(tmp_path,
                                                                             monkeypatch):
    """The realistic suite alone fits (201 · 4 · 334 B); with the ideal loop's suite that
    run_and_write holds beside it, it does not: refused before anything runs, no folder."""
    from gtctlc.errors import ConfigError
    from gtctlc.sim import settings as sim_settings
    from gtctlc.study.realism_pair import with_realism
    from gtctlc.study.run import run_and_write

    cfg = with_realism(load_config("paper").with_duration(0.2).with_controllers(
        ["CTC", "FSMC"]), {"sensing": {"position_noise": 1e-4}})
    monkeypatch.setattr(sim_settings, "MEMORY_BOUND", 201 * 4 * 334)
    with pytest.raises(ConfigError, match=r"a suite of 4 runs and its 4 under the ideal loop"):
        run_and_write(cfg, tmp_path / "run", scenarios=["step", "disturbance"],
                      figures=False, animations=False, workers=1)
    assert list(tmp_path.iterdir()) == []
