"""The scenario registry: one row per scenario, read by the suite, analysis and output.

The recipe of :mod:`gtctlc.config.scenario_registry` is proven by registering toy
scenarios from a temporary module and running them through config → suite → records →
run folder: each must run on the plant, with the disturbance and reference its row and
table name, which the test checks against the paper scenarios' own runs and a reference
built by hand.
"""

from __future__ import annotations

import importlib
import re
import sys
import textwrap
import warnings

import numpy as np
import pytest

from gtctlc.config import load_config, parse_config
from gtctlc.config.scenario_registry import (
    BUILTIN,
    Scenario,
    register_scenario,
    registered_scenarios,
    scenario_names,
    scenario_row,
    unregister_scenario,
)
from gtctlc.errors import ConfigError

TOYS = ("toy_error", "toy_noise", "toy_ref")
TOY_MODULE = textwrap.dedent('''
    """Toy scenarios, registered the way the registry's recipe says."""
    from gtctlc.config.scenario_registry import Scenario, register_scenario

    register_scenario(Scenario(
        name="toy_error", heading="Toy: the wrong plant", title="the model-error plant again",
        plant="perturbed", metrics=("rms_error_rad", "effort")))
    register_scenario(Scenario(
        name="toy_noise", heading="Toy: the noise", title="the shared noise again",
        disturbance="noise", metrics=("dist_rms_rad", "effort")))
    register_scenario(Scenario(
        name="toy_ref", heading="Toy: its own reference", title="a smaller step",
        metrics=("overshoot_pct", "rms_error_rad"), twin=None))
''')


@pytest.fixture()
def toys(tmp_path, monkeypatch):
    """The toy module written to a temporary folder and imported; unregistered after."""
    (tmp_path / "toy_scenarios.py").write_text(TOY_MODULE, encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.import_module("toy_scenarios")
    try:
        yield TOYS
    finally:
        for name in TOYS:
            if name in scenario_names():
                unregister_scenario(name)
        sys.modules.pop("toy_scenarios", None)


def _config(**extra_scenarios):
    data = load_config("paper").to_dict()
    data["simulation"]["duration"] = 0.3
    data["controllers"] = {"order": ["CTC"], "CTC": data["controllers"]["CTC"]}
    data["scenarios"].update(extra_scenarios)
    return parse_config(data, source=load_config("paper").source)


def test_the_papers_three_are_the_first_rows_and_name_their_kinds():
    assert BUILTIN == ("step", "disturbance", "model_error") == scenario_names()[:3]
    step, dist, err = (scenario_row(s) for s in BUILTIN)
    assert (step.plant, step.disturbance, step.twin) == ("nominal", "none", None)
    assert (dist.plant, dist.disturbance, dist.twin) == ("nominal", "noise", "step")
    assert (err.plant, err.disturbance, err.twin) == ("perturbed", "none", "step")
    assert [r.random for r in (step, dist, err)] == [False, True, True]
    assert all(r.realism is None for r in registered_scenarios())  # the config's loop


def test_a_registered_scenario_runs_through_to_the_report(toys, tmp_path):
    """Each toy runs as its row says: toy_error on the model-error plant (its run equals
    model_error's, sample for sample), toy_noise with the suite's noise (equal to the
    disturbance run), toy_ref along its own step of 0.3 rad (q_d by hand); their records
    carry the twin's pairs, and the run folder titles and summarises them by the row."""
    from gtctlc.output.writer import write_run
    from gtctlc.study.suite import run_suite

    own = {"kind": "step", "amplitude": 0.3, "t0": 0.0}
    cfg = _config(toy_error={}, toy_noise={}, toy_ref={"reference": own})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = run_suite(cfg, workers=1)
    assert result.scenarios() == ["step", "disturbance", "model_error", *TOYS]
    for toy, paper in (("toy_error", "model_error"), ("toy_noise", "disturbance")):
        a, b = result.trace(toy, "CTC"), result.trace(paper, "CTC")
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_array_equal(a.tau, b.tau)
    home = np.asarray(result.experiment.home)
    ref = result.trace("toy_ref", "CTC")
    np.testing.assert_allclose(ref.q_d[-1], home + 0.3, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.trace("step", "CTC").q_d[-1], home + 1.0, atol=1e-12)
    rec = {(r["scenario"], r["joint"]): r for r in result.records if r["controller"] == "CTC"}
    joint = result.experiment.robot.joint_names[0]
    delta = rec[("toy_error", joint)]["rms_error_rad"] - rec[("step", joint)]["rms_error_rad"]
    assert rec[("toy_error", joint)]["delta_rms_error_rad"] == pytest.approx(delta, abs=1e-15)
    assert rec[("toy_noise", joint)]["dist_rms_rad"] == rec[("disturbance", joint)][
        "dist_rms_rad"]
    assert "post_transient_rms_rad" in rec[("toy_ref", joint)]
    folder = write_run(result, tmp_path / "run", figures=False, animations=False)
    page = (folder / "report.html").read_text(encoding="utf-8")
    for toy in TOYS:
        row = scenario_row(toy)
        assert f"id='{toy}'" in page and row.heading.split(":")[0] in page
        assert row.title in page
    again = load_config(folder / "config.toml")
    assert again.scenarios.get("toy_ref").reference.amplitude == 0.3
    assert again.scenarios.get("toy_error").reference is None


def test_a_registered_scenario_a_config_does_not_write_does_not_run(toys):
    cfg = _config()
    from gtctlc.config.selection import scenario_names as chosen

    assert chosen(cfg) == ["step", "disturbance", "model_error"]
    assert chosen(cfg, ["toy_ref"]) == ["toy_ref"]  # asked for by name, it runs


@pytest.mark.parametrize("row, message", [
    (dict(name="x", heading="X", title="x", plant="wobbly", metrics=("effort",)),
     "plant = 'wobbly'"),
    (dict(name="x", heading="X", title="x", disturbance="noize", metrics=("effort",)),
     "did you mean 'noise'"),
    (dict(name="x", heading="X", title="x", realism="real", metrics=("effort",)),
     "realism = 'real'"),
    (dict(name="x", heading="X", title="x"), "the metrics that summarise it"),
    (dict(name="x", heading="X", title="x", twin="model_error", metrics=("effort",)),
     "twin = 'model_error'"),
    (dict(name="no way", heading="X", title="x", metrics=("effort",)), "an identifier"),
])
def test_a_bad_row_is_refused_naming_its_field(row, message):
    with pytest.raises(ConfigError, match=message):
        Scenario(**row)


def test_registering_twice_or_removing_the_papers_is_refused(toys):
    with pytest.raises(ConfigError, match="registered already"):
        register_scenario(scenario_row("toy_ref"))
    with pytest.raises(ConfigError, match="paper's"):
        unregister_scenario("step")
    with pytest.raises(ConfigError, match="did you mean 'toy_ref'"):
        scenario_row("toy_rfe")


@pytest.mark.parametrize("scenarios, message", [
    ({"toy_rfe": {}}, r"unknown key scenarios\.toy_rfe \(did you mean 'toy_ref'\?\)"),
    ({"step": {"reference": {"kind": "stpe"}}}, r"scenarios\.step\.reference\.kind"),
    ({"toy_ref": {"enabled": "yes"}}, r"scenarios\.toy_ref\.enabled"),
])
def test_a_bad_scenario_table_is_a_config_error(toys, scenarios, message):
    with pytest.raises(ConfigError, match=message):
        _config(**scenarios)


def test_worker_processes_run_a_scenario_only_their_parent_registered(toys, processes):
    """The workers never imported the toy module: each batch hands them its rows, and
    the runs equal the serial ones sample for sample."""
    from gtctlc.study.suite import run_suite

    cfg = _config(toy_error={}, toy_ref={"reference": {"kind": "step", "amplitude": 0.3}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        serial = run_suite(cfg, scenarios=["toy_error", "toy_ref"], workers=1)
        parallel = run_suite(cfg, scenarios=["toy_error", "toy_ref"], executor=processes)
    for toy in ("toy_error", "toy_ref"):
        np.testing.assert_array_equal(parallel.trace(toy, "CTC").q, serial.trace(toy, "CTC").q)


def _short_paper_data() -> dict:
    data = load_config("paper").to_dict()
    data["simulation"]["duration"] = 0.3
    data["controllers"] = {"order": ["CTC"], "CTC": data["controllers"]["CTC"]}
    data["scenarios"]["disturbance"]["enabled"] = False
    return data


def _alone(exp, scenario: str, realism):
    """A scenario's CTC run simulated alone, with one loop, outside the suite."""
    from gtctlc.sim.engine import simulate

    return simulate(exp.plant(scenario), exp.controller("CTC"), exp.reference_for(scenario),
                    exp.settings, q0=exp.home, scenario=scenario, realism=realism)


def test_a_scenario_with_its_own_realism_runs_its_members_with_it():
    """model_error names puma-1khz in its table: its run equals simulate with that loop
    alone, bit for bit; the step keeps the config's ideal loop, equal to the run of the
    config without the scenario's loop (today's bits); the config reads back with it."""
    from gtctlc.study.suite import run_suite

    data = _short_paper_data()
    plain = parse_config(data, source=load_config("paper").source)
    data["scenarios"]["model_error"]["realism"] = "puma-1khz"
    cfg = parse_config(data, source=load_config("paper").source)
    assert cfg.realism.is_ideal and cfg.realism_for("model_error").name == "puma-1khz"
    assert cfg.realism_for("step") is cfg.realism
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = run_suite(cfg, workers=1)
        today = run_suite(plain, workers=1)
    own = cfg.realism_for("model_error")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        alone = _alone(result.experiment, "model_error", own)
    run = result.trace("model_error", "CTC")
    assert run.measured and run.settings["realism"]["name"] == "puma-1khz"
    for key in ("q", "v", "tau"):
        np.testing.assert_array_equal(getattr(run, key), getattr(alone, key))
    assert not np.array_equal(run.q, today.trace("model_error", "CTC").q)  # the loop acts
    for key in ("q", "v", "tau"):
        np.testing.assert_array_equal(getattr(result.trace("step", "CTC"), key),
                                      getattr(today.trace("step", "CTC"), key))
    assert parse_config(cfg.to_dict()).realism_for("model_error") == own


def test_a_rows_realism_is_its_scenarios_and_a_table_overrides_it():
    """A row naming a preset runs with it unless its config table names another."""
    register_scenario(Scenario(name="toy_real", heading="Toy: a real loop", title="real",
                               realism="puma-1khz", metrics=("effort",)))
    try:
        data = _short_paper_data()
        data["scenarios"]["toy_real"] = {}
        assert parse_config(data).realism_for("toy_real").name == "puma-1khz"
        data["scenarios"]["toy_real"] = {"realism": "ideal"}
        assert parse_config(data).realism_for("toy_real").is_ideal
        data["scenarios"]["toy_real"] = {"realism": {"preset": "puma-1khz",
                                                     "actuation": {"delay_samples": 2}}}
        assert parse_config(data).realism_for("toy_real").actuation.delay_samples == 2
    finally:
        unregister_scenario("toy_real")


@pytest.mark.parametrize("value, message", [
    ("puma-1kz", "scenarios.model_error.realism: realism preset 'puma-1kz'"),
    ({"preset": "cobot-500hz"}, "scenarios.model_error.realism: realism 'cobot-500hz' runs "
                                "at control_dt = 0.002 s"),
    (3, "scenarios.model_error.realism: realism = 3"),
])
def test_a_bad_scenario_realism_names_its_table(value, message):
    data = _short_paper_data()
    data["scenarios"]["model_error"]["realism"] = value
    with pytest.raises(ConfigError, match=re.escape(message)):
        parse_config(data)
