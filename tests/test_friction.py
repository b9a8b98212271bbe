"""Joint friction in the plant: the formula on a prescribed velocity profile, the
Stribeck curve's limits, the Robot's options as the special case (same bits), the URDF's
<dynamics> read and overridden, and the plant's q̈ with it against Robot.forward_dynamics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtctlc.errors import ConfigError
from gtctlc.robot import Robot
from gtctlc.sim.actuation import BatchActuation
from gtctlc.sim.drive import DrivePlant
from gtctlc.sim.friction import joint_friction, urdf_friction
from gtctlc.sim.plant import BatchPlant
from gtctlc.sim.realism import Friction

from conftest import DATA

PUMA = dict(viscous=[5.80, 9.50, 3.98], coulomb_positive=[24.7, 13.6, 7.09],
            coulomb_negative=[27.2, 7.65, 5.64])


def _formula(v, fcp, fcn, fs, vs, delta, fv, eps):
    """r(q̇) per element, written out with math (the test's own reference)."""
    fc = fcp if v >= 0 else fcn
    return (fc + (fs - fc) * math.exp(-(abs(v) / vs) ** delta)) * math.tanh(v / eps) + fv * v


def test_friction_matches_the_formula_on_a_velocity_profile(puma_bare):
    table = Friction(**PUMA, static=[30.0, 16.0, 9.0], stribeck_velocity=[0.1, 0.05, 0.2],
                     stribeck_exponent=[2.0, 1.0, 1.5], smoothing=1e-3)
    f = joint_friction([table], [puma_bare])
    v = np.linspace(-3.0, 3.0, 601)[:, None] * np.array([1.0, 0.7, 1.3])
    got = f.resistance(v)
    fs, vs, de = [30.0, 16.0, 9.0], [0.1, 0.05, 0.2], [2.0, 1.0, 1.5]
    want = np.array([[_formula(x, PUMA["coulomb_positive"][j], PUMA["coulomb_negative"][j],
                               fs[j], vs[j], de[j], PUMA["viscous"][j], 1e-3)
                      for j, x in enumerate(row)] for row in v])
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-12)


def test_stribeck_limits_static_at_rest_coulomb_plus_viscous_fast(puma_bare):
    """Just off rest (v_ε ≪ q̇ ≪ v_s) r ≈ F_s; fast (q̇ ≫ v_s) r ≈ F_c± + F_v·q̇."""
    table = Friction(**PUMA, static=40.0, stribeck_velocity=0.1, smoothing=1e-5)
    f = joint_friction([table], [puma_bare])
    slow = 1e-3
    np.testing.assert_allclose(f.resistance(np.full((1, 3), slow))[0],
                               40.0 + np.array(PUMA["viscous"]) * slow, rtol=1e-3)
    np.testing.assert_allclose(f.resistance(np.full((1, 3), -slow))[0],
                               -40.0 - np.array(PUMA["viscous"]) * slow, rtol=1e-3)
    fast = 5.0
    np.testing.assert_allclose(f.resistance(np.full((1, 3), fast))[0],
                               np.array(PUMA["coulomb_positive"])
                               + np.array(PUMA["viscous"]) * fast, rtol=1e-12)
    np.testing.assert_allclose(f.resistance(np.full((1, 3), -fast))[0],
                               -np.array(PUMA["coulomb_negative"])
                               - np.array(PUMA["viscous"]) * fast, rtol=1e-12)


def test_the_robots_own_friction_is_the_special_case_bit_for_bit(puma_bare):
    robot = puma_bare.perturbed(viscous_friction=[1.0, 2.0, 0.5],
                                    coulomb_friction=[3.0, 0.0, 1.0])
    f = joint_friction([None], [robot])
    v = np.random.default_rng(1).normal(0, 0.05, (200, 3))
    np.testing.assert_array_equal(f.resistance(v),
                                  np.array([robot.friction_torque(row) for row in v]))


@pytest.fixture(scope="module")
def planar_with_dynamics(tmp_path_factory):
    text = (DATA / "planar2.urdf").read_text()
    text = text.replace('effort="100" velocity="5"/>',
                        'effort="100" velocity="5"/>\n    <dynamics damping="0.7" friction="1.5"/>')
    path = tmp_path_factory.mktemp("urdf") / "planar2_dyn.urdf"
    path.write_text(text)
    return Robot.from_urdf(path)


def test_urdf_dynamics_are_read_and_config_keys_override_them(planar_with_dynamics):
    fv, fcp, fcn = urdf_friction(planar_with_dynamics)
    np.testing.assert_array_equal(fv, [0.7, 0.0])
    np.testing.assert_array_equal(fcp, [1.5, 0.0])
    np.testing.assert_array_equal(fcn, [1.5, 0.0])
    f = joint_friction([Friction(), Friction(coulomb=[2.0, 0.5]), Friction(urdf=False)],
                       [planar_with_dynamics] * 3)
    np.testing.assert_array_equal(f.viscous, [[0.7, 0.0], [0.7, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(f.coulomb_positive, [[1.5, 0.0], [2.0, 0.5], [0.0, 0.0]])
    np.testing.assert_array_equal(f.coulomb_negative, f.coulomb_positive)


def test_the_plants_acceleration_subtracts_the_friction(puma_bare):
    """The drive plant's q̈ = ABA(q, q̇, τ − r(q̇)): Robot.forward_dynamics of the torque
    less the formula's friction, on random states."""
    table = Friction(**PUMA, static=30.0)
    plant = BatchPlant([puma_bare] * 5)
    f = joint_friction([table] * 5, plant.robots)
    act = BatchActuation([None] * 5, plant.effort, puma_bare.joint_names)
    rng = np.random.default_rng(3)
    stage = np.zeros((3, 5, 3))
    stage[0] = rng.uniform(-1, 1, (5, 3))
    stage[1] = rng.normal(0, 0.3, (5, 3))
    u = rng.normal(0, 20, (5, 3))
    DrivePlant(plant, act, f, None).stage(u, stage, None)()
    for b in range(5):
        r = np.array([_formula(x, PUMA["coulomb_positive"][j], PUMA["coulomb_negative"][j],
                               30.0, 0.1, 2.0, PUMA["viscous"][j], 1e-2)
                      for j, x in enumerate(stage[1, b])])
        np.testing.assert_allclose(
            stage[2, b], puma_bare.forward_dynamics(stage[0, b], stage[1, b], u[b] - r),
            rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("table, match", [
    (dict(coulomb=1.0, coulomb_positive=2.0), "not both"),
    (dict(viscous=-1.0), "viscous"),
    (dict(smoothing=0.0), "smoothing"),
    (dict(stribeck_velocity=0.0), "stribeck_velocity"),
])
def test_bad_friction_tables(table, match):
    with pytest.raises(ConfigError, match=match):
        Friction(**table)


def test_static_below_coulomb_is_refused(puma_bare):
    with pytest.raises(ConfigError, match="static on joint 'joint1' = 10 N·m.*27.2"):
        joint_friction([Friction(**PUMA, static=10.0)], [puma_bare])
