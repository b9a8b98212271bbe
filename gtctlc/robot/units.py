"""The unit of each joint: revolute joints move in rad (rad/s, N·m), prismatic ones in m
(m/s, N).

Figures and messages label each joint with its own unit (:func:`joint_units`); the
metric keys keep their names (``steady_state_error_rad`` is in m on a prismatic joint,
as DESIGN.md's "Metrics" says), and a table's unit is the joint's: :func:`unit_for` turns
a revolute joint's unit (``rad``, ``N·m``, ``N²·m²·s`` …) into a joint's,
:func:`units_label` names a column's unit over several joints (``rad or m`` on an arm
with both kinds).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import NamedTuple

__all__ = ["PRISMATIC", "REVOLUTE", "JointUnits", "joint_unit_map", "joint_units",
           "unit_for", "units_label"]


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


def joint_unit_map(robot) -> dict[str, JointUnits]:
    """Each joint's units by joint name (a :class:`~gtctlc.robot.Robot`'s kept joints)."""
    return dict(zip(robot.joint_names, joint_units(robot.model), strict=True))


#: A revolute joint's units and a prismatic joint's, in the order they are replaced.
_PRISMATIC_SPELLING = (("N²·m²", "N²"), ("N·m", "N"), ("rad", "m"))


def unit_for(unit: str, joint: JointUnits = REVOLUTE) -> str:
    """A unit stated for a revolute joint (rad, N·m and their products, as the metrics
    are, :data:`gtctlc.analysis.metrics.METRIC_UNITS`) as it is on ``joint``: on a
    prismatic joint rad → m and N·m → N (``rad·s`` → ``m·s``, ``N²·m²·s`` → ``N²·s``,
    ``N·m/s`` → ``N/s``); ``%``, ``s`` and the like unchanged."""
    if joint != PRISMATIC:
        return unit
    for revolute, prismatic in _PRISMATIC_SPELLING:
        unit = unit.replace(revolute, prismatic)
    return unit


def units_label(unit: str, joints: Iterable[JointUnits]) -> str:
    """The unit of a column whose rows are these joints: their one unit, or each unit in
    turn (``rad or m``) when they differ; ``unit`` itself for no joint."""
    spelled = list(dict.fromkeys(unit_for(unit, j) for j in joints))
    return " or ".join(spelled) if spelled else unit
