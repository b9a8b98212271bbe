"""The arm: a URDF in Pinocchio with its exact dynamics, its loading, perturbed copies.

* :mod:`~gtctlc.robot.model`: :class:`Robot` (joints, limits, M, N, g, ABA).
* :mod:`~gtctlc.robot.loading`: shipped URDFs, example-robot-data, checks, reduction.
* :mod:`~gtctlc.robot.perturb`: :class:`Payload` and :func:`scaled_plant`, the
  model-error plant.
"""

from gtctlc.robot.loading import example_robot_urdfs, shipped_urdf
from gtctlc.robot.model import PUMA560_ARMATURE, Robot
from gtctlc.robot.perturb import Payload, scaled_plant

__all__ = ["PUMA560_ARMATURE", "Payload", "Robot", "example_robot_urdfs", "scaled_plant",
           "shipped_urdf"]
