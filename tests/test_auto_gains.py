"""``gains = "auto"`` in configs: defaults, explicit gains winning, config show, bad input.

The rules' numbers are checked by hand in test_gains.py; here: how a config reaches
them, what it prints, and every way an arm or a step can rule them out (each a one-line
error naming the joint and the fix).
"""

from __future__ import annotations

import math
import re
import tomllib
import warnings

import numpy as np
import pytest

from gtctlc.cli import main
from gtctlc.config import load_config, parse_config
from gtctlc.controllers.registry import TYPES
from gtctlc.errors import ConfigError, GainError, GainSofteningWarning, GtctlcWarning, RobotError
from gtctlc.study.experiment import build_experiment, resolved_config

from conftest import DATA

ZETA = -math.log(0.0644) / math.sqrt(math.pi**2 + math.log(0.0644) ** 2)
PLANAR = str(DATA / "planar2.urdf")
#: M_11 of planar2.urdf at home (0.3, 0.5), closed form: I1 + m1·lc1² + I2 + m2·(l1² + lc2² +
#: 2·l1·lc2·cos q2) [kg·m²] (the link numbers of test_gains.py).
PLANAR_M11 = (0.21 + 3.0 * 0.35**2 + 0.065
              + 1.7 * (0.8**2 + 0.22**2 + 2 * 0.8 * 0.22 * math.cos(0.5)))
QUIET = {"disturbance": {"enabled": False}, "model_error": {"enabled": False}}


def planar(controllers=None, **robot) -> dict:
    data = {"robot": {"urdf": PLANAR, "home": [0.3, 0.5], **robot},
            "reference": {"amplitude": 0.5}, "simulation": {"duration": 0.5},
            "scenarios": QUIET}
    if controllers is not None:
        data["controllers"] = controllers
    return data


def build(data: dict):
    """The experiment; CTLC and GTCTLC are softened on this arm (a warning each)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        exp = build_experiment(parse_config(data))
    # gtctlc's own warnings only: "always" also records what the garbage collector reports
    # of an earlier test in this process (a ResourceWarning), which is not this build's
    ours = [w for w in caught if issubclass(w.category, GtctlcWarning)]
    assert all(issubclass(w.category, GainSofteningWarning) for w in ours), \
        [str(w.message) for w in ours]
    return exp


def test_a_config_naming_only_its_arm_runs_every_family_with_automatic_gains():
    exp = build(planar())
    assert [c.name for c in exp.config.controllers] == list(TYPES)
    assert set(exp.auto_gains) == set(TYPES)
    for name in TYPES:  # every gain of every family comes from the rules
        ctrl = exp.controller(name)
        assert set(ctrl.gains()) - {"m_hat", "alpha_scales"} <= set(exp.auto_gains[name].gains)


@pytest.mark.parametrize("controllers", [{"gains": "auto"}, {"CTC": {"gains": "auto"}},
                                         {"order": ["CTC"]}])
def test_gains_auto_for_all_or_one(controllers):
    exp = build(planar(controllers))
    assert "CTC" in exp.auto_gains and exp.auto_gains["CTC"].gains["kp"].shape == (2,)


@pytest.mark.parametrize("where", [("gains",), ("CTC", "gains")])
def test_gains_other_than_auto_is_an_error(where):
    table: dict = {"CTC": {}}
    node = table
    for key in where[:-1]:
        node = node[key]
    node[where[-1]] = "manual"
    with pytest.raises(ConfigError, match=r"gains = 'manual': expected \"auto\""):
        parse_config(planar(table))


def test_explicit_gains_win_and_the_rules_read_them():
    auto = build(planar({"CTC": {}, "FSMC": {}}))
    given = build(planar({"CTC": {"kp": 50.0}, "FSMC": {"lam": 8.0, "output_scale": 0.5}}))
    ctc = given.controller("CTC").gains()
    assert ctc["kp"] == [50.0, 50.0]
    np.testing.assert_allclose(ctc["kv"], 2 * ZETA * math.sqrt(50.0), rtol=1e-12)
    fsmc, rules = given.controller("FSMC").gains(), given.auto_gains["FSMC"]
    assert fsmc["lam"] == [8.0, 8.0] and fsmc["output_scale"] == [0.5, 0.5]
    assert "lam" not in rules.gains and "output_scale" not in rules.gains
    np.testing.assert_allclose(fsmc["k"], 25.0, rtol=1e-12)  # K = 50·os, from the given os
    assert fsmc["input_scale"] != auto.controller("FSMC").gains()["input_scale"]
    assert not rules.notes  # not softened: the 2 % target (of 0.5 rad) binds on joint 1
    assert abs(rules.offsets[0]) == pytest.approx(0.01, abs=1e-9)


def test_all_gains_explicit_needs_no_rules():
    cfg = load_config("paper")
    if all(not _leaves_gains(c) for c in cfg.controllers):
        assert build_experiment(cfg).auto_gains == {}


def _leaves_gains(cc) -> bool:
    from gtctlc.gains.auto import needs_rules

    return needs_rules(cc)


def test_the_run_folder_config_holds_the_derived_numbers():
    exp = build(planar())
    resolved = resolved_config(exp)
    again = parse_config(tomllib.loads(resolved.to_toml()))
    for cc in again.controllers:  # explicit now: a rerun needs no rules and gets the same
        np.testing.assert_allclose(cc.gains["kp" if "kp" in cc.gains else "lam"],
                                   exp.auto_gains[cc.name].gains["kp" if "kp" in cc.gains
                                                                 else "lam"], rtol=1e-15)


def test_config_show_prints_every_rule_and_the_offsets(tmp_path, capsys):
    path = tmp_path / "planar.toml"
    import tomli_w

    path.write_text(tomli_w.dumps(planar()))
    with pytest.warns(GainSofteningWarning):
        assert main(["config", "show", str(path)]) == 0
    out = capsys.readouterr().out
    shown = tomllib.loads(out)  # still TOML: the rules are comments
    exp = build(planar())
    for name, auto in exp.auto_gains.items():
        block = out[out.index(f"[controllers.{name}]"):]
        block = block[:block.index("\n[", 1)] if "\n[" in block[1:] else block
        for key in auto.gains:
            assert f"# {key} (auto):" in block, (name, key)
            np.testing.assert_allclose(shown["controllers"][name][key], auto.gains[key])
        if auto.offsets is not None:
            assert "# predicted static offset" in block
        if name in ("CTLC", "GTCTLC"):  # M̂ = diag M(home): M_11 by hand, as in test_gains
            m11 = re.search(r"# m_hat \(default\): M̂ = diag M\(home\), armature included = "
                            r"\(([0-9.]+),", block)
            assert m11 and float(m11.group(1)) == pytest.approx(PLANAR_M11, rel=1e-3)
    assert "K_p = ω² with ω = min(ω_τ, ω_s) (R1)" in out
    assert re.search(r"note: fast mode softened on joint1, joint2", out)


def test_softening_is_announced_as_a_warning():
    with pytest.warns(GainSofteningWarning, match=r"controllers.CTLC: fast mode softened on "
                                                  r"joint1, joint2 .*predicted static offsets"):
        build_experiment(parse_config(planar()))


# ---------------------------------------------------------------- bad input
def test_a_placeholder_effort_limit_is_named_with_the_fix():
    data = {"robot": {"example_robot_data": "double_pendulum", "home": [1.571, 0.0],
                      "lower_limits": -3.1416, "upper_limits": 3.1416},
            "scenarios": QUIET}
    with pytest.raises(ConfigError, match=r"joint 'joint1' has effort limit 0 N·m .*give "
                                          r"robot.effort_limits = \[...\]"):
        build_experiment(parse_config(data))


def test_a_joint_that_moves_no_inertia_is_named_with_the_fix(tmp_path):
    text = (DATA / "planar2.urdf").read_text()
    light = re.sub(r'(<link name="link2">\s*<inertial>.*?)<mass value="1.7"/>\s*<inertia[^>]*>',
                   r'\1<mass value="0.0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" '
                   r'izz="0"/>', text, flags=re.S)
    assert light != text
    urdf = tmp_path / "light.urdf"
    urdf.write_text(light)
    data = planar()
    data["robot"]["urdf"] = str(urdf)
    with pytest.raises(ConfigError, match=r"joint 'joint2' moves no inertia at the home pose "
                                          r"\(M_jj = 0 kg·m².*give its rotor inertia as "
                                          r"robot.armature"):
        build_experiment(parse_config(data))


def test_gravity_beyond_the_limit_names_joint_torque_and_limit():
    """planar2 at (0.3, 0.5) holds g₁ = 25.1 N·m at home (closed form in test_gains)."""
    with pytest.raises(ConfigError, match=r"joint 'joint1': holding the arm at the step's home "
                                          r"pose needs 25\.\d+ N·m against gravity, beyond its "
                                          r"effort limit 20 N·m"):
        build_experiment(parse_config(planar(effort_limits=[20.0, 50.0])))


def test_gravity_within_the_limit_but_beyond_the_margin_names_the_margin():
    with pytest.raises(ConfigError, match=r"joint 'joint1': holding the step against gravity "
                                          r"needs 25\.\d+ N·m, beyond 0.8 × its effort limit "
                                          r"30 N·m = 24 N·m"):
        build_experiment(parse_config(planar(effort_limits=[30.0, 50.0])))


def test_gravity_the_fuzzy_laws_cannot_hold_names_the_joint():
    """example-robot-data's hextilt_flying_arm_5 (the drone body as the base) from q = 0 with
    a 0.5 rad step: GTFSMC's rest-point iteration runs away on the first arm joint."""
    data = {"robot": {"example_robot_data": "hextilt_flying_arm_5"},
            "reference": {"amplitude": 0.5}, "scenarios": QUIET}
    with pytest.raises(GainError, match=r"controllers.GTFSMC \(automatic gains\): the static "
                                        r"offsets under gravity do not settle to a rest point "
                                        r"\(joint 'flying_arm_5__j_link_1_link_2' moves most"):
        build(data)


def test_a_joint_without_a_step_or_a_sine_reference_cannot_use_the_rules():
    data = planar()
    data["reference"] = {"amplitude": [0.5, 0.0]}
    with pytest.raises(ConfigError, match=r"joint 'joint2' has no step"):
        build_experiment(parse_config(data))
    data["reference"] = {"kind": "sines", "sines": [{"amplitude": 0.2, "frequency": 0.5}]}
    with pytest.raises(ConfigError, match=r"worked out for a step .* not reference.kind = "
                                          r"'sines'"):
        build_experiment(parse_config(data))


def test_bad_input_is_one_line_on_the_command_line(tmp_path, capsys):
    import tomli_w

    path = tmp_path / "weak.toml"
    path.write_text(tomli_w.dumps(planar(effort_limits=[20.0, 50.0])))
    assert main(["config", "validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "joint 'joint1'" in err and "Traceback" not in err


def test_continuous_joints_are_refused_naming_them():
    """gtctlc integrates q as one angle per joint (no pin.integrate): a continuous joint
    (nq = 2, nv = 1) is refused, with the way out, which works."""
    from gtctlc.robot import Robot

    with pytest.raises(RobotError, match=r"joints j2s6s200_joint_1, j2s6s200_joint_4, "
                                         r"j2s6s200_joint_6 are continuous.*keep the other "
                                         r"joints \(robot.joints\)"):
        Robot.from_example_robot_data("kinova", load_visuals=False)
    kept = ["j2s6s200_joint_2", "j2s6s200_joint_3", "j2s6s200_joint_5"]
    robot = Robot.from_example_robot_data("kinova", joints=kept, load_visuals=False)
    assert robot.joint_names == kept and robot.model.nq == robot.nv == 3


@pytest.mark.filterwarnings("ignore::gtctlc.errors.GainSofteningWarning")
def test_the_readme_config_runs_every_family_and_flags_what_misses_its_design():
    """README's "Any arm" (and docs/guide/any-arm.md):
    a UR3 (no shipped config) from its name and a step alone runs
    every registered family. Over 2 s CTC, SMC, ISMC, STSMC, ASMC and PBC are ok (|e_ss| <
    1e-3 rad); APBC's adaptation (B5) overshoots 46 % and is flagged; at 1 kHz R9 softens
    the four fuzzy laws, whose rest points
    (the controllers' own, controllers.static_offset) then lie 13–18 % of the step off
    where the target is 2 %, and whose coupled shoulder and elbow overshoot past their
    design (> 5 %, > 9.66 %): each is flagged softened and overshoot."""
    from gtctlc.analysis.static_offset import static_offset
    from gtctlc.study.suite import run_suite

    cfg = parse_config({"robot": {"example_robot_data": "ur3"},
                        "reference": {"amplitude": 0.5}, "simulation": {"duration": 2.0}})
    result = run_suite(cfg, scenarios=["step"], workers=1)
    assert [tr.controller for tr in result.traces] == list(TYPES) and not result.failures
    exp, limit = result.experiment, {"FSMC": 5.0, "GTFSMC": 5.0, "CTLC": 9.66,
                                     "GTCTLC": 9.66}
    for name in TYPES:
        rows = [r for r in result.records if r["controller"] == name]
        if name == "APBC":  # B5's adaptation on the UR3 step: 46 % overshoot, unsettled
            assert max(r["overshoot_pct"] for r in rows) > 20
            assert {r["status"] for r in rows} == {"flagged"}
            assert {f for r in rows for f in r["flags"]} >= {"overshoot", "unsettled"}
            continue
        if name not in limit:  # CTC, SMC and the model-based laws beyond the paper
            assert {r["status"] for r in rows} == {"ok"}, name
            assert max(abs(r["steady_state_error_rad"]) for r in rows) < 1e-3, name
            continue
        e = static_offset(exp.controller(name), exp.home + 0.5, exp.robot.gravity)
        assert 0.12 < np.max(np.abs(e)) / 0.5 < 0.2, (name, e)
        assert max(r["overshoot_pct"] for r in rows) > limit[name]
        assert {(r["status"], tuple(r["flags"])) for r in rows} == \
            {("flagged", ("overshoot", "softened"))}, name
