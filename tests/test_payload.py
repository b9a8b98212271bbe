"""The payload plant variation: a point mass at a frame, in the plant and (known) the model.

Checked against computations that do not use the composition under test: the arm's total
mass and centre of mass from Pinocchio's ``centerOfMass`` (nominal mass and COM, and the
point's position from the frame's placement), and the gravity torque the point adds, by
hand: Δg(q) = m·g₀·∂p_z/∂q with ∂p_z/∂q by central differences of the point's height.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gtctlc.errors import RobotError
from gtctlc.robot.payload import PayloadVariation, tool_frame

G0 = 9.81
OFFSET = (0.03, -0.02, 0.05)


def _point(robot, q, frame, offset):
    """World position of the point mass [m] (the frame's placement applied to the offset)."""
    oMf = robot.frame_placement(q, frame)
    return oMf.translation + oMf.rotation @ np.asarray(offset)


def _mass_and_com(robot, q):
    data = robot.model.createData()
    com = pin.centerOfMass(robot.model, data, q)
    return sum(i.mass for i in robot.model.inertias[1:]), np.array(com)


@pytest.mark.parametrize("q", [np.array([-0.5, -0.5, -1.0]), np.array([0.3, 0.7, -0.2])])
def test_total_mass_and_centre_of_mass(puma, q):
    m = 2.5
    plant = PayloadVariation(m, "wrist_centre", OFFSET).plant(puma)
    m0, c0 = _mass_and_com(puma, q)
    m1, c1 = _mass_and_com(plant, q)
    assert m1 == pytest.approx(m0 + m, abs=1e-12)
    expected = (m0 * c0 + m * _point(puma, q, "wrist_centre", OFFSET)) / (m0 + m)
    np.testing.assert_allclose(c1, expected, atol=1e-12)


def test_gravity_torque_by_hand(puma):
    q = np.array([0.2, -0.4, -0.9])
    m = 1.7
    plant = PayloadVariation(m, "wrist_centre", OFFSET).plant(puma)
    h = 1e-6
    dz = np.array([(_point(puma, q + h * e, "wrist_centre", OFFSET)[2]
                    - _point(puma, q - h * e, "wrist_centre", OFFSET)[2]) / (2 * h)
                   for e in np.eye(3)])
    np.testing.assert_allclose(plant.gravity(q) - puma.gravity(q), m * G0 * dz, atol=1e-7)
    assert np.max(np.abs(m * G0 * dz)) > 1.0  # the load is felt (N·m)


def test_a_point_mass_has_no_rotational_inertia_of_its_own(puma):
    """At the frame's origin the body's inertia grows by m·(|c|²I − ccᵀ) about the body
    origin only: the payload adds no spin inertia of a sphere."""
    q = np.zeros(3)
    m = 2.0
    plant = PayloadVariation(m, "wrist_centre").plant(puma)
    fid = puma.frame_id("wrist_centre")
    joint = puma.model.frames[fid].parentJoint
    c = puma.model.frames[fid].placement.translation
    added = (plant.model.inertias[joint].matrix() - puma.model.inertias[joint].matrix())
    skew = pin.skew(c)
    expected = np.block([[m * np.eye(3), -m * skew], [m * skew, -m * skew @ skew]])
    np.testing.assert_allclose(added, expected, atol=1e-12)
    assert not np.allclose(plant.mass_matrix(q), puma.mass_matrix(q))


def test_known_or_unknown_to_the_model(puma):
    q = np.array([-0.5, -0.5, -1.0])
    unknown = PayloadVariation(2.0, "wrist_centre")
    known = PayloadVariation(2.0, "wrist_centre", known=True)
    assert unknown.model(puma) is puma  # the model-based laws keep the nominal model
    np.testing.assert_allclose(known.model(puma).gravity(q), known.plant(puma).gravity(q),
                               atol=1e-12)
    np.testing.assert_allclose(known.model(puma).mass_matrix(q),
                               known.plant(puma).mass_matrix(q), atol=1e-12)
    assert PayloadVariation(0.0).plant(puma) is puma  # no load, the nominal arm


def test_tool_frame(puma):
    assert tool_frame(puma) == puma.frame_names[-1] == "wrist_centre"
    assert tool_frame(puma, "link2") == "link2"
    with pytest.raises(RobotError, match="unknown frame 'wrist' on puma560_3dof; expected "
                                         "one of: .*wrist_centre"):
        tool_frame(puma, "wrist")


@pytest.mark.parametrize("kwargs, match", [
    ({"mass": -1.0}, r"payload mass = -1.0: expected a finite number ≥ 0 kg"),
    ({"mass": float("nan")}, "payload mass"),
    ({"mass": 1.0, "offset": (0.0, 0.0)}, r"payload offset = \(0.0, 0.0\): expected 3"),
    ({"mass": 1.0, "offset": (0.0, 0.0, float("inf"))}, "payload offset"),
])
def test_bad_payloads(kwargs, match):
    with pytest.raises(RobotError, match=match):
        PayloadVariation(**kwargs)
