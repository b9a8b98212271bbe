"""Is the arm a physical body? Link masses and inertias, and M(q) positive definite.

* :func:`link_inertials` reads every link's ``<inertial>`` from the URDF's XML as
  yourdfpy reads it (a missing ``<mass>`` or ``<inertia>`` is none, a missing
  ``value`` 0 kg, a missing moment 1 and product 0 kg·m²; a test compares the two on
  every shipped and example-robot-data URDF), without importing yourdfpy's mesh
  libraries (trimesh, networkx, SciPy: about 0.6 s). :func:`check_link_inertias`: a
  mass or inertia that is not a finite number, a negative mass, or an inertia with a
  negative principal moment is an error (urdfdom would read a NaN mass as 0 kg and go
  on). Principal moments that break the triangle inequality (a + b ≥ c) describe no
  rigid body: a :class:`~gtctlc.errors.PhysicalInertiaWarning`, unless the caller
  acknowledges that link by name (``robot.known_nonphysical_inertias`` in a config), as
  the shipped PUMA config does for its consensus parameters.
* :func:`check_mass_matrix` refuses an arm whose joint-space inertia M(q) is singular or
  not positive definite at a pose (a joint that moves no mass, inertia or armature),
  which would otherwise show up as every run diverging at the first step.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.errors import PhysicalInertiaWarning, RobotError, did_you_mean

if TYPE_CHECKING:
    import xml.etree.ElementTree as ET

__all__ = ["MASS_MATRIX_RTOL", "LinkInertial", "check_link_inertias", "check_mass_matrix",
           "link_inertials"]

#: M(q) counts as singular when its smallest eigenvalue is below this fraction of its
#: largest (a condition number above 1e10), or not above 0.
MASS_MATRIX_RTOL = 1e-10


@dataclass(frozen=True)
class LinkInertial:
    """A link's mass [kg] and inertia matrix (3, 3) [kg·m²] as its URDF gives them (None:
    no ``<inertial>``, ``<mass>`` or ``<inertia>`` element)."""

    name: str
    has_inertial: bool
    mass: float | None
    inertia: np.ndarray | None


#: The inertia matrix's attributes, row by row, and the value of one that is missing.
_INERTIA = (("ixx", "ixy", "ixz"), ("ixy", "iyy", "iyz"), ("ixz", "iyz", "izz"))
_INERTIA_DEFAULT = {"ixx": 1.0, "iyy": 1.0, "izz": 1.0}


def link_inertials(root: ET.Element, urdf: Path) -> list[LinkInertial]:
    """Every ``<link>`` of a URDF's ``<robot>`` element (checked XML,
    :func:`~gtctlc.robot.urdf_checks.read_urdf_xml`) with its inertial values.

    Raises:
        RobotError: a link without a name, a value that is not a number.
    """
    links = []
    for element in root.findall("link"):
        name = element.get("name")
        if name is None:
            raise RobotError(f"malformed URDF {str(urdf)!r}: a <link> has no name")
        inertial = element.find("inertial")
        mass = inertia = None
        if inertial is not None:
            try:
                m, i = inertial.find("mass"), inertial.find("inertia")
                mass = None if m is None else float(m.get("value", 0.0))
                inertia = None if i is None else np.array(
                    [[i.get(k, _INERTIA_DEFAULT.get(k, 0.0)) for k in row] for row in _INERTIA],
                    dtype=np.float64)
            except ValueError as exc:
                raise RobotError(f"malformed URDF {str(urdf)!r}: link {name!r}: "
                                 f"{exc}") from None
        links.append(LinkInertial(name, inertial is not None, mass, inertia))
    return links


def _link_problem(mass, inertia) -> str | None:
    """Why a link's inertial is not a body at all, or None."""
    if mass is not None and not (isinstance(mass, int | float) and math.isfinite(mass)):
        return f"mass = {mass!r} kg; expected a finite number ≥ 0"
    if mass is not None and mass < 0:
        return f"mass = {mass!r} kg is negative; expected ≥ 0"
    if inertia is None:
        return None
    matrix = np.asarray(inertia, dtype=float)
    if not np.all(np.isfinite(matrix)):
        values = [float(matrix[i, j]) for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))]
        return f"inertia (ixx, ixy, ixz, iyy, iyz, izz) = {values} has a non-finite entry"
    moments = np.linalg.eigvalsh(matrix)
    if moments[0] < -1e-12 * max(abs(moments[-1]), 1e-12):
        return (f"inertia has a negative principal moment ({', '.join(f'{m:.6g}' for m in moments)}"
                " kg·m²); expected a positive semi-definite matrix")
    return None


def check_link_inertias(parsed: Sequence[LinkInertial], urdf: Path,
                        acknowledged: Sequence[str] = ()) -> None:
    """Refuse links that are no body; warn about non-physical ones not acknowledged.

    Args:
        parsed: The URDF's links (:func:`link_inertials`).
        urdf: Its path (for messages).
        acknowledged: Names of links whose inertia is known to break the triangle
            inequality and is kept on purpose (no warning for them).

    Raises:
        RobotError: a NaN/negative mass or inertia; an acknowledged link that does not
            exist or whose inertia is physical after all.
    """
    links = {link.name: link for link in parsed}
    for name in acknowledged:
        if name not in links:
            raise RobotError(f"robot.known_nonphysical_inertias names {name!r}, which is not "
                             f"a link of {urdf.name}{did_you_mean(name, links)}")
    for link in links.values():
        if not link.has_inertial:
            continue
        problem = _link_problem(link.mass, link.inertia)
        if problem is not None:
            raise RobotError(f"link {link.name!r} of {urdf.name}: {problem}")
        broken = _triangle_violation(link.inertia)
        if broken is None and link.name in acknowledged:
            raise RobotError(f"robot.known_nonphysical_inertias names link {link.name!r}, "
                             f"whose inertia in {urdf.name} is physical; remove it from the list")
        if broken is not None and link.name not in acknowledged:
            warnings.warn(f"link {link.name!r} of {urdf.name}: {broken}: not a physical rigid "
                          "body; kept as given (list it in robot.known_nonphysical_inertias "
                          "to acknowledge it)", PhysicalInertiaWarning,
                          stacklevel=4)  # the caller of Robot.from_urdf


def _triangle_violation(inertia) -> str | None:
    """How the principal moments break a + b ≥ c, or None when they do not."""
    if inertia is None:
        return None
    a, b, c = np.sort(np.linalg.eigvalsh(np.asarray(inertia, dtype=float)))
    if a + b >= c - 1e-9 * max(c, 1e-12):
        return None
    return (f"principal inertia moments ({a:.6g}, {b:.6g}, {c:.6g}) kg·m² break the "
            f"triangle inequality ({a:.6g} + {b:.6g} < {c:.6g})")


def check_mass_matrix(M: np.ndarray, joint_names: Sequence[str], robot: str,
                      pose: str) -> None:
    """Refuse a joint-space inertia M (n, n) [kg·m²] that is singular or not positive
    definite.

    Args:
        M: M(q) at the pose.
        joint_names: The joints, in order (for the message).
        robot: The robot's name.
        pose: Which pose, for the message (e.g. ``"the home pose [-0.5, -0.5, -1]"``).

    Raises:
        RobotError: naming the joints that move no inertia (a zero diagonal), or the
            eigenvalues.
    """
    diag = np.diag(M)
    scale = float(np.max(np.abs(diag))) if diag.size else 0.0
    still = [j for j, d in zip(joint_names, diag, strict=True)
             if not d > MASS_MATRIX_RTOL * scale or scale == 0.0]
    remedy = ("give the links mass and inertia in the URDF, or the joints an armature "
              "(robot.armature)")
    if not np.all(np.isfinite(M)):
        raise RobotError(f"{robot}: M(q) at {pose} is not finite")
    if still:
        raise RobotError(f"{robot}: M(q) at {pose} is singular: joint(s) "
                         f"{', '.join(still)} move no mass, inertia or armature "
                         f"(M diagonal {np.round(diag, 9).tolist()} kg·m²); {remedy}")
    eig = np.linalg.eigvalsh(M)
    if not eig[0] > MASS_MATRIX_RTOL * eig[-1]:
        raise RobotError(f"{robot}: M(q) at {pose} is singular or not positive definite "
                         f"(eigenvalues {', '.join(f'{e:.3g}' for e in eig)} kg·m²); {remedy}")
