"""What a URDF file must be before any parser or mesh loader opens more than the file.

:func:`read_urdf_xml` reads the file itself: well-formed XML, a ``<robot>`` root, and no
DOCTYPE (a URDF needs none, and a DTD's external entities would make an XML parser
open other files). :func:`check_mesh_paths` then proves that every mesh and texture the
URDF names lies inside the URDF's folder or package, before Pinocchio opens any:

* ``package://PKG/path``: no ``.``/``..`` parts, and the file Pinocchio would open (the
  first package folder holding ``PKG/path``) lies inside that package;
* a relative path: the file Pinocchio would open (the first package folder holding it)
  lies inside the URDF's folder, or inside its package when the URDF sits in a ROS
  package's ``urdf/`` folder;
* an absolute path or ``file://`` URI: the same (so ``file:///etc/shadow`` is refused);
* any other scheme (``http://`` …) is refused: nothing downloads at run time.

Symbolic links are followed before the containment test. ``allow_external=True``
(``robot.allow_external_meshes`` in a config) lifts the folder rule for absolute and
relative paths; the ``..`` and scheme rules stay.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Sequence
from pathlib import Path, PurePosixPath
from urllib.parse import unquote
from xml.parsers import expat

from gtctlc.errors import RobotError

__all__ = ["check_mesh_paths", "package_dirs", "read_urdf_xml", "urdf_roots"]


def read_urdf_xml(urdf: Path) -> ET.Element:
    """The URDF's XML root, after checking the text (see the module docstring).

    Raises:
        RobotError: unreadable file, malformed XML, a DOCTYPE, or a root other than <robot>.
    """
    try:
        data = urdf.read_bytes()
    except OSError as exc:
        raise RobotError(f"cannot read URDF {str(urdf)!r}: {exc.strerror}") from None
    checker = expat.ParserCreate()

    def refuse_doctype(*_args) -> None:
        raise RobotError(f"URDF {str(urdf)!r} has a DOCTYPE declaration; a URDF needs none, "
                         "and its entities could make a parser open other files")

    checker.StartDoctypeDeclHandler = refuse_doctype
    try:
        checker.Parse(data, True)
    except expat.ExpatError as exc:
        raise RobotError(f"malformed URDF {str(urdf)!r}: {expat.ErrorString(exc.code)}: "
                         f"line {exc.lineno}, column {exc.offset}") from None
    root = ET.fromstring(data)
    if root.tag != "robot":
        raise RobotError(f"malformed URDF {str(urdf)!r}: root element is <{root.tag}>, "
                         "expected <robot>")
    return root


def urdf_roots(urdf: Path) -> list[Path]:
    """The folders a URDF's meshes may come from: its own folder, and the ROS package
    around it when it sits in a ``urdf/`` folder (``<package>/urdf/<robot>.urdf``)."""
    folder = urdf.resolve().parent
    return [folder, folder.parent] if folder.name == "urdf" else [folder]


def package_dirs(urdf: Path) -> list[Path]:
    """Where Pinocchio looks up mesh paths: the URDF's roots, then a ``share`` folder
    above it (example-robot-data's ``package://example-robot-data/…``)."""
    dirs = urdf_roots(urdf)
    for parent in urdf.resolve().parents:
        if parent.name == "share":
            dirs.append(parent)
            break
    return dirs


def _mesh_references(root: ET.Element) -> Iterator[tuple[str, str]]:
    """(owner, filename) of every <mesh> and <texture>: the link's name, or 'material X'."""
    for link in root.iter("link"):
        for el in link.iter():
            if el.tag in ("mesh", "texture") and el.get("filename") is not None:
                yield f"link {link.get('name')!r}", el.get("filename", "")
    for material in root.findall("material"):
        for el in material.iter("texture"):
            if el.get("filename") is not None:
                yield f"material {material.get('name')!r}", el.get("filename", "")


def _inside(path: Path, roots: Sequence[Path]) -> bool:
    real = Path(os.path.realpath(path))
    for root in roots:
        base = Path(os.path.realpath(root))
        if real == base or base in real.parents:
            return True
    return False


def _first_existing(candidates: Sequence[Path]) -> Path | None:
    return next((c for c in candidates if os.path.lexists(c)), None)


def check_mesh_paths(root: ET.Element, urdf: Path, *, allow_external: bool = False) -> None:
    """Refuse a mesh or texture path that leads outside the URDF's folder or package.

    Only path names are inspected (``lstat`` and ``realpath``): no mesh file is opened.

    Raises:
        RobotError: naming the link, the path as written, where it leads, and the rule.
    """
    roots, dirs = urdf_roots(urdf), package_dirs(urdf)
    hint = ("; set robot.allow_external_meshes = true (allow_external_meshes=True) "
            "to load it anyway")
    for owner, name in _mesh_references(root):
        where = f"mesh {name!r} of {owner} in {urdf.name}"
        if name.startswith("package://"):
            rest = PurePosixPath(name.removeprefix("package://").lstrip("/"))
            if not rest.parts or any(p in (".", "..") for p in rest.parts):
                raise RobotError(f"{where}: a package path may not contain '.' or '..' parts")
            found = next((d for d in dirs if os.path.lexists(d / rest)), None)
            if found is not None and not _inside(found / rest, [found / rest.parts[0]]):
                raise RobotError(f"{where} leads outside its package (a symbolic link to "
                                 f"{os.path.realpath(found / rest)!r})")
            continue
        if "://" in name and not name.startswith("file://"):
            raise RobotError(f"{where}: only package://, file:// and plain paths are "
                             "supported (nothing is downloaded)")
        plain = unquote(name.removeprefix("file://")) if name.startswith("file://") else name
        path = Path(plain)
        # a relative path that leads nowhere is judged where the URDF's folder puts it
        target = path if path.is_absolute() else (_first_existing([d / path for d in dirs])
                                                  or dirs[0] / path)
        if not allow_external and not _inside(target, roots):
            inside = " or ".join(repr(str(r)) for r in roots)
            raise RobotError(f"{where} leads to {os.path.realpath(target)!r}, outside the "
                             f"URDF's folder {inside}{hint}")
