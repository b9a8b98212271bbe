"""Which example-robot-data robots are arms: decided from each model, not from a list.

Every URDF example-robot-data installs is built with Pinocchio (fixed base, as gtctlc
builds every robot) and its tree of moving joints is read:

* ``arm``: the moving joints form one serial chain from the base, optionally ending in a
  gripper (several joints branching off the last chain joint, none with joints of their
  own, like the Panda's two fingers, or the chain's last joints when their names say so,
  as so101's and z1's jaw); no floating joint. The arm joints are what
  ``gtctlc robots`` counts; a config keeps every joint by default (the gripper included:
  ``robot.joints`` keeps some).
* ``arm (continuous joints)``: such a chain with a continuous joint (nq ≠ nv), which
  gtctlc refuses.
* ``branched``: a tree: legged robots, humanoids, hands, dual-arm and mobile robots,
  multi-rotor drones (their rotors branch off the body).
* ``floating``: the URDF declares a floating or planar joint.
* ``no joints`` and ``unreadable`` (Pinocchio cannot build it).

:func:`robot_catalog` lists them all (``gtctlc robots --all``); :func:`arms` the arms
(``gtctlc robots``).
"""

from __future__ import annotations

import importlib.metadata
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from gtctlc.robot.loading import example_robot_urdfs

__all__ = ["ARM", "RobotEntry", "arms", "robot_catalog"]

ARM = "arm"
CONTINUOUS = "arm (continuous joints)"
BRANCHED = "branched"
FLOATING = "floating"
NO_JOINTS = "no joints"
UNREADABLE = "unreadable"


@dataclass(frozen=True)
class RobotEntry:
    """One URDF of example-robot-data.

    Attributes:
        name: The name to give as ``robot.example_robot_data`` (None when another URDF
            with the same file name shadows it).
        aliases: Other names of the same URDF.
        urdf: The URDF's path under example-robot-data's ``robots`` folder.
        kind: ``arm``, ``arm (continuous joints)``, ``branched``, ``floating``,
            ``no joints`` or ``unreadable``.
        joints: The serial chain's joints, base to tip (arms), else every moving joint.
        gripper: The joints branching off the chain's last joint (arms).
        continuous: Joints whose configuration is not one angle (nq ≠ nv).
        mimic: Joints that mimic another (``<mimic>``), which gtctlc refuses to keep:
            a config leaves them out of ``robot.joints`` (they are then locked).
        detail: Why it is not an arm, or what Pinocchio said.
    """

    name: str | None
    aliases: tuple[str, ...]
    urdf: str
    kind: str
    joints: tuple[str, ...] = ()
    gripper: tuple[str, ...] = ()
    continuous: tuple[str, ...] = ()
    mimic: tuple[str, ...] = ()
    detail: str = ""

    @property
    def is_arm(self) -> bool:
        """A serial chain gtctlc can simulate (fixed base, nq = nv)."""
        return self.kind == ARM

    def as_dict(self) -> dict:
        """Plain data for ``gtctlc robots --json``."""
        return {"name": self.name, "aliases": list(self.aliases), "urdf": self.urdf,
                "kind": self.kind, "joints": len(self.joints), "joint_names": list(self.joints),
                "gripper_joints": list(self.gripper), "continuous_joints": list(self.continuous),
                "mimic_joints": list(self.mimic), "detail": self.detail}


def _robots_root() -> Path | None:
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    for f in dist.files or ():
        if f.suffix == ".urdf" and "example-robot-data/robots" in str(f):
            path = Path(str(dist.locate_file(f))).resolve()
            return next(p for p in path.parents if p.name == "robots")
    return None


@cache
def robot_catalog() -> tuple[RobotEntry, ...]:
    """Every URDF example-robot-data installed, classified (sorted by name)."""
    root = _robots_root()
    if root is None:
        return ()
    names: dict[Path, list[str]] = {}
    for name, path in example_robot_urdfs().items():
        names.setdefault(path, []).append(name)
    entries = []
    for path in sorted(root.rglob("*.urdf")):
        known = sorted(names.get(path.resolve(), []), key=lambda n: (len(n), n))
        entries.append(_classify(path, known[0] if known else None, tuple(known[1:]),
                                 str(path.relative_to(root))))
    return tuple(sorted(entries, key=lambda e: (e.name is None, e.name or e.urdf)))


def arms() -> tuple[RobotEntry, ...]:
    """The arms of :func:`robot_catalog`."""
    return tuple(e for e in robot_catalog() if e.is_arm and e.name is not None)


def _classify(path: Path, name: str | None, aliases: tuple[str, ...], rel: str) -> RobotEntry:
    import functools

    import pinocchio as pin

    entry = functools.partial(RobotEntry, name=name, aliases=aliases, urdf=rel)
    try:
        root = ET.parse(path).getroot()
        if root.tag != "robot" or not root.get("name"):  # urdfdom's first requirement
            return entry(kind=UNREADABLE, detail="no <robot name=...>")
        floating = [j.get("name", "?") for j in root.iter("joint")
                    if j.get("type") in ("floating", "planar")]
        mimic = tuple(j.get("name", "?") for j in root.iter("joint")
                      if j.find("mimic") is not None)
        model = pin.buildModelFromUrdf(str(path))
    except Exception as exc:  # ElementTree's ParseError, Pinocchio's ValueError alike
        return entry(kind=UNREADABLE, detail=" ".join(str(exc).split())[:120])
    moving = [j for j in range(1, model.njoints) if model.joints[j].nv > 0]
    joint_names = tuple(model.names[j] for j in moving)
    continuous = tuple(model.names[j] for j in moving
                       if model.joints[j].nq != model.joints[j].nv)
    if floating:
        return entry(kind=FLOATING, joints=joint_names,
                          detail=f"floating joint {floating[0]}")
    if not moving:
        return entry(kind=NO_JOINTS)
    chain, gripper, fork = _serial_chain(model)
    if fork is not None:
        return entry(kind=BRANCHED, joints=joint_names, continuous=continuous,
                          detail=f"branches at {fork}")
    if not gripper:  # a jaw at the end of the chain (so101, z1) is the arm's gripper too
        chain, gripper = _jaw_at_the_tip(chain)
    return entry(kind=CONTINUOUS if continuous else ARM, joints=chain,
                      gripper=gripper, continuous=continuous,
                      mimic=tuple(j for j in mimic if j in joint_names))


#: Words that name a gripper's joint (case ignored).
GRIPPER_WORDS = ("gripper", "jaw", "finger", "claw")


def _jaw_at_the_tip(chain: tuple[str, ...]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(arm joints, gripper joints): the chain's last joints, when their names say gripper,
    jaw, finger or claw and no joint before them does (a finger robot's joints all say
    finger: they are its arm)."""
    for word in GRIPPER_WORDS:
        cut = len(chain)
        while cut > 0 and word in chain[cut - 1].lower():
            cut -= 1
        if 0 < cut < len(chain) and not any(word in j.lower() for j in chain[:cut]):
            return chain[:cut], chain[cut:]
    return chain, ()


def _serial_chain(model) -> tuple[tuple[str, ...], tuple[str, ...], str | None]:
    """(chain joints, gripper joints, None), or ((), (), where it branches) for a tree."""
    children: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[int(model.parents[j])].append(j)
    chain, current = [], 0
    while len(children[current]) == 1:
        current = children[current][0]
        chain.append(model.names[current])
    tips = children[current]
    if tips and (current == 0 or any(children[t] for t in tips)):
        return (), (), model.names[current]
    return tuple(chain), tuple(model.names[t] for t in tips), None
