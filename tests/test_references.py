"""``[reference]`` kinds in a config: each built from its table and checked on the arm
(study/references.py), the table's own checks (config/references.py), config show, and a
bad reference as one line with exit 2 on the command line."""

from __future__ import annotations

import copy
import math
import tomllib

import numpy as np
import pytest
import tomli_w

from gtctlc.cli import main
from gtctlc.config import ReferenceConfig, parse_config, shipped_config
from gtctlc.errors import GtctlcError
from gtctlc.sim.settings import SimulationSettings
from gtctlc.study.references import reference_from_config

PAPER = tomllib.loads(shipped_config("paper").read_text())
#: A home pose with room for the circle below (from the paper's, a 0.1 m circle takes
#: joint 2 past its lower limit −π/4).
HOME = np.array([0.0, 0.6, -2.0])
#: One table of each new kind that the PUMA can follow from its paper home pose.
TABLES = {
    "trapezoid": {"kind": "trapezoid", "amplitude": [0.5, 0.4, -0.3], "max_velocity": 1.0,
                  "max_acceleration": [2.0, 2.0, 4.0], "t0": 0.2},
    "timed trapezoid": {"kind": "trapezoid", "amplitude": 0.5, "duration": 1.5,
                        "max_acceleration": 2.0},
    "sines": {"kind": "sines", "sines": [{"amplitude": [0.2, 0.1, 0.2], "frequency": 0.25},
                                         {"amplitude": 0.05, "frequency": [1.0, 1.2, 1.4],
                                          "phase": math.pi / 2}]},
    "fourier": {"kind": "fourier", "base_frequency": 0.1,
                "a": [[0.2, -0.1, -0.1], [0.1, 0.1, -0.2], [0.0, 0.3, -0.3]],
                "b": [[0.1, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.02]]},
    "circle": {"kind": "circle", "frame": "wrist_centre", "centre": [-0.0982, 0.0188, 0.0],
               "period": 2.0, "ramp": 1.0},  # 0.1 m towards the base axis, horizontal
}
SETTINGS = SimulationSettings(duration=2.0, control_dt=0.001)


def _config(reference: dict, **simulation):
    data = copy.deepcopy(PAPER)
    data["reference"] = reference
    data["robot"]["home"] = HOME.tolist()
    data["simulation"].update(duration=2.0, **simulation)
    return parse_config(data, source=shipped_config("paper"))


def _build(table: dict, robot, settings=SETTINGS):
    return reference_from_config(_config(table).reference, robot, HOME, settings)


def test_each_kind_is_built_from_its_table(puma):
    from gtctlc.sim.circle import TaskCircle
    from gtctlc.sim.periodic import FourierSeries, SumOfSines
    from gtctlc.sim.trapezoid import Trapezoid

    fast = _build(TABLES["trapezoid"], puma)
    assert isinstance(fast, Trapezoid) and fast.t0 == 0.2
    np.testing.assert_allclose(fast.goal, HOME + [0.5, 0.4, -0.3])
    # |D|/v + v/a, and joint 2 a triangle (|D| = 0.4 < v²/a = 0.5): 2·√(|D|/a)
    np.testing.assert_allclose(fast.duration, [0.5 / 1 + 1 / 2, 2 * math.sqrt(0.4 / 2),
                                               0.3 / 1 + 1 / 4])
    timed = _build(TABLES["timed trapezoid"], puma)
    np.testing.assert_allclose(timed.duration, 1.5)
    np.testing.assert_allclose(timed.acceleration, 2.0)
    sines = _build(TABLES["sines"], puma)
    assert isinstance(sines, SumOfSines)
    np.testing.assert_allclose(sines.phase[0], -math.pi / 2)  # the default
    np.testing.assert_allclose(sines.frequency[1], [1.0, 1.2, 1.4])
    fourier = _build(TABLES["fourier"], puma)
    assert isinstance(fourier, FourierSeries) and fourier.base_frequency == 0.1
    circle = _build(TABLES["circle"], puma)
    assert isinstance(circle, TaskCircle) and circle.radius == pytest.approx(0.1, abs=1e-4)
    np.testing.assert_allclose(circle.times, SETTINGS.times)  # solved on the run's grid
    for ref in (fast, timed, sines, fourier, circle):
        q, v, _ = ref.sample(0.0)
        np.testing.assert_allclose(q, HOME, atol=1e-12)
        np.testing.assert_allclose(v, 0.0, atol=1e-12)


def test_defaults_of_the_kind_are_filled_and_shown_and_round_trip():
    circle = _config(TABLES["circle"])
    assert circle.reference.normal == [0.0, 0.0, 1.0] and circle.reference.ramp == 1.0
    no_ramp = ReferenceConfig(kind="circle", frame="x", centre=[0.1, 0, 0], period=3.0)
    assert no_ramp.ramp == 3.0  # one period
    fourier = ReferenceConfig(kind="fourier", base_frequency=0.1, a=[[0.1, -0.1]] * 3)
    assert fourier.b == [[0.0, 0.0]] * 3
    for table in TABLES.values():
        cfg = _config(table)
        shown = tomllib.loads(cfg.to_toml())["reference"]
        assert set(table) <= set(shown)
        assert set(shown) <= {"kind", "velocity_limit_factor", *_kind_keys()[table["kind"]]}
        again = parse_config(tomllib.loads(cfg.to_toml()), source=shipped_config("paper"))
        assert again.reference == cfg.reference


def _kind_keys():
    from gtctlc.config.references import KIND_KEYS

    return KIND_KEYS



@pytest.mark.parametrize("table, match", [
    ({"kind": "sines", "frame": "tool"},
     r"reference: reference.frame is a key of kind = 'circle', not of kind = 'sines' \(whose "
     r"keys are sines\)"),
    ({"kind": "circle", "frame": "wrist_centre", "period": 1.0},
     r"kind = 'circle' needs reference.centre \(the centre's offset from the frame's home "
     r"position \[m\], 3 numbers\)"),
    ({"kind": "fourier", "a": [[0.1]] * 3}, r"needs reference.base_frequency"),
    ({"kind": "sines"}, r"needs reference.sines \(one \[\[reference.sines\]\] table"),
    ({"kind": "sines", "sines": [{"amplitude": 0.1, "frequncy": 1.0}]},
     r"unknown key reference.sines\[0\].frequncy \(did you mean 'frequency'\?\)"),
    ({"kind": "fourier", "base_frequency": 0.1, "a": [0.1, 0.2]},
     r"reference.a\[0\] = 0.1: expected list of number"),
    ({"kind": "step", "velocity_limit_factor": 0.0},
     r"velocity_limit_factor = 0.0: expected a number > 0"),
    ({"kind": "trapezoid", "max_velocity": [1.0, -1.0, 1.0], "max_acceleration": 1.0},
     r"reference.max_velocity \[rad/s\] = \[1.0, -1.0, 1.0\] must be finite and > 0"),
    ({"kind": "trapezoid", "amplitude": 1.0, "duration": 1.0, "max_acceleration": 1.0},
     r"trapezoid on joint 'joint1' needs max_acceleration ≥ 4 rad/s² to travel 1 rad in "
     r"duration = 1 s"),
    ({"kind": "sines", "sines": [{"amplitude": [0.1, 0.2], "frequency": 1.0}]},
     r"reference.sines\[0\].amplitude \[rad\] has 2 values; expected a scalar or 3 values, "
     r"one per joint \(joint1, joint2, joint3\)"),
    ({"kind": "circle", "frame": "wrist_centre", "centre": [0.0982, -0.0188, 0.0],
      "period": 2.0}, r"the circle is out of reach of frame 'wrist_centre' at t = "),
    ({"kind": "circle", "frame": "tool", "centre": [0.1, 0.0, 0.0], "period": 2.0},
     r"unknown frame 'tool'"),
])
def test_bad_reference_tables(puma, table, match):
    with pytest.raises(GtctlcError, match=match):  # all exit 2 on the command line
        _build(table, puma)


def test_a_bad_reference_is_one_line_and_exit_2(tmp_path, capsys):
    data = copy.deepcopy(PAPER)
    data["reference"] = {"kind": "sine", "amplitude": 0.2, "frequency": 0.5}
    path = tmp_path / "sine.toml"
    path.write_text(tomli_w.dumps(data))
    assert main(["config", "validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "reference (sine) starts moving: q̇_d(0) = 0.6283 rad/s on joint 'joint1'" in err


def test_a_tracking_suite_reports_tracking_metrics_and_no_step_metrics():
    """The paper's gains on a sum of sines for 0.5 s: every record names the reference and
    has no step metrics; the console summary's columns are the tracking metrics, each
    cell the worst joint of the records."""
    from gtctlc.output.summary import scenario_summary, summary_text
    from gtctlc.study.suite import run_suite

    cfg = _config(TABLES["sines"]).with_duration(0.5)
    result = run_suite(cfg, scenarios=["step"], controllers=["CTC", "GTCTLC"], workers=1)
    records = result.records
    assert {r["reference"] for r in records} == {"sines"} and len(records) == 6
    for r in records:
        assert math.isnan(r["overshoot_pct"]) and math.isnan(r["settling_time_s"])
        assert r["ise"] > 0 and r["max_abs_error_rad"] > 0 and r["status"] in ("ok", "flagged")
    rows = {r["controller"]: r for r in scenario_summary(records, "step")}
    for name in ("CTC", "GTCTLC"):
        mine = [r for r in records if r["controller"] == name]
        for key in ("ise", "itae", "max_abs_error_rad"):
            assert rows[name][key] == max(r[key] for r in mine)
    head = summary_text(records, "step").splitlines()[0].split()
    assert head[:3] == ["controller", "ISE", "IAE"] and "overshoot" not in head


def test_the_readmes_references_build_on_the_puma(puma):
    """The guide's "References beyond a step" (docs/guide/references.md):
    each TOML block is a [reference] the PUMA
    follows from HOME, of the kind it says, at rest at home."""
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "docs/guide/references.md").read_text()
    section = readme.split("## References beyond a step")[1].split("\n## ")[0]
    blocks = [b.split("```")[0] for b in section.split("```toml\n")[1:]]
    assert [tomllib.loads(b)["reference"]["kind"] for b in blocks] == [
        "trapezoid", "sines", "fourier", "circle"]
    for block in blocks:
        table = tomllib.loads(block)["reference"]
        ref = _build(table, puma)
        assert ref.describe()["kind"] == table["kind"]
        q, v, _ = ref.sample(0.0)
        np.testing.assert_allclose(q, HOME, atol=1e-12)
        np.testing.assert_allclose(v, 0.0, atol=1e-12)


def test_config_show_prints_the_kinds_keys_resolved(tmp_path, capsys):
    data = copy.deepcopy(PAPER)
    data["robot"]["home"] = HOME.tolist()
    data["reference"] = {k: v for k, v in TABLES["circle"].items() if k != "ramp"}
    path = tmp_path / "circle.toml"
    path.write_text(tomli_w.dumps(data))
    assert main(["config", "show", str(path)]) == 0
    shown = tomllib.loads(capsys.readouterr().out)["reference"]
    assert shown == {"kind": "circle", "frame": "wrist_centre",
                     "centre": [-0.0982, 0.0188, 0.0], "normal": [0.0, 0.0, 1.0],
                     "period": 2.0, "ramp": 2.0, "velocity_limit_factor": 1.0}
    step = tomllib.loads(parse_config(PAPER).to_toml())["reference"]
    assert step == {"kind": "step", "amplitude": 1.0, "t0": 0.0, "velocity_limit_factor": 1.0}
