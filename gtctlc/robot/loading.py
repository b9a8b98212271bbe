"""Loading an arm: shipped URDFs, example-robot-data, the yourdfpy pre-parse, inertia
checks, and the reduction to the kept joints.

The URDF is parsed by ``yourdfpy`` before Pinocchio sees it, so that a broken file gives
a clear message, and every link's inertia is checked against the triangle inequality: a
violation is reported with a :class:`~gtctlc.errors.PhysicalInertiaWarning` naming link
and values, never corrected silently. Joints that are not kept are locked at a given
pose with ``pinocchio.buildReducedModel``.
"""

from __future__ import annotations

import importlib.metadata
import warnings
from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin

from gtctlc.errors import PhysicalInertiaWarning, RobotError, did_you_mean

__all__ = ["example_robot_urdfs", "load_urdf", "shipped_urdf"]

#: Short names of example-robot-data robots, beside their file stems (an alias wins over a
#: file of the same stem: example-robot-data's ur3.urdf is an empty xacro stub).
ALIASES = {
    "ur5": "ur5_robot",
    "ur3": "ur3_robot",
    "ur10": "ur10_robot",
    "panda": "panda",
    "double_pendulum": "double_pendulum",
}


def _urdf_dirs() -> list[Path]:
    """Where shipped URDFs live: ``gtctlc/urdf`` in a wheel, ``urdf/`` in a source tree."""
    package = Path(__file__).resolve().parents[1]
    return [d for d in (package / "urdf", package.parent / "urdf") if d.is_dir()]


def shipped_urdf(name: str) -> Path:
    """Path of a URDF shipped with gtctlc (the top-level ``urdf/`` folder of the source).

    Args:
        name: File name, e.g. ``"puma560_3dof.urdf"``.
    """
    for folder in _urdf_dirs():
        if (folder / name).is_file():
            return folder / name
    shipped = sorted({p.name for d in _urdf_dirs() for p in d.glob("*.urdf")})
    raise RobotError(f"no shipped URDF named {name!r}{did_you_mean(name, shipped)}")


@cache
def example_robot_urdfs() -> dict[str, Path]:
    """URDFs installed by example-robot-data, by name (file stem, plus short aliases).

    example-robot-data installs its URDFs under the cmeel prefix and has no Python
    loader, so they are found through the installed package's file list.

    Returns:
        Mapping name → absolute URDF path, e.g. ``"ur5"`` → ``.../ur5_robot.urdf``.
    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return {}
    found: dict[str, Path] = {}
    for f in dist.files or ():
        if f.suffix == ".urdf" and "example-robot-data/robots" in str(f):
            path = Path(str(dist.locate_file(f))).resolve()
            found[path.stem] = path
    for alias, stem in ALIASES.items():
        if stem in found:
            found[alias] = found[stem]
    return dict(sorted(found.items()))


def load_urdf(urdf: str | Path, *, joints: Sequence[str] | None = None,
              locked: Mapping[str, float] | None = None, load_visuals: bool = True,
              ) -> tuple[pin.Model, pin.GeometryModel | None, Path]:
    """Parse, check and build a URDF, reduced to the kept joints.

    Args:
        urdf: Path of the URDF file.
        joints: Joints to keep, in model order; None keeps all.
        locked: Positions of locked joints [rad or m], by name (default 0).
        load_visuals: Also build the visual geometry (for animations).

    Returns:
        (model, visual model or None, the URDF's path).

    Raises:
        RobotError: missing or malformed URDF, unknown joint name.
    """
    path = Path(urdf).expanduser()
    if not path.is_file():
        raise RobotError(f"URDF file not found: {str(path)!r}")
    check_link_inertias(parse_with_yourdfpy(path), path)
    model, visual = _build_models(path, load_visuals)
    locked = dict(locked or {})
    all_joints = [model.names[j] for j in range(1, model.njoints)]
    _check_joint_names(all_joints, joints, locked, path.name)
    if joints is not None and set(joints) != set(all_joints):
        model, visual = _reduce(model, visual, list(joints), locked)
    return model, visual, path


def parse_with_yourdfpy(urdf: Path):
    """Parse the URDF with yourdfpy so that a broken file gets a clear message."""
    import xml.etree.ElementTree as ET

    import yourdfpy

    try:  # yourdfpy recovers from broken XML; a broken file must not pass silently
        root = ET.parse(urdf).getroot()
    except ET.ParseError as exc:
        raise RobotError(f"malformed URDF {str(urdf)!r}: {exc}") from exc
    if root.tag != "robot":
        raise RobotError(f"malformed URDF {str(urdf)!r}: root element is <{root.tag}>, "
                         "expected <robot>")
    try:
        return yourdfpy.URDF.load(
            str(urdf),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as exc:  # yourdfpy raises lxml/ValueError/KeyError alike
        raise RobotError(f"malformed URDF {str(urdf)!r}: {exc}") from exc


def check_link_inertias(parsed, urdf: Path) -> None:
    """Warn for every link whose principal moments break the triangle inequality."""
    for link in parsed.robot.links:
        inertial = link.inertial
        if inertial is None or inertial.inertia is None:
            continue
        moments = np.linalg.eigvalsh(np.asarray(inertial.inertia, dtype=float))
        a, b, c = np.sort(moments)
        scale = max(c, 1e-12)
        if a < -1e-12 * scale or a + b < c - 1e-9 * scale:
            warnings.warn(
                f"link {link.name!r} of {urdf.name}: principal inertia moments "
                f"({a:.6g}, {b:.6g}, {c:.6g}) kg·m² break the triangle inequality "
                f"({a:.6g} + {b:.6g} < {c:.6g}): not a physical rigid body; kept as given",
                PhysicalInertiaWarning,
                stacklevel=4,  # the caller of Robot.from_urdf
            )


def _package_dirs(urdf: Path) -> list[str]:
    """Folders against which ``package://`` mesh URIs of a URDF are resolved."""
    dirs = [str(urdf.parent), str(urdf.parent.parent)]
    for parent in urdf.parents:  # .../share/example-robot-data/robots/x/urdf/y.urdf
        if parent.name == "share":
            dirs.append(str(parent))
            break
    return dirs


def _build_models(path: Path, load_visuals: bool):
    """Pinocchio's model (and visual model) of a checked URDF."""
    try:
        if load_visuals:
            model, _, visual = pin.buildModelsFromUrdf(str(path),
                                                       package_dirs=_package_dirs(path))
            return model, visual
        return pin.buildModelFromUrdf(str(path)), None
    except Exception as exc:
        raise RobotError(f"Pinocchio cannot build a model from {str(path)!r}: {exc}") from exc


def _check_joint_names(all_joints: list[str], joints: Sequence[str] | None,
                       locked: Mapping[str, float], urdf_name: str) -> None:
    """Every kept and locked joint exists, none twice, none both kept and locked."""
    if joints is not None:
        joints = list(joints)
        for j in joints:
            if j not in all_joints:
                raise RobotError(
                    f"unknown joint {j!r} in {urdf_name}{did_you_mean(j, all_joints)}")
        if len(set(joints)) != len(joints):
            raise RobotError(f"joints {joints} name a joint more than once")
    for j in locked:
        if j not in all_joints:
            raise RobotError(
                f"unknown locked joint {j!r} in {urdf_name}{did_you_mean(j, all_joints)}")
        if joints is not None and j in joints:
            raise RobotError(f"joint {j!r} is both kept and locked")


def _reduce(model: pin.Model, visual: pin.GeometryModel | None, joints: list[str],
            locked: Mapping[str, float]):
    """Lock every joint not in ``joints`` at its ``locked`` position (default 0)."""
    all_joints = [model.names[j] for j in range(1, model.njoints)]
    q_ref = pin.neutral(model)
    for j, value in locked.items():
        jid = model.getJointId(j)
        if model.joints[jid].nq != 1:
            raise RobotError(f"locked joint {j!r} has {model.joints[jid].nq} coordinates")
        q_ref[model.joints[jid].idx_q] = float(value)
    to_lock = [model.getJointId(j) for j in all_joints if j not in joints]
    if visual is not None:
        model, visual = pin.buildReducedModel(model, visual, to_lock, q_ref)
    else:
        model = pin.buildReducedModel(model, to_lock, q_ref)
    kept = [model.names[j] for j in range(1, model.njoints)]
    if kept != joints:
        raise RobotError(
            f"joints {joints} are not in model order; Pinocchio keeps them as {kept}")
    return model, visual
