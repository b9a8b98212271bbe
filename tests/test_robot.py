"""Robot: dynamics identities, reduction, perturbation, discovery, and bad input."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pinocchio as pin
import pytest

from gtctlc.errors import GtctlcError, PhysicalInertiaWarning, RobotError
from gtctlc.robot import (
    PUMA560_ARMATURE,
    Payload,
    Robot,
    example_robot_urdfs,
    shipped_urdf,
)
from gtctlc.robot.model import PUMA560_NONPHYSICAL_INERTIAS

from conftest import DATA, random_states

TOL = 1e-9


def test_mass_matrix_symmetric_positive_definite(puma, rng):
    """pin.crba itself fills both triangles (pin ≥ 3; older releases filled only the
    upper one), and Robot.mass_matrix equals it."""
    data = puma.model.createData()
    for q, _, _ in random_states(puma, rng, 20):
        raw = np.array(pin.crba(puma.model, data, q))
        np.testing.assert_allclose(np.tril(raw, -1), np.triu(raw, 1).T, atol=1e-12)
        M = puma.mass_matrix(q)
        np.testing.assert_allclose(M, raw, atol=1e-12)
        assert np.min(np.linalg.eigvalsh(M)) > 0


def test_equation_of_motion_and_forward_dynamics(puma, rng):
    for q, v, a in random_states(puma, rng, 20):
        tau = puma.mass_matrix(q) @ a + puma.nonlinear_effects(q, v)
        np.testing.assert_allclose(tau, pin.rnea(puma.model, puma.model.createData(), q, v, a),
                                   atol=TOL, rtol=0)
        np.testing.assert_allclose(puma.inverse_dynamics(q, v, a), tau, atol=TOL, rtol=0)
        np.testing.assert_allclose(puma.forward_dynamics(q, v, tau), a, atol=TOL, rtol=0)


def test_gravity_is_nonlinear_effects_at_rest(puma, rng):
    for q, _, _ in random_states(puma, rng, 5):
        np.testing.assert_allclose(puma.gravity(q), puma.nonlinear_effects(q, 0 * q),
                                   atol=TOL, rtol=0)


def test_armature_adds_to_the_diagonal(puma, puma_bare, rng):
    for q, v, _ in random_states(puma, rng, 5):
        np.testing.assert_allclose(puma.mass_matrix(q) - puma_bare.mass_matrix(q),
                                   np.diag(PUMA560_ARMATURE), atol=TOL, rtol=0)
        np.testing.assert_allclose(puma.nonlinear_effects(q, v),
                                   puma_bare.nonlinear_effects(q, v), atol=TOL, rtol=0)
    # Jm·G² of Corke's Puma560 (DESIGN.md: 0.784, 2.325, 0.577 kg·m²)
    np.testing.assert_allclose(PUMA560_ARMATURE, [0.784, 2.325, 0.577], atol=6e-4)


def test_puma_limits_are_real_values(puma):
    np.testing.assert_allclose(puma.lower_limits, [-2.7925, -0.7854, -3.9270], atol=1e-4)
    np.testing.assert_allclose(puma.upper_limits, [2.7925, 3.9270, 0.7854], atol=1e-4)
    assert np.all(puma.effort_limits > 50) and np.all(puma.effort_limits < 500)
    assert puma.joint_names == ["joint1", "joint2", "joint3"]


def test_inertia_warning_names_link_and_values():
    """A user's copy of the PUMA warns for both links; the shipped arm acknowledges them."""
    with pytest.warns(PhysicalInertiaWarning) as caught:
        Robot.from_urdf(shipped_urdf("puma560_3dof.urdf"))
    messages = [str(w.message) for w in caught]
    assert len(messages) == 2
    assert re.search(r"link 'link1'.*\(0, 0, 0\.35\).*0 \+ 0 < 0\.35", messages[0])
    assert re.search(r"link 'link3'.*0\.0125.*0\.086", messages[1])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Robot.puma560()
        Robot.from_urdf(shipped_urdf("puma560_3dof.urdf"),
                        known_nonphysical_inertias=PUMA560_NONPHYSICAL_INERTIAS)


def test_reduced_model_keeps_named_joints_and_locks_the_rest():
    full = Robot.from_example_robot_data("ur5")
    keep = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"]
    locked = {"wrist_1_joint": 0.3, "wrist_2_joint": -0.4, "wrist_3_joint": 0.0}
    red = Robot.from_example_robot_data("ur5", joints=keep, locked=locked)
    assert red.joint_names == keep and red.nv == 3
    # Independent check: the full model's gravity at the locked pose, kept joints only.
    rng = np.random.default_rng(3)
    for _ in range(5):
        q3 = rng.uniform(-1, 1, 3)
        qfull = np.concatenate([q3, [0.3, -0.4, 0.0]])
        np.testing.assert_allclose(red.gravity(q3), full.gravity(qfull)[:3], atol=TOL, rtol=0)
        np.testing.assert_allclose(red.mass_matrix(q3), full.mass_matrix(qfull)[:3, :3],
                                   atol=TOL, rtol=0)


def test_example_robot_data_is_found_through_package_files():
    urdfs = example_robot_urdfs()
    for name in ("ur5", "panda", "double_pendulum"):
        assert name in urdfs and urdfs[name].is_file()
        assert "example-robot-data" in str(urdfs[name])


def test_perturbed_scales_masses_and_adds_payload(puma, rng):
    plant = puma.perturbed(mass_scale=[1.0, 1.5, 1.5])
    total = sum(i.mass for i in puma.model.inertias)
    scaled = sum(i.mass for i in plant.model.inertias)
    np.testing.assert_allclose(scaled - total, 0.5 * (17.4 + 4.8), atol=1e-12)
    # Scaling every mass and inertia by s scales M-without-armature and g by s.
    bare = Robot(pin.Model(puma.model), name="bare")
    bare.model.armature[:] = 0
    double = bare.perturbed(mass_scale=2.0)
    for q, v, _ in random_states(puma, rng, 5):
        np.testing.assert_allclose(double.mass_matrix(q), 2 * bare.mass_matrix(q), atol=TOL)
        np.testing.assert_allclose(double.nonlinear_effects(q, v),
                                   2 * bare.nonlinear_effects(q, v), atol=TOL)
    # A payload m at the wrist centre adds m·g·(lever arm) to the gravity torque of joint 2.
    m = 2.0
    loaded = puma.perturbed(payload=Payload(m, "wrist_centre", radius=0.0))
    q = np.array([0.0, 0.0, 0.0])
    p = puma.frame_placement(q, "wrist_centre").translation
    origin2 = puma.frame_placement(q, "link2").translation
    lever = p - origin2
    axis2 = puma.frame_placement(q, "link2").rotation[:, 2]
    expected = np.dot(np.cross(lever, np.array([0, 0, -9.81 * m])), axis2)
    np.testing.assert_allclose(loaded.gravity(q)[1] - puma.gravity(q)[1], -expected, atol=1e-9)
    # the original is untouched
    assert sum(i.mass for i in puma.model.inertias) == pytest.approx(total)


def test_robot_pickles(puma):
    import pickle

    copy = pickle.loads(pickle.dumps(puma))
    q = np.array([0.1, 0.2, -0.3])
    np.testing.assert_array_equal(copy.mass_matrix(q), puma.mass_matrix(q))


def _geometry(visual) -> list:
    return [(g.name, g.parentJoint, g.meshPath, g.placement.homogeneous.round(12).tolist())
            for g in visual.geometryObjects]


def test_the_meshes_are_read_on_first_use_reduced_like_the_model():
    """Only animations need the visual geometry, and reading a UR5's meshes takes ~100 ×
    the dynamics: a Robot reads them when its visual_model is first used. They are then
    what an eager load of the same reduced arm gives, shared by copies, and a pickle
    carries the recipe, not the meshes."""
    import pickle

    from gtctlc.robot.loading import load_urdf

    keep = ["shoulder_lift_joint", "elbow_joint"]
    locked = {"shoulder_pan_joint": 0.3, "wrist_1_joint": -0.5}
    arm = Robot.from_example_robot_data("ur5", joints=keep, locked=locked)
    assert arm._visuals._model is None  # not read yet
    model, eager, _ = load_urdf(arm.urdf_path, joints=keep, locked=locked)
    shipped = pickle.dumps(arm)
    visual = arm.visual_model
    assert _geometry(visual) == _geometry(eager) and visual.ngeoms == eager.ngeoms == 7
    assert arm.visual_model is visual and arm.perturbed(mass_scale=2.0).visual_model is visual
    assert len(shipped) < 2**20  # the read meshes pickle to ~170 MB
    assert _geometry(pickle.loads(shipped).visual_model) == _geometry(eager)
    assert Robot.from_example_robot_data("ur5", load_visuals=False).visual_model is None


def test_a_missing_mesh_is_an_error_where_the_geometry_is_used(tmp_path):
    urdf = _write(tmp_path, (DATA / "planar2.urdf").read_text().replace(
        "</link>", "<visual><geometry><mesh filename='gone.stl'/></geometry></visual></link>",
        1))
    arm = Robot.from_urdf(urdf)  # the dynamics need no mesh
    assert arm.nv == 2
    with pytest.raises(RobotError, match=r"^Pinocchio cannot build a model from .*: Mesh "
                                         r"gone.stl could not be found\.$"):
        _ = arm.visual_model


def test_friction_is_subtracted_in_forward_dynamics(planar2):
    rough = planar2.perturbed(mass_scale=1.0, viscous_friction=[0.5, 0.2])
    q, v, tau = np.array([0.2, -0.1]), np.array([1.0, -2.0]), np.array([1.0, 0.5])
    expected = np.linalg.solve(planar2.mass_matrix(q),
                               tau - planar2.nonlinear_effects(q, v) - np.array([0.5, -0.4]))
    np.testing.assert_allclose(rough.forward_dynamics(q, v, tau), expected, atol=1e-10)


BAD_ROBOTS = [
    (lambda tmp: Robot.from_urdf(tmp / "missing.urdf"), "missing.urdf"),
    (lambda tmp: Robot.from_urdf(_write(tmp, "<robot name='x'><link name='a'>")),
     "malformed URDF"),
    (lambda tmp: Robot.from_urdf(DATA / "planar2.urdf", joints=["joint1", "jiont2"]),
     "jiont2.*did you mean 'joint2'"),
    (lambda tmp: Robot.from_example_robot_data("ur55"), "ur55"),
    (lambda tmp: Robot.from_urdf(DATA / "planar2.urdf", armature=[1.0, 2.0, 3.0]),
     r"armature.*expected a scalar or 2 values"),
    (lambda tmp: Robot.from_urdf(DATA / "planar2.urdf").perturbed(
        payload=Payload(1.0, "no_such_frame")), "no_such_frame"),
    (lambda tmp: Robot.from_urdf(DATA / "planar2.urdf").perturbed(mass_scale=-1.0),
     "mass_scale"),
]


def _write(tmp, text):
    p = tmp / "bad.urdf"
    p.write_text(text)
    return p


@pytest.mark.parametrize("build, match", BAD_ROBOTS)
def test_bad_robot_input(tmp_path, build, match):
    with pytest.raises(RobotError, match=match) as info:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            build(tmp_path)
    assert isinstance(info.value, GtctlcError) and isinstance(info.value, ValueError)
