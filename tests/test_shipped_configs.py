"""The shipped configs: each validates, and every controller on every scenario is healthy.

Horizons are short to keep the suite quick. The health of every run (every shipped
config × six controllers × three scenarios, at the config's own control_dt, on two
worker processes): the undisturbed step and model error over 1.2 s (2 s for the whole
arms ur10 and panda7), about the shortest horizons on which every such run settles, so
that the "unsettled" flag means something; the disturbance over 1 s, as saturation, chattering
and over-speed show in the transient. 0.3 s and 0.25 s (through the CLI) for the rest.
The long-run metrics are in the configs' comments.

Health is the run-health module's (gtctlc.analysis.health, the config's [health]
thresholds): every run of the health test must be ``ok``.
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from gtctlc.analysis.claim_rows import PAPER_SIX
from gtctlc.analysis.health import FLAGS
from gtctlc.cli import main
from gtctlc.config import SCENARIOS, load_config, shipped_configs
from gtctlc.errors import ConfigError
from gtctlc.study.suite import run_suite

pytestmark = [pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning"),
              pytest.mark.filterwarnings("ignore::gtctlc.errors.GainSofteningWarning")]

SHIPPED = shipped_configs()
#: The paper's arm, the arms of issue 5 and the whole arms of issue 11 (every joint
#: kept); each must run all six controllers.
ARMS = {"paper": 3, "ur5": 3, "panda": 3, "double_pendulum": 2, "ur10": 6, "panda7": 7}
#: The horizons of the health test [s] (see the module docstring): the undisturbed
#: scenarios need the settling (over 1.2 s the slowest settles at 1.08 s, and over 1.0 s
#: the double pendulum's model-error CTC is unsettled; over 2 s the whole arms' slowest
#: settles at 1.84 s, and over 1.6 s some are unsettled), the disturbance only its
#: transient.
SETTLE_HORIZON = {"ur10": 2.0, "panda7": 2.0}
DEFAULT_SETTLE_HORIZON = 1.2
DISTURBANCE_HORIZON = 1.0
#: Metrics that must be finite on any horizon (rise and settling times may be NaN when
#: the run ends before the joint gets there).
FINITE = ("overshoot_pct", "steady_state_error_rad", "rms_error_rad", "iae", "itae",
          "peak_torque_nm", "effort", "chattering", "torque_tv_per_s", "saturation_pct")


#: The sign-switching SMC of paper.toml: the chattering reference, outside the six, flagged
#: chattering and saturated as it must be, and as its expected_flags say
#: (tests/test_health.py checks it at 3 s).
REFERENCES = {"paper": ["SMC-sgn"], "beyond": ["SMC-sgn"]}

#: Flags a short run may raise: 0.3 s is too short for a step to settle; and the fuzzy
#: laws' automatic gains are softened at a cost on these arms whatever the horizon.
SHORT_RUN_FLAGS = {"unsettled", "softened"}


def _check_records(result, scenarios, n_joints, allowed=SHORT_RUN_FLAGS):
    assert result.failures == []
    cfg = result.experiment.config
    recs = result.records
    assert len(recs) == len(scenarios) * len(cfg.controllers) * n_joints
    for r in recs:
        assert r["status"] in ("ok", "flagged") and set(r["flags"]) <= allowed, r
        for key in FINITE:
            assert math.isfinite(r[key]), (r["scenario"], r["controller"], r["joint"], key)


def test_the_arms_are_shipped():
    assert set(ARMS) <= set(SHIPPED)
    for name in ARMS:
        cfg = load_config(name)
        six = [c.type for c in cfg.controllers if c.name not in REFERENCES.get(name, [])]
        assert sorted(six) == sorted(PAPER_SIX), name
    assert load_config("paper").controller("SMC-sgn").gains["phi"] == 0.0


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_config_validates(name, capsys):
    assert main(["config", "validate", str(SHIPPED[name])]) == 0
    out = capsys.readouterr().out
    assert ": ok (" in out
    if name in ARMS:
        assert f"{ARMS[name]} joints, {6 + len(REFERENCES.get(name, []))} controllers" in out


#: Flags a shipped config's comments state, beyond the design rules above: beyond.toml's
#: APBC under the model error (1.2 × the link masses and a 2 kg payload it does not know)
#: drives joint 2 into its 186.4 N·m limit for 1.1 % of the 10 s run (over 5 % of the
#: first 2 s window) while it adapts.
KNOWN_FLAGS = {"beyond": {("model_error", "APBC"): ["saturated"]}}

#: The fuzzy laws, whose automatic gains R9 may soften.
FUZZY = ("FSMC", "CTLC", "GTFSMC", "GTCTLC")
#: The overshoot a family is designed for, by hand [%] (R3's 6.44 % through K_v; SMC and
#: R8's sliding laws critically damped), and the thresholds of [health] (defaults).
DESIGN_OVERSHOOT = {"CTC": 6.44, "CTLC": 6.44, "GTCTLC": 6.44, "SMC": 0.0, "FSMC": 0.0,
                    "GTFSMC": 0.0, "ISMC": 0.0, "STSMC": 0.0, "ASMC": 0.0, "PBC": 0.0,
                    "APBC": 0.0}


def _softened_at_a_cost(exp, name: str) -> bool:
    """By the controller's own rest point (controllers.static_offset, not the rules'
    closed forms): an offset beyond 2 % of the step, or a λ below CTC's ω = √K_p (R8
    kept after R9). Only softened laws miss the 2 % target, R7 meets it otherwise."""
    from gtctlc.analysis.static_offset import static_offset

    ctrl = exp.controller(name)
    step = np.abs(exp.reference.amplitude) * np.ones(exp.robot.nv)
    e = static_offset(ctrl, exp.home + exp.reference.amplitude, exp.robot.gravity)
    lam = np.asarray(ctrl.gains().get("lam", np.inf))
    omega = np.sqrt(exp.controller("CTC").gains()["kp"])
    return bool(np.any(np.abs(e) > 0.02 * step * (1 + 1e-4))
                or np.any(lam < omega * (1 - 1e-9)))


def _expected_flags(exp, record_rows, name: str, scenario: str) -> list[str]:
    """The flags a shipped run should carry: ``overshoot`` on the undisturbed nominal step
    past max(1.5 × the design value, 5 %) (10 % without one: paper.toml's own FSMC and
    GTFSMC gains), ``softened`` on every run of a fuzzy law whose automatic gains R9
    softened at a cost; nothing else (no saturation, chattering, over-speed, offset)."""
    flags = []
    family = exp.config.controller(name).type
    derived = set(exp.auto_gains[name].gains) if name in exp.auto_gains else set()
    automatic = bool(derived - {"ki", "ki_band"})  # the rules chose its gains, not only ki
    if scenario == "step":
        limit = (10.0 if family in ("FSMC", "GTFSMC") and not automatic
                 else max(1.5 * DESIGN_OVERSHOOT[family], 5.0))
        if max(r["overshoot_pct"] for r in record_rows) > limit:
            flags.append("overshoot")
    if family in FUZZY and automatic and _softened_at_a_cost(exp, name):
        flags.append("softened")
    return flags


#: The suites judged here: a bench config (``*_bench``) is judged by its own protocol,
#: run by run against its [bench] spec (tests/test_bench.py), not by the suite's designs.
SUITES = sorted(n for n in SHIPPED if not n.endswith("_bench"))


@pytest.mark.filterwarnings("ignore::gtctlc.errors.GtctlcWarning")
@pytest.mark.parametrize("name", SUITES)
def test_every_controller_is_healthy_or_flagged_for_its_design(name, processes):
    """Every run is ok, or flagged only for missing its design: the fuzzy laws softened at
    1 kHz on the whole arms (offsets beyond 2 %), and overshoot past the design."""
    traces, flagged, expected = [], {}, {}
    settle = SETTLE_HORIZON.get(name, DEFAULT_SETTLE_HORIZON)
    for scenarios, horizon in ((["step", "model_error"], settle),
                               (["disturbance"], DISTURBANCE_HORIZON)):
        cfg = load_config(SHIPPED[name]).with_duration(horizon)
        result = run_suite(cfg, scenarios=scenarios, executor=processes)
        if name in ARMS:
            assert result.experiment.robot.nv == ARMS[name]
        _check_records(result, scenarios, result.experiment.robot.nv, allowed=set(FLAGS))
        flagged |= {(r["scenario"], r["controller"]): r["flags"] for r in result.records
                    if r["status"] != "ok" and r["controller"] not in REFERENCES.get(name, [])}
        for r in result.records:  # a reference's flags: those it declares expected
            if r["controller"] in REFERENCES.get(name, []):
                assert r["status"] == "flagged" and r["flags"] == ["saturated", "chattering"]
                assert r["expected_flags"] == ["chattering", "saturated"]
        for s in scenarios:
            for c in cfg.controllers:
                if c.name in REFERENCES.get(name, []):
                    continue
                rows = [r for r in result.records if (r["scenario"], r["controller"]) ==
                        (s, c.name)]
                flags = _expected_flags(result.experiment, rows, c.name, s)
                if flags:
                    expected[(s, c.name)] = flags
        traces += result.traces
    assert flagged == {**expected, **KNOWN_FLAGS.get(name, {})}
    if name == "paper":
        assert flagged == {}  # the paper's runs are at their design
    for tr in traces:  # on the nominal step every joint ends near its target
        if tr.scenario == "step":  # (under model error, budget gains leave large offsets)
            step = np.abs(tr.q_d[-1] - tr.q[0])
            assert np.all(np.abs(tr.e[-1]) < 0.3 * step), (name, tr.controller, tr.e[-1])


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_disturbance_and_model_error_run(name):
    cfg = load_config(name).with_duration(0.3)
    result = run_suite(cfg, scenarios=["disturbance", "model_error"])
    _check_records(result, ["disturbance", "model_error"], 3)
    assert result.disturbance is not None and np.all(np.isfinite(result.disturbance))
    nominal = result.experiment.robot
    plant = result.experiment.plant("model_error")
    home = result.experiment.home
    assert not np.allclose(plant.gravity(home), nominal.gravity(home))  # the payload acts


def test_two_dof_arm_end_to_end_through_the_cli(tmp_path, capsys):
    path = SHIPPED["double_pendulum"]
    out = tmp_path / "run"
    status = main(["run", str(path), "--duration", "0.25", "--out", str(out), "--quiet",
                   "--no-animations"])
    assert status == 0, capsys.readouterr().err
    records = json.loads((out / "metrics.json").read_text())
    cfg = load_config(path)
    joints = ["joint1", "joint2"]
    expected = set(itertools.product(SCENARIOS, [c.name for c in cfg.controllers], joints))
    assert len(records) == 2 * 6 * 3
    assert {(r["scenario"], r["controller"], r["joint"]) for r in records} == expected
    assert all(r["status"] != "diverged" and set(r["flags"]) <= SHORT_RUN_FLAGS
               for r in records)
    assert json.loads((out / "failures.json").read_text()) == []
    assert (out / "report.html").is_file()
    assert (out / "figures" / "step.png").is_file()


def test_a_shipped_config_is_found_by_its_name_with_or_without_toml(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no file of these names here: the shipped one is meant
    for name in ("paper", "paper.toml", "double_pendulum.toml"):
        cfg = load_config(name)
        assert cfg.source == str(SHIPPED[name.removesuffix(".toml")]), name
    (tmp_path / "paper.toml").write_text((SHIPPED["ur5"]).read_text())
    assert load_config("paper.toml").name == "ur5"  # a file of that name wins
    with pytest.raises(ConfigError) as err:
        load_config("nope.toml")
    assert str(err.value) == ("config file not found: 'nope.toml' (shipped configs: "
                              f"{', '.join(SHIPPED)})")
