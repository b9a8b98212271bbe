"""The nominal arm a config describes: :func:`build_robot`.

A config's ``[robot]`` table (a shipped or given URDF, or an example-robot-data name, with
its joints, locked joints, armature, friction, limits and mesh allowances) becomes a
:class:`~gtctlc.robot.model.Robot`. It reads the config's fields only (the config package
is imported for type checking), so that the experiment (:mod:`gtctlc.study.experiment`)
and a finished run folder's videos (:mod:`gtctlc.output.videos`) build the same arm.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from gtctlc.errors import RobotError
from gtctlc.robot.loading import shipped_urdf
from gtctlc.robot.model import Robot

if TYPE_CHECKING:
    from gtctlc.config import Config

__all__ = ["build_robot"]


def build_robot(cfg: Config) -> Robot:
    """The nominal Robot of a config."""
    rc = cfg.robot
    kwargs: dict[str, Any] = dict(
        joints=rc.joints, locked=rc.locked, armature=rc.armature,
        viscous_friction=rc.viscous_friction, coulomb_friction=rc.coulomb_friction,
        known_nonphysical_inertias=tuple(rc.known_nonphysical_inertias),
        allow_external_meshes=rc.allow_external_meshes,
    )
    if rc.max_mesh_mb is not None:
        kwargs["max_mesh_mb"] = rc.max_mesh_mb
    if rc.example_robot_data is not None:
        robot = Robot.from_example_robot_data(rc.example_robot_data, **kwargs)
    else:
        assert rc.urdf is not None
        path = cfg.resolve_path(rc.urdf)
        if not path.is_file() and "/" not in rc.urdf:
            try:
                path = shipped_urdf(rc.urdf)
            except RobotError:
                raise RobotError(f"URDF file not found: {str(path)!r} (robot.urdf)") from None
        robot = Robot.from_urdf(path, **kwargs)
    if any(x is not None for x in (rc.effort_limits, rc.lower_limits, rc.upper_limits)):
        robot.set_limits(effort=rc.effort_limits, lower=rc.lower_limits, upper=rc.upper_limits)
    return robot
