"""The unit of each joint: revolute joints move in rad (rad/s, N·m), prismatic ones in m
(m/s, N).

Figures and messages label each joint with its own unit (:func:`joint_units`); the
metric keys keep their names (``steady_state_error_rad`` is in m on a prismatic joint,
as DESIGN.md's "Metrics" says).
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["PRISMATIC", "REVOLUTE", "JointUnits", "joint_units"]


class JointUnits(NamedTuple):
    """A joint's units: position, velocity, effort."""

    position: str
    velocity: str
    effort: str


REVOLUTE = JointUnits("rad", "rad/s", "N·m")
PRISMATIC = JointUnits("m", "m/s", "N")


def joint_units(model) -> list[JointUnits]:
    """The units of each joint of a Pinocchio model, in model order (prismatic: Pinocchio's
    ``JointModelP*`` and ``JointModelPrismaticUnaligned``; every other joint gtctlc
    simulates is revolute)."""
    kinds = []
    for j in range(1, model.njoints):
        name = model.joints[j].shortname()
        kinds.append(PRISMATIC if name.startswith("JointModelP") else REVOLUTE)
    return kinds
