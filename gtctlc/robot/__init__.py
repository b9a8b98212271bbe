"""The arm: a URDF in Pinocchio with its exact dynamics, its loading, perturbed copies.

* :mod:`~gtctlc.robot.model`: :class:`Robot` (joints, limits, M, N, g, ABA).
* :mod:`~gtctlc.robot.loading`: shipped URDFs, example-robot-data, checks, reduction.
* :mod:`~gtctlc.robot.perturb`: :class:`Payload` and :func:`scaled_plant`, the
  model-error plant.
* :mod:`~gtctlc.robot.configured`: :func:`build_robot`, the nominal arm of a config.
* :mod:`~gtctlc.robot.catalog`: which example-robot-data robots are arms
  (:func:`robot_catalog`, :func:`arms`; ``gtctlc robots``).
"""

from gtctlc.robot.catalog import arms, robot_catalog
from gtctlc.robot.loading import example_robot_urdfs, shipped_urdf
from gtctlc.robot.model import PUMA560_ARMATURE, Robot
from gtctlc.robot.perturb import Payload, scaled_plant

__all__ = ["PUMA560_ARMATURE", "Payload", "Robot", "arms", "example_robot_urdfs",
           "robot_catalog", "scaled_plant", "shipped_urdf"]
