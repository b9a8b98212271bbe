"""URDF text and mesh paths: refused before any file but the URDF is opened."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from gtctlc.errors import RobotError
from gtctlc.robot import Robot
from gtctlc.robot.urdf_checks import (
    PACKAGE_PATH_VARIABLES,
    check_mesh_paths,
    package_dirs,
    read_urdf_xml,
    resolve_mesh,
    ros_package_dirs,
    urdf_roots,
)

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


TRIANGLE = ("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\n"
            "vertex 0 0.1 0\nendloop\nendfacet\nendsolid t\n")


def _ros_package(root, name: str = "pkg", target=None):
    """A ROS package folder ``root/name`` with meshes/link.stl (a symbolic link to
    ``target`` if given, else a one-triangle STL)."""
    (root / name / "meshes").mkdir(parents=True)
    mesh = root / name / "meshes" / "link.stl"
    if target is None:
        mesh.write_text(TRIANGLE)
    else:
        mesh.symlink_to(target)
    return root


@pytest.mark.parametrize("variable, folder", [("ROS_PACKAGE_PATH", "ros"),
                                              ("AMENT_PREFIX_PATH", "prefix")])
def test_a_mesh_found_through_the_ros_environment_is_checked_too(tmp_path, monkeypatch,
                                                                 variable, folder):
    """Issue 24 saw: a package found through ROS_PACKAGE_PATH skipped the folder check, and
    Pinocchio opened a symbolic link from it to /etc/passwd."""
    secret = tmp_path / "secret.stl"  # stands for /etc/passwd: nobody else opens it
    secret.write_text(TRIANGLE)
    base = tmp_path / folder
    _ros_package(base / "share" if variable == "AMENT_PREFIX_PATH" else base, target=secret)
    monkeypatch.setenv(variable, str(base))
    urdf = _with_mesh(tmp_path / "arm", "package://pkg/meshes/link.stl")
    watch = OpenWatch(secret)
    try:
        with pytest.raises(RobotError, match=r"leads outside its package \(a symbolic link to "
                                             r"'.*secret.stl'\)"):
            _ = Robot.from_urdf(urdf).visual_model
        assert not watch.opened()
    finally:
        watch.close()
    assert len(ros_package_dirs()) == 1


def test_a_ros_package_mesh_loads_and_pinocchio_sees_only_the_checked_folders(tmp_path,
                                                                              monkeypatch):
    ros = _ros_package(tmp_path / "ros")
    monkeypatch.setenv("ROS_PACKAGE_PATH", f"{tmp_path / 'empty'}{os.pathsep}{ros}")
    urdf = _with_mesh(tmp_path / "arm", "package://pkg/meshes/link.stl")
    assert package_dirs(urdf)[-2:] == [tmp_path / "empty", ros]
    seen = {}
    import pinocchio as pin

    real = pin.buildModelsFromUrdf

    def spy(*args, **kwargs):
        seen.update({k: os.environ.get(k) for k in PACKAGE_PATH_VARIABLES})
        return real(*args, **kwargs)

    monkeypatch.setattr(pin, "buildModelsFromUrdf", spy)
    visual = Robot.from_urdf(urdf).visual_model
    assert visual.ngeoms == 1 and seen == dict.fromkeys(PACKAGE_PATH_VARIABLES)
    assert os.environ["ROS_PACKAGE_PATH"].endswith(str(ros))  # given back after


def test_ros_package_dirs_follow_pinocchios_rules(tmp_path):
    (tmp_path / "a" / "pkg").mkdir(parents=True)
    (tmp_path / "a" / "pkg" / "package.xml").write_text("<package/>")
    env = {"ROS_PACKAGE_PATH": f"{tmp_path / 'a' / 'pkg'}:{tmp_path / 'b'}:",
           "AMENT_PREFIX_PATH": f"{tmp_path / 'install'}"}
    assert ros_package_dirs(env) == [tmp_path / "a" / "pkg", tmp_path / "a", tmp_path / "b",
                                     tmp_path / "install" / "share"]
    assert ros_package_dirs({}) == []


def test_a_file_uri_is_judged_where_pinocchio_opens_it(tmp_path, monkeypatch):
    """file://x.stl is x.stl in the working directory for Pinocchio, not in the URDF's."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "x.stl").write_text(TRIANGLE)
    urdf = _with_mesh(tmp_path / "arm", "file://x.stl")
    (tmp_path / "arm" / "x.stl").write_text(TRIANGLE)
    with pytest.raises(RobotError, match=r"leads to '.*/x.stl', outside the URDF's folder"):
        check_mesh_paths(read_urdf_xml(urdf), urdf)
    assert resolve_mesh("file://x.stl", []) == Path("x.stl")


def test_a_dangling_link_is_passed_over_as_pinocchio_does(tmp_path):
    first, second = tmp_path / "one", tmp_path / "two"
    (first / "m").mkdir(parents=True)
    (second / "m").mkdir(parents=True)
    (first / "m" / "x.stl").symlink_to(tmp_path / "gone.stl")
    (second / "m" / "x.stl").write_text(TRIANGLE)
    assert resolve_mesh("m/x.stl", [first, second]) == second / "m" / "x.stl"
    assert resolve_mesh("package://m/x.stl", [first, second]) == second / "m" / "x.stl"
    assert resolve_mesh("m/none.stl", [first, second]) is None


def test_meshes_over_the_size_bound_are_refused_before_they_are_read(tmp_path):
    """Issue 24 saw: a 50 MB mesh cost 1.3 GB and 17 s of silent setup."""
    from gtctlc.robot.loading import MAX_MESH_MB, mesh_size

    urdf = _with_mesh(tmp_path / "arm", "meshes/big.stl")
    (tmp_path / "arm" / "meshes").mkdir()
    big = tmp_path / "arm" / "meshes" / "big.stl"
    with open(big, "wb") as f:
        f.truncate(int((MAX_MESH_MB + 1) * 1e6))  # sparse: no disk used
    assert mesh_size(urdf) == (1, big.stat().st_size, big.resolve())
    watch = OpenWatch(big)
    try:
        with pytest.raises(RobotError, match=r"the visual meshes of arm.urdf total 65.0 MB "
                                             r"\(1 files, the largest big.stl: 65.0 MB\), over "
                                             r"robot.max_mesh_mb = 64 MB .*--no-animations"):
            _ = Robot.from_urdf(urdf).visual_model
        assert not watch.opened()
    finally:
        watch.close()
    big.write_text(TRIANGLE)
    assert Robot.from_urdf(urdf, max_mesh_mb=1e-3).visual_model.ngeoms == 1
    with pytest.raises(RobotError, match=r"total 0.0 MB .* over robot.max_mesh_mb = 1e-05 MB"):
        _ = Robot.from_urdf(urdf, max_mesh_mb=1e-5).visual_model


def test_the_config_key_reaches_the_loader(tmp_path):
    from gtctlc.config import parse_config
    from gtctlc.study.experiment import build_robot

    urdf = _with_mesh(tmp_path / "arm", "m.stl")
    (tmp_path / "arm" / "m.stl").write_text(TRIANGLE)
    for limit, ok in ((None, True), (1e-3, True), (1e-5, False)):
        cfg = parse_config({"robot": {"urdf": str(urdf), **({"max_mesh_mb": limit} if limit
                                                             else {})}})
        robot = build_robot(cfg)
        if ok:
            assert robot.visual_model.ngeoms == 1
        else:
            with pytest.raises(RobotError, match=r"over robot.max_mesh_mb = 1e-05 MB"):
                _ = robot.visual_model
