"""Perturbed plants: scaled link masses and inertias, and a payload at a frame.

The model-error scenario and every Monte Carlo plant are built here, by
:func:`scaled_plant`, from the nominal Robot: CTC and SMC keep the nominal model while
the plant they control is the perturbed copy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from gtctlc.checks import number
from gtctlc.errors import RobotError

if TYPE_CHECKING:
    from gtctlc.robot.model import Robot

__all__ = ["Payload", "attach_payload", "scale_inertias", "scaled_plant"]


@dataclass(frozen=True)
class Payload:
    """A point-like payload rigidly attached to a frame of the arm.

    Attributes:
        mass: Payload mass [kg], > 0.
        frame: Name of the Pinocchio frame it is attached to (a URDF link or fixed frame).
        offset: Position of its centre of mass in that frame [m].
        radius: Radius of the solid sphere used for its rotational inertia [m].
    """

    mass: float
    frame: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.05


def scale_inertias(model: pin.Model, mass_scale: np.ndarray, inertia_scale: np.ndarray) -> None:
    """Scale, in place, the mass and the rotational inertia of the body of each joint.

    Args:
        model: The (copied) model to change.
        mass_scale: Factor per joint body (n,), > 0.
        inertia_scale: Factor on the inertia about the COM per joint body (n,), > 0.
    """
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        k = model.joints[j].idx_v
        model.inertias[j] = pin.Inertia(
            inertia.mass * mass_scale[k], inertia.lever, inertia.inertia * inertia_scale[k]
        )


def attach_payload(model: pin.Model, frame_id: int, payload: Payload) -> None:
    """Add, in place, a solid-sphere payload to the body carrying frame ``frame_id``.

    Raises:
        RobotError: the payload mass is not a finite number > 0 kg.
    """
    number(payload.mass, "payload mass", error=RobotError, sign="positive", unit="kg")
    frame = model.frames[frame_id]
    local = pin.Inertia.FromSphere(payload.mass, payload.radius)
    placement = frame.placement * pin.SE3(np.eye(3), np.asarray(payload.offset, float))
    model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + placement.act(local)


def scaled_plant(robot: Robot, *, name: str, mass_scale: float | Sequence[float] = 1.0,
                 inertia_scale: float | Sequence[float] | None = None,
                 payload_mass: float = 0.0, payload_frame: str | None = None,
                 payload_offset: Sequence[float] = (0.0, 0.0, 0.0),
                 extra_viscous_friction: float | Sequence[float] | None = None) -> Robot:
    """A model-error plant: the robot with scaled links, a payload and added friction.

    Args:
        robot: The nominal robot (left unchanged).
        name: Name of the plant.
        mass_scale: Factor on each link body's mass, scalar or per joint, > 0.
        inertia_scale: Factor on each link's inertia about its COM; None = mass_scale.
        payload_mass: Point payload [kg] (0: none).
        payload_frame: Frame carrying it (needed when payload_mass > 0).
        payload_offset: Its centre of mass in that frame [m].
        extra_viscous_friction: Viscous friction added to the robot's [N·m·s/rad].

    Raises:
        RobotError: a payload with no frame, an unknown frame, a bad scale.
    """
    payload = None
    if payload_mass > 0:
        if not payload_frame:
            raise RobotError(f"{name}: payload_mass = {payload_mass} kg but no payload_frame "
                             "to attach it to (scenarios.model_error.payload_frame)")
        ox, oy, oz = (float(v) for v in payload_offset)
        payload = Payload(payload_mass, payload_frame, (ox, oy, oz))
    friction = None
    if extra_viscous_friction is not None and np.any(np.asarray(extra_viscous_friction) != 0):
        friction = robot.viscous_friction + np.asarray(extra_viscous_friction)
    return robot.perturbed(mass_scale=mass_scale, inertia_scale=inertia_scale, payload=payload,
                           viscous_friction=friction, name=name)
