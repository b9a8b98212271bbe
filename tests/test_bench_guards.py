"""The criteria that scale a reference of the arm are refused where it is zero: a
friction criterion on an arm without friction, the noise on a zero signal power, pushes
on a joint without an effort limit (one line, naming the criterion, the arm and what is
expected; through the CLI exit 2 and no folder). Where the reference is there, the
criterion passes and its levels do scale it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from gtctlc.bench import run_bench
from gtctlc.bench.guards import check_references, friction_scales_something
from gtctlc.config import parse_config
from gtctlc.errors import ConfigError
from gtctlc.sim.friction import joint_friction
from gtctlc.study.experiment import build_experiment

from conftest import cli, one_error

pytestmark = [pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning"),
              pytest.mark.filterwarnings("ignore::gtctlc.errors.GainSofteningWarning")]

PUMA_URDF = Path(__file__).resolve().parents[1] / "urdf" / "puma560_3dof.urdf"


def _data(robot=None, realism=None, disturbance=None, saturate=True, controllers=None,
          **bench):
    data = {
        "robot": {"urdf": "puma560_3dof.urdf", "home": [-0.5, -0.5, -1.0],
                  "armature": [0.784, 2.325, 0.577],
                  "known_nonphysical_inertias": ["link1", "link3"], **(robot or {})},
        "simulation": {"duration": 2.5, "saturate": saturate},
        "reference": {"amplitude": 0.5},
        "controllers": controllers or {"CTC": {}},
        "bench": {"levels": 3, "quintic_duration": 1.0, "transient": 1.5, **bench}}
    if realism is not None:
        data["realism"] = realism
    if disturbance is not None:
        data["scenarios"] = {"disturbance": disturbance}
    return data


def _exp(**kw):
    return build_experiment(parse_config(_data(**kw)))


@pytest.mark.parametrize("kw, criteria, match", [
    ({}, ["friction"], r"bench criterion 'friction' on the arm '[^']+': its reference \(the "
     r"URDF's <dynamics> friction and damping\) is zero on every joint, so friction ×0…2 "
     r"would score the nominal run 3 times: expected a \[bench\] friction_preset \(the "
     r"realism presets with friction: [^)]*puma-1khz"),
    ({}, None, r"bench criterion 'friction'.*or leave 'friction' out of bench.criteria"),
    ({"realism": {"friction": {"viscous": 1.0, "scale": 0.0}}}, ["friction"],
     r"its reference \(the \[realism\] table's friction of '[^']+'\) is zero"),
    ({"realism": {"friction": {"viscous": 0.0, "coulomb": 0.0}}}, ["friction"],
     r"is zero on every joint"),
    ({"friction_preset": "puma-1khz", "disturbance": {"signal_power": [0.0, 0.0, 0.0]}},
     ["mass", "noise"], r"bench criterion 'noise' on the arm '[^']+': its reference, the "
     r"signal's power P_signal, is zero on every joint"),
])
def test_a_criterion_with_nothing_to_scale_is_a_config_error(kw, criteria, match):
    with pytest.raises(ConfigError, match=match):
        run_bench(parse_config(_data(**kw)), criteria=criteria)


def test_the_ur5_has_no_friction_to_scale():
    """example-robot-data's UR5 (ur5_bench leaves friction out for this reason)."""
    from gtctlc.config import load_config

    cfg = load_config("ur5_bench")
    with pytest.raises(ConfigError, match=r"bench criterion 'friction' on the arm '[^']*ur5"):
        run_bench(cfg, criteria=["friction"], levels=2)


def test_through_the_cli_one_line_exit_2_and_no_folder(tmp_path, capsys):
    path = tmp_path / "nofriction.toml"
    path.write_text(parse_config(_data()).to_toml(), encoding="utf-8")
    status, _, err = cli(capsys, "bench", path, "--criteria", "payload,friction",
                         "--out", tmp_path / "out", "-q")
    assert status == 2
    one_error(err, r"bench criterion 'friction' on the arm .* expected a \[bench\] "
                   r"friction_preset")
    assert not (tmp_path / "out").exists()


def test_a_joint_without_an_effort_limit_is_never_pushed(tmp_path):
    text = PUMA_URDF.read_text(encoding="utf-8").replace('effort="186.4"', 'effort="0"')
    assert 'effort="0"' in text
    urdf = tmp_path / "puma_no_limit.urdf"
    urdf.write_text(text, encoding="utf-8")
    exp = _exp(robot={"urdf": str(urdf)}, saturate=False,  # unlimited: no saturation,
               controllers={"CTC": {"kp": 100.0, "kv": 20.0}})  # nor automatic gains
    assert exp.robot.effort_limits[1] == 0.0
    check_references(exp, ["mass", "payload", "delay"])  # no push: the limit unused
    with pytest.raises(ConfigError, match=r"joint 'joint2' has effort limit 0 N·m .*the bench "
                       r"criterion 'pushes' on the arm '[^']+' \(pushes as a share of each "
                       r"joint's effort limit\) cannot do without it: give robot.effort_limits"):
        check_references(exp, ["mass", "pushes"])


@pytest.mark.parametrize("kw", [
    {"friction_preset": "puma-1khz"},
    {"realism": {"friction": {"viscous": [0.0, 0.0, 2.0]}}},   # one joint is enough
    {"realism": {"friction": {"coulomb_positive": [0.0, 1.0, 0.0],
                              "coulomb_negative": 0.0}}},
])
def test_a_reference_friction_passes_and_its_levels_scale_it(kw):
    from gtctlc.bench.loop_levels import reference_friction

    exp = _exp(**kw)
    assert friction_scales_something(exp)
    check_references(exp, ["friction", "pushes", "noise"], signal_power=[0.0, 0.0, 1.0])
    ref = reference_friction(exp.config.realism, exp.config.bench)
    # the criterion's level ×2 against ×1, and the Robot's own options (none here) alone
    one, two, alone = (joint_friction([t], [exp.robot]) for t in (
        ref, dataclasses.replace(ref, scale=2 * ref.scale), None))
    for f in ("viscous", "coulomb_positive", "coulomb_negative"):
        a, b, c = getattr(one, f), getattr(two, f), getattr(alone, f)
        np.testing.assert_allclose(b - c, 2 * (a - c), rtol=1e-15, atol=0)
    assert np.any(one.viscous != alone.viscous) or np.any(
        one.coulomb_positive != alone.coulomb_positive)


def test_absolute_criteria_need_no_reference():
    """No friction, P_signal zero: mass, payload, σ_q, lag and delay still run."""
    exp = _exp()
    assert not friction_scales_something(exp)
    check_references(exp, ["mass", "payload", "measurement_noise", "actuator_lag", "delay"],
                     signal_power=[0.0, 0.0, 0.0])
