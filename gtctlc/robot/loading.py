"""Loading an arm: shipped URDFs, example-robot-data, the checks, and the reduction to the
kept joints.

Before Pinocchio builds a model, the URDF's text and mesh paths are checked
(:mod:`gtctlc.robot.urdf_checks`: nothing outside its folder or package is opened:
a malformed file gets a clear message), and every link's mass and inertia, read as
yourdfpy reads them, is checked (:mod:`gtctlc.robot.physical`: NaN or negative values are
errors, a non-physical inertia a :class:`~gtctlc.errors.PhysicalInertiaWarning` unless
acknowledged). What urdfdom writes to stderr while Pinocchio parses is captured
(:mod:`gtctlc.robot.native_output`): its ``Error:`` lines are an error too. Joints that
are not kept are locked at a given pose with ``pinocchio.buildReducedModel``.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Callable, Mapping, Sequence
from functools import cache, partial
from pathlib import Path

import pinocchio as pin

from gtctlc.errors import RobotError, did_you_mean
from gtctlc.robot.native_output import native_stderr, urdfdom_errors, without_source_paths
from gtctlc.robot.physical import check_link_inertias, link_inertials
from gtctlc.robot.urdf_checks import (
    check_mesh_paths,
    only_package_dirs,
    package_dirs,
    read_urdf_xml,
    visual_mesh_files,
)

__all__ = ["MAX_MESH_MB", "VisualGeometry", "check_simulable", "example_robot_urdfs",
           "load_urdf", "load_visual_model", "mesh_size", "shipped_urdf"]

#: The visual meshes' total size a URDF may have by default [MB] (``robot.max_mesh_mb``):
#: 2.4 × the largest arm of example-robot-data (asr TwoDofs, 27 MB; the UR5's 6.7 MB, the
#: Panda's 10.6 MB). Reading a mesh costs about 25 × its file size in memory.
MAX_MESH_MB = 64.0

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
              known_nonphysical_inertias: Sequence[str] = (),
              allow_external_meshes: bool = False,
              ) -> tuple[pin.Model, pin.GeometryModel | None, Path]:
    """Parse, check and build a URDF, reduced to the kept joints.

    The checks come before Pinocchio opens anything but the file: the XML and its mesh
    paths (:mod:`gtctlc.robot.urdf_checks`), then every link's mass and inertia as
    yourdfpy would read them (:mod:`gtctlc.robot.physical`); what urdfdom still reports on
    stderr while Pinocchio builds the model is an error too.

    Args:
        urdf: Path of the URDF file.
        joints: Joints to keep, in model order; None keeps all.
        locked: Positions of locked joints [rad or m], by name (default 0).
        load_visuals: Also build the visual geometry (for animations).
        known_nonphysical_inertias: Links whose inertia is known to break the triangle
            inequality (no warning for them).
        allow_external_meshes: Allow mesh paths outside the URDF's folder or package.

    Returns:
        (model, visual model or None, the URDF's path).

    Raises:
        RobotError: missing, malformed or partly understood URDF, a mesh path outside
            its folder, a NaN or negative mass or inertia, an unknown joint name.
    """
    path = Path(urdf).expanduser()
    root = read_urdf_xml(path)  # a regular file of bounded size, well-formed
    check_mesh_paths(root, path, allow_external=allow_external_meshes)
    check_link_inertias(link_inertials(root, path), path, known_nonphysical_inertias)
    model, visual = _build_models(path, load_visuals)
    locked = dict(locked or {})
    _check_joint_names(_joint_names(model), joints, locked, path.name)
    _refuse_mimic_joints(root, _joint_names(model) if joints is None else joints, path.name)
    model, visual = _kept(model, visual, joints, locked)
    return model, visual, path


def mesh_size(urdf: Path) -> tuple[int, int, Path | None]:
    """(files, total bytes, the largest file) of a URDF's visual meshes, as Pinocchio
    would find them (:func:`~gtctlc.robot.urdf_checks.visual_mesh_files`); nothing is
    opened but the URDF."""
    files = visual_mesh_files(read_urdf_xml(urdf), urdf)
    sizes = {f: f.stat().st_size for f in files}
    return len(files), sum(sizes.values()), max(sizes, key=sizes.__getitem__, default=None)


def load_visual_model(urdf: Path, joints: Sequence[str] | None = None,
                      locked: Mapping[str, float] | None = None, *,
                      allow_external_meshes: bool = False,
                      max_mesh_mb: float = MAX_MESH_MB) -> pin.GeometryModel:
    """The visual geometry of a URDF, reduced to the same joints as :func:`load_urdf`
    reduces its model: the mesh files are read here (about 1 s for a UR5 or a Panda,
    against a few ms for the kinematics and dynamics), once their paths pass the same
    check and their total size is within ``max_mesh_mb`` [MB].

    Raises:
        RobotError: a mesh path outside the URDF's folder, meshes over the size bound, a
            mesh Pinocchio cannot find or read.
    """
    path = Path(urdf)
    check_mesh_paths(read_urdf_xml(path), path, allow_external=allow_external_meshes)
    count, total, largest = mesh_size(path)
    if total > max_mesh_mb * 1e6:
        assert largest is not None
        raise RobotError(
            f"the visual meshes of {path.name} total {total / 1e6:.1f} MB ({count} files, "
            f"the largest {largest.name}: {largest.stat().st_size / 1e6:.1f} MB), over "
            f"robot.max_mesh_mb = {max_mesh_mb:g} MB (reading a mesh takes about 25 × its "
            "size in memory); raise robot.max_mesh_mb, or run with --no-animations (only "
            "the animations read the meshes)")
    model, visual = _build_models(path, True)
    _, visual = _kept(model, visual, joints, dict(locked or {}))
    assert visual is not None
    return visual


def check_simulable(model: pin.Model, name: str) -> None:
    """Refuse an arm gtctlc cannot simulate: a continuous (or free) joint, whose
    configuration is not one angle (nq ≠ nv), or no joint at all.

    Raises:
        RobotError: naming the joints and what to do.
    """
    if model.nq != model.nv:
        odd = [model.names[j] for j in range(1, model.njoints)
               if model.joints[j].nq != model.joints[j].nv]
        raise RobotError(
            f"robot {name!r} has nq = {model.nq} != nv = {model.nv}: joints "
            f"{', '.join(odd)} are continuous (or free), which gtctlc does not simulate "
            "(it integrates q as one angle per joint); keep the other joints "
            "(robot.joints) so that these are locked at 0, or use another arm"
        )
    if model.nv == 0:
        raise RobotError(f"robot {name!r} has no actuated joint left")


class VisualGeometry:
    """A robot's visual ``GeometryModel``, given, or read from its URDF on first use.

    Only animations draw it, and reading the meshes takes far longer than building the
    dynamics (:func:`load_visual_model`): a robot that is only simulated (a worker
    process, a sweep) never reads them. Pickled, a geometry still to be read travels as
    the recipe, not the meshes.

    Args:
        model: The geometry (or None: the robot has none).
        load: Instead of ``model``, a picklable zero-argument callable that returns it.
    """

    def __init__(self, model: pin.GeometryModel | None = None,
                 load: Callable[[], pin.GeometryModel] | None = None) -> None:
        self._model, self._load = model, load

    @classmethod
    def of_urdf(cls, urdf: Path, joints: Sequence[str] | None = None,
                locked: Mapping[str, float] | None = None, *,
                allow_external_meshes: bool = False,
                max_mesh_mb: float = MAX_MESH_MB) -> VisualGeometry:
        """A URDF's geometry (:func:`load_visual_model`, its arguments), read on first use."""
        return cls(load=partial(load_visual_model, Path(urdf),
                                None if joints is None else tuple(joints), dict(locked or {}),
                                allow_external_meshes=allow_external_meshes,
                                max_mesh_mb=max_mesh_mb))

    @property
    def loaded(self) -> bool:
        """Whether the geometry is in memory (given, or read already)."""
        return self._model is not None or self._load is None

    def get(self) -> pin.GeometryModel | None:
        """The geometry, read now if it was not yet (RobotError if it cannot be)."""
        if self._model is None and self._load is not None:
            self._model = self._load()
        return self._model

    def __getstate__(self):
        return {"model": None, "load": self._load} if self._load else {"model": self._model,
                                                                        "load": None}

    def __setstate__(self, state) -> None:
        self._model, self._load = state["model"], state["load"]


def _build_models(path: Path, load_visuals: bool):
    """Pinocchio's model (and visual model) of a checked URDF; urdfdom's stderr errors
    and Pinocchio's exceptions become one RobotError without C++ source paths."""
    dirs = [str(d) for d in package_dirs(path)]
    failure = None
    with native_stderr() as native, only_package_dirs():  # it opens what was checked
        try:
            if load_visuals:
                model, visual = pin.buildModelsFromUrdf(
                    str(path), package_dirs=dirs, geometry_types=pin.GeometryType.VISUAL)
            else:
                model, visual = pin.buildModelFromUrdf(str(path)), None
        except Exception as exc:  # noqa: BLE001 - reported below, with urdfdom's lines
            failure = without_source_paths(str(exc))
    errors = urdfdom_errors(native.text)
    if errors:
        raise RobotError(f"the URDF parser does not fully understand {str(path)!r}: "
                         + "; ".join(errors))
    if failure is not None:
        raise RobotError(f"Pinocchio cannot build a model from {str(path)!r}: {failure}")
    return model, visual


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


def _refuse_mimic_joints(root, kept: Sequence[str], urdf_name: str) -> None:
    """A kept joint that mimics another (``<mimic joint=...>``) is refused: gtctlc drives
    every kept joint with its own torque, so it would move freely instead of following.

    Raises:
        RobotError: naming the joint, the one it mimics, and the way out (lock it).
    """
    for joint in root.iter("joint"):
        mimic = joint.find("mimic")
        if mimic is not None and joint.get("name") in kept:
            raise RobotError(
                f"joint {joint.get('name')!r} of {urdf_name} mimics {mimic.get('joint')!r}; "
                "gtctlc drives every kept joint with a torque of its own and does not "
                "simulate mimic joints: keep the other joints (robot.joints), which locks "
                "it")


def _joint_names(model: pin.Model) -> list[str]:
    return [model.names[j] for j in range(1, model.njoints)]


def _kept(model: pin.Model, visual: pin.GeometryModel | None, joints: Sequence[str] | None,
          locked: Mapping[str, float]):
    """The models reduced to ``joints`` (as they are when that is every joint)."""
    if joints is None or set(joints) == set(_joint_names(model)):
        return model, visual
    return _reduce(model, visual, list(joints), locked)


def _reduce(model: pin.Model, visual: pin.GeometryModel | None, joints: list[str],
            locked: Mapping[str, float]):
    """Lock every joint not in ``joints`` at its ``locked`` position (default 0)."""
    all_joints = _joint_names(model)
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
    kept = _joint_names(model)
    if kept != joints:
        raise RobotError(
            f"joints {joints} are not in model order; Pinocchio keeps them as {kept}")
    return model, visual
