"""Link masses and inertias, and M(q) positive definite: no arm that is not a body."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from gtctlc.errors import PhysicalInertiaWarning, RobotError
from gtctlc.robot import Robot
from gtctlc.robot.loading import example_robot_urdfs, shipped_urdf
from gtctlc.robot.physical import MASS_MATRIX_RTOL, check_mass_matrix, link_inertials
from gtctlc.robot.urdf_checks import read_urdf_xml

from conftest import DATA

PLANAR = (DATA / "planar2.urdf").read_text()
LINK2_INERTIA = 'ixx="0.065" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.062"'


def _planar(tmp_path, old: str, new: str):
    assert old in PLANAR
    path = tmp_path / "arm.urdf"
    path.write_text(PLANAR.replace(old, new))
    return path


@pytest.mark.parametrize("old, new, match", [
    ('<mass value="1.7"/>', '<mass value="nan"/>', r"link 'link2' of arm.urdf: mass = nan kg"),
    ('<mass value="1.7"/>', '<mass value="inf"/>', r"mass = inf kg; expected a finite number"),
    ('<mass value="1.7"/>', '<mass value="-1.7"/>', r"mass = -1.7 kg is negative"),
    ('ixx="0.065"', 'ixx="nan"', r"inertia \(ixx, ixy, ixz, iyy, iyz, izz\) = \[nan, 0.0"),
    ('ixx="0.065"', 'ixx="-0.065"', r"negative principal moment \(-0.065, 0.006, 0.062"),
    # positive diagonal, but not positive semi-definite: eigenvalues 0.065 ± 0.1, 0.062
    ('ixy="0" ixz="0" iyy="0.006"', 'ixy="0.1" ixz="0" iyy="0.065"',
     r"negative principal moment \(-0.035,"),
])
def test_a_link_that_is_no_body_is_refused(tmp_path, old, new, match):
    with pytest.raises(RobotError, match=match):
        Robot.from_urdf(_planar(tmp_path, old, new))


def _yourdfpy_links(path):
    import yourdfpy

    return yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False,
                              build_collision_scene_graph=False,
                              load_collision_meshes=False).robot.links


_EDGE_CASES = """<robot name="edge">
  <link name="bare"/>
  <link name="empty_inertial"><inertial/></link>
  <link name="no_value"><inertial><mass/><inertia ixy="0.5"/></inertial></link>
  <link name="full"><inertial><origin xyz="0 0 0.1"/><mass value=" 2.5e0 "/>
    <inertia ixx="0.1" ixy="-0.01" ixz="0.02" iyy="0.2" iyz="0.03" izz="0.3"/></inertial></link>
  <link name="underscored"><inertial><mass value="17_4"/></inertial></link>
</robot>"""


def _urdfs(tmp_path):
    edge = tmp_path / "edge.urdf"
    edge.write_text(_EDGE_CASES)
    erd = example_robot_urdfs()
    return [edge, shipped_urdf("puma560_3dof.urdf"), DATA / "planar2.urdf",
            *sorted(set(erd.values()))]


def test_link_inertials_read_every_link_as_yourdfpy_does(tmp_path):
    # yourdfpy (a second parser) on the shipped, the tests' and every example-robot-data
    # URDF, and on a file of the edge cases (no <inertial>, an empty one, missing values)
    urdfs = _urdfs(tmp_path)
    assert len(urdfs) > 20  # example-robot-data's URDFs are there
    for path in urdfs:
        ours, theirs = link_inertials(read_urdf_xml(path), path), _yourdfpy_links(path)
        assert [link.name for link in ours] == [link.name for link in theirs], path
        for a, b in zip(ours, theirs, strict=True):
            assert a.has_inertial == (b.inertial is not None), (path, a.name)
            if b.inertial is None:
                continue
            assert a.mass == b.inertial.mass, (path, a.name)
            if b.inertial.inertia is None:
                assert a.inertia is None, (path, a.name)
            else:
                np.testing.assert_array_equal(a.inertia, b.inertial.inertia)
    edge = {link.name: link for link in link_inertials(read_urdf_xml(urdfs[0]), urdfs[0])}
    assert edge["no_value"].mass == 0.0 and edge["underscored"].mass == 174.0
    np.testing.assert_array_equal(edge["no_value"].inertia,
                                  [[1.0, 0.5, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 1.0]])


@pytest.mark.parametrize("text, match", [
    ("<robot name='x'><link/></robot>", r"malformed URDF '.*bad.urdf': a <link> has no name"),
    ("<robot name='x'><link name='a'><inertial><mass value='heavy'/></inertial></link>"
     "</robot>", r"malformed URDF '.*bad.urdf': link 'a': could not convert string to "
                 r"float: 'heavy'"),
    ("<robot name='x'><link name='a'><inertial><inertia ixx='1,0'/></inertial></link>"
     "</robot>", r"malformed URDF '.*bad.urdf': link 'a': could not convert string to "
                 r"float: '1,0'"),
])
def test_link_inertials_name_what_is_not_a_number(tmp_path, text, match):
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(RobotError, match=match):
        link_inertials(read_urdf_xml(path), path)


def test_loading_an_arm_imports_no_mesh_library():
    import subprocess
    import sys

    code = ("import sys, warnings; warnings.simplefilter('ignore'); "
            "from gtctlc.robot import Robot; Robot.puma560(); "
            "print(sorted(m for m in ('yourdfpy', 'trimesh', 'networkx') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_a_nonphysical_link_warns_once_per_link_unless_acknowledged(tmp_path):
    # 0.065 + 0.006 < 0.1: breaks the triangle inequality (still positive definite)
    path = _planar(tmp_path, LINK2_INERTIA,
                   'ixx="0.065" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.1"')
    with pytest.warns(PhysicalInertiaWarning) as caught:
        Robot.from_urdf(path)
    assert [str(w.message) for w in caught] == [
        "link 'link2' of arm.urdf: principal inertia moments (0.006, 0.065, 0.1) kg·m² break "
        "the triangle inequality (0.006 + 0.065 < 0.1): not a physical rigid body; kept as "
        "given (list it in robot.known_nonphysical_inertias to acknowledge it)"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Robot.from_urdf(path, known_nonphysical_inertias=["link2"])
    with pytest.raises(RobotError, match=r"names link 'link1', whose inertia in arm.urdf is "
                                         r"physical; remove it"):
        Robot.from_urdf(path, known_nonphysical_inertias=["link1", "link2"])
    with pytest.raises(RobotError, match=r"names 'link7', which is not a link of arm.urdf"):
        Robot.from_urdf(path, known_nonphysical_inertias=["link7"])


def test_mass_matrix_checks_against_closed_forms(planar2):
    names = ["a", "b"]
    check_mass_matrix(np.diag([1.0, 2.0]), names, "r", "q0")
    # rank 1 with a positive diagonal: eigenvalues 0 and 2
    with pytest.raises(RobotError, match=r"r: M\(q\) at q0 is singular or not positive "
                                         r"definite \(eigenvalues (-?0|[-\d.e]+), 2 kg·m²\)"):
        check_mass_matrix(np.ones((2, 2)), names, "r", "q0")
    # indefinite: eigenvalues -1 and 3
    with pytest.raises(RobotError, match=r"eigenvalues -1, 3 kg·m²"):
        check_mass_matrix(np.array([[1.0, 2.0], [2.0, 1.0]]), names, "r", "q0")
    with pytest.raises(RobotError, match=r"joint\(s\) b move no mass, inertia or armature"):
        check_mass_matrix(np.diag([1.0, 0.0]), names, "r", "q0")
    with pytest.raises(RobotError, match=r"joint\(s\) b move no mass"):  # below the bound
        check_mass_matrix(np.diag([1.0, 0.5 * MASS_MATRIX_RTOL]), names, "r", "q0")
    with pytest.raises(RobotError, match=r"not finite"):
        check_mass_matrix(np.diag([1.0, np.nan]), names, "r", "q0")
    # The planar arm's M from CRBA is positive definite everywhere
    for q in ([0.0, 0.0], [1.0, -2.0], [3.0, 3.0]):
        check_mass_matrix(planar2.mass_matrix(np.array(q)), planar2.joint_names, "planar2", "q")
