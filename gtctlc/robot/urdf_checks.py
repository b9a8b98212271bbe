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
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path, PurePosixPath
from xml.parsers import expat

from gtctlc.checks import read_input_file
from gtctlc.errors import RobotError

__all__ = ["PACKAGE_PATH_VARIABLES", "check_mesh_paths", "only_package_dirs", "package_dirs",
           "read_urdf_xml", "resolve_mesh", "ros_package_dirs", "urdf_roots",
           "visual_mesh_files"]

#: The environment variables Pinocchio reads for more package folders (ROS 1, ROS 2).
PACKAGE_PATH_VARIABLES = ("ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH")


def read_urdf_xml(urdf: Path) -> ET.Element:
    """The URDF's XML root, after checking the text (see the module docstring).

    Raises:
        RobotError: a file that is missing, not a regular file (/dev/zero, a folder) or
            over :data:`~gtctlc.checks.MAX_INPUT_BYTES`, malformed XML, a DOCTYPE, or a
            root other than <robot>.
    """
    data = read_input_file(urdf, "URDF file", error=RobotError)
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


def ros_package_dirs(environ: Mapping[str, str] | None = None) -> list[Path]:
    """The package folders Pinocchio adds from the environment, in its order: each entry
    of ``ROS_PACKAGE_PATH`` (and the folder above one that holds a ``package.xml``),
    then ``<prefix>/share`` for each entry of ``AMENT_PREFIX_PATH`` (ROS 2)."""
    env = os.environ if environ is None else environ
    dirs: list[Path] = []
    for entry in env.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            dirs.append(Path(entry))
            if (Path(entry) / "package.xml").exists():
                dirs.append(Path(entry).parent)
    dirs += [Path(e) / "share" for e in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if e]
    return dirs


def package_dirs(urdf: Path) -> list[Path]:
    """Where mesh paths are looked up, first match wins: the URDF's roots, a ``share``
    folder above it (example-robot-data's ``package://example-robot-data/…``), then the
    ROS package folders of the environment (:func:`ros_package_dirs`). Pinocchio gets
    exactly this list, with those variables hidden from it (:func:`only_package_dirs`),
    so every file it opens is one :func:`check_mesh_paths` checked."""
    dirs = urdf_roots(urdf)
    for parent in urdf.resolve().parents:
        if parent.name == "share":
            dirs.append(parent)
            break
    return dirs + ros_package_dirs()


@contextmanager
def only_package_dirs() -> Iterator[None]:
    """Hide ``ROS_PACKAGE_PATH`` and ``AMENT_PREFIX_PATH`` from Pinocchio within the block,
    so that it looks meshes up in the folders it is given (:func:`package_dirs`) only."""
    saved = {k: os.environ.pop(k) for k in PACKAGE_PATH_VARIABLES if k in os.environ}
    try:
        yield
    finally:
        os.environ.update(saved)


def _mesh_references(root: ET.Element, visual_only: bool = False
                     ) -> Iterator[tuple[str, str]]:
    """(owner, filename) of every <mesh> and <texture>: the link's name, or 'material X'
    (with ``visual_only``, the meshes of <visual> elements alone)."""
    for link in root.iter("link"):
        for part in (link.findall("visual") if visual_only else [link]):
            for el in part.iter():
                if el.tag in ("mesh", "texture") and el.get("filename") is not None:
                    yield f"link {link.get('name')!r}", el.get("filename", "")
    if visual_only:
        return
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


def resolve_mesh(name: str, dirs: Sequence[Path]) -> Path | None:
    """The file Pinocchio opens for a mesh path (``retrieveResourcePath``), or None when it
    finds none: ``package://P`` and a relative path, the first ``dir/P`` that exists
    (following symbolic links) in ``dirs``; ``file://P``, P itself (a relative P from the
    working directory); an absolute path, itself."""
    if name.startswith("package://"):
        rest = name.removeprefix("package://").lstrip("/")
        return next((d / rest for d in dirs if os.path.exists(d / rest)), None)
    if name.startswith("file://"):
        return Path(name.removeprefix("file://"))
    if Path(name).is_absolute():
        return Path(name)
    return next((d / name for d in dirs if os.path.exists(d / name)), None)


def check_mesh_paths(root: ET.Element, urdf: Path, *, allow_external: bool = False) -> None:
    """Refuse a mesh or texture path that leads outside the URDF's folder or package.

    Only path names are inspected (``stat`` and ``realpath``): no mesh file is opened.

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
            hit = next((d for d in dirs if os.path.exists(d / rest)), None)
            if hit is not None and not _inside(hit / rest, [hit / rest.parts[0]]):
                raise RobotError(f"{where} leads outside its package (a symbolic link to "
                                 f"{os.path.realpath(hit / rest)!r})")
            continue
        if "://" in name and not name.startswith("file://"):
            raise RobotError(f"{where}: only package://, file:// and plain paths are "
                             "supported (nothing is downloaded)")
        # a relative path that leads nowhere is judged where the URDF's folder puts it
        target = resolve_mesh(name, dirs) or dirs[0] / name
        if not allow_external and not _inside(target, roots):
            inside = " or ".join(repr(str(r)) for r in roots)
            raise RobotError(f"{where} leads to {os.path.realpath(target)!r}, outside the "
                             f"URDF's folder {inside}{hint}")


def visual_mesh_files(root: ET.Element, urdf: Path) -> list[Path]:
    """The files Pinocchio reads for the URDF's visual geometry (each once), checked by
    :func:`check_mesh_paths` first; those it would not find are left out."""
    dirs = package_dirs(urdf)
    found = (resolve_mesh(name, dirs) for _, name in _mesh_references(root, visual_only=True))
    return list(dict.fromkeys(Path(os.path.realpath(p)) for p in found
                              if p is not None and os.path.isfile(p)))
