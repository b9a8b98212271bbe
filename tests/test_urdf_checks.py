"""URDF text and mesh paths: refused before any file but the URDF is opened."""

from __future__ import annotations

import os

import pytest

from gtctlc.errors import RobotError
from gtctlc.robot import Robot
from gtctlc.robot.urdf_checks import check_mesh_paths, package_dirs, read_urdf_xml, urdf_roots

from conftest import DATA

PLANAR = (DATA / "planar2.urdf").read_text()


def _with_mesh(folder, filename: str, name: str = "arm.urdf"):
    """planar2.urdf, its tip link drawn with a mesh at ``filename``, written in folder."""
    folder.mkdir(parents=True, exist_ok=True)
    text = PLANAR.replace('<link name="tip"/>', '<link name="tip"><visual><geometry><mesh '
                          f'filename="{filename}"/></geometry></visual></link>')
    path = folder / name
    path.write_text(text)
    return path


class OpenWatch:
    """Tells whether any process opened a file (Linux inotify, IN_OPEN), without touching
    it: the loader of a mesh opens it in C++, out of Python's sight."""

    IN_OPEN, IN_NONBLOCK = 0x20, 0o4000

    def __init__(self, path) -> None:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        if not hasattr(libc, "inotify_init1"):
            pytest.skip("inotify is Linux-only")
        self.fd = libc.inotify_init1(self.IN_NONBLOCK)
        if self.fd < 0 or libc.inotify_add_watch(self.fd, str(path).encode(),
                                                 self.IN_OPEN) < 0:
            pytest.skip("inotify is not available here")

    def opened(self) -> bool:
        """Whether an open was seen since the watch started (or the last call)."""
        try:
            return bool(os.read(self.fd, 4096))
        except BlockingIOError:
            return False

    def close(self) -> None:
        os.close(self.fd)


def test_a_mesh_outside_the_folder_is_refused_before_it_is_opened(tmp_path):
    secret = tmp_path / "secret.stl"
    secret.write_text("solid s\nendsolid s\n")
    urdf = _with_mesh(tmp_path / "arm", f"file://{secret}")
    watch = OpenWatch(secret)
    try:
        with pytest.raises(RobotError, match=r"leads to '.*secret.stl', outside the URDF's "
                                             r"folder") as info:
            Robot.from_urdf(urdf)
        assert ".cpp" not in str(info.value)
        assert not watch.opened()
        # The control: let the mesh through, and the loader does open it.
        try:
            _ = Robot.from_urdf(urdf, allow_external_meshes=True).visual_model  # read now
        except RobotError as exc:  # an empty STL may not load; it was opened all the same
            assert ".cpp" not in str(exc) and "From file" not in str(exc)
        assert watch.opened(), "the watch never saw the loader open the file: it proves nothing"
    finally:
        watch.close()


@pytest.mark.parametrize("layout, filename, allowed", [
    # (where the URDF is, the mesh as written, whether it may load)
    ("arm/arm.urdf", "meshes/m.stl", True),
    ("arm/arm.urdf", "meshes/../meshes/m.stl", True),
    ("arm/arm.urdf", "../meshes/m.stl", False),           # above the URDF's folder
    ("pkg/urdf/arm.urdf", "../meshes/m.stl", True),       # inside its ROS package
    ("pkg/urdf/arm.urdf", "../../meshes/m.stl", False),   # above the package
    ("arm/arm.urdf", "MESHES_ABSOLUTE", True),             # absolute, but inside
    ("arm/arm.urdf", "/etc/passwd", False),
    ("arm/arm.urdf", "file:///etc/passwd", False),
    ("arm/arm.urdf", "package://meshes/m.stl", True),
    ("arm/arm.urdf", "package://meshes/../m.stl", False),
    ("arm/arm.urdf", "https://example.org/m.stl", False),
])
def test_mesh_path_rules(tmp_path, layout, filename, allowed):
    urdf_folder = (tmp_path / layout).parent
    for folder in (urdf_folder / "meshes", urdf_folder.parent / "meshes",
                   urdf_folder.parent.parent / "meshes"):
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "m.stl").write_text("solid m\nendsolid m\n")
    if filename == "MESHES_ABSOLUTE":
        filename = str(urdf_folder / "meshes" / "m.stl")
    urdf = _with_mesh(urdf_folder, filename, (tmp_path / layout).name)
    root = read_urdf_xml(urdf)
    if allowed:
        check_mesh_paths(root, urdf)
    else:
        with pytest.raises(RobotError, match=r"mesh '.*' of link 'tip' in arm.urdf"):
            check_mesh_paths(root, urdf)


def test_a_symbolic_link_out_of_the_folder_is_followed_and_refused(tmp_path):
    (tmp_path / "outside.stl").write_text("solid m\nendsolid m\n")
    urdf = _with_mesh(tmp_path / "arm", "meshes/m.stl")
    (tmp_path / "arm" / "meshes").mkdir()
    (tmp_path / "arm" / "meshes" / "m.stl").symlink_to(tmp_path / "outside.stl")
    with pytest.raises(RobotError, match=r"leads to '.*outside.stl'"):
        check_mesh_paths(read_urdf_xml(urdf), urdf)
    check_mesh_paths(read_urdf_xml(urdf), urdf, allow_external=True)


def test_roots_and_package_dirs(tmp_path):
    plain = tmp_path / "a" / "x.urdf"
    ros = tmp_path / "pkg" / "urdf" / "x.urdf"
    shared = tmp_path / "share" / "robots" / "r" / "urdf" / "x.urdf"
    assert urdf_roots(plain) == [tmp_path / "a"]
    assert urdf_roots(ros) == [tmp_path / "pkg" / "urdf", tmp_path / "pkg"]
    assert package_dirs(shared)[-1] == tmp_path / "share"


def test_the_shipped_and_example_robot_data_arms_pass():
    from gtctlc.robot import example_robot_urdfs, shipped_urdf

    for urdf in (shipped_urdf("puma560_3dof.urdf"), example_robot_urdfs()["ur5"],
                 example_robot_urdfs()["panda"]):
        check_mesh_paths(read_urdf_xml(urdf), urdf)


@pytest.mark.parametrize("text, match", [
    ("<robot name='x'><link name='a'></robot>", r"malformed URDF .*mismatched tag: line 1"),
    ("<model name='x'/>", r"root element is <model>, expected <robot>"),
    ('<!DOCTYPE robot [<!ENTITY e SYSTEM "file:///etc/passwd">]><robot name="x">&e;</robot>',
     r"has a DOCTYPE declaration"),
])
def test_bad_xml(tmp_path, text, match):
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(RobotError, match=match):
        read_urdf_xml(path)
