"""``gtctlc robots``: which example-robot-data robots are arms, read from the real models."""

from __future__ import annotations

import json

import pytest

from gtctlc.cli import main
from gtctlc.robot import Robot
from gtctlc.robot.catalog import arms, robot_catalog

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")


@pytest.fixture(scope="module")
def by_name():
    return {e.name: e for e in robot_catalog() if e.name is not None}


def test_the_arms_are_found_from_their_models(by_name):
    # issue 24 saw so101's jaw counted as an arm joint and z1 listed with 7: a jaw at the
    # chain's tip is the gripper, as the Panda's fingers are (a finger robot's joints,
    # all named finger, are its arm)
    expected = {"ur5": (6, 0), "ur10": (6, 0), "ur3": (6, 0), "panda": (7, 2),
                "double_pendulum": (2, 0), "xarm7": (7, 0), "z1": (6, 1), "so101": (5, 1),
                "so100": (5, 1), "talos_left_arm": (6, 1), "finger_edu": (3, 0)}
    for name, (joints, gripper) in expected.items():
        entry = by_name[name]
        assert entry.is_arm, (name, entry.kind, entry.detail)
        assert (len(entry.joints), len(entry.gripper)) == (joints, gripper), name
    assert by_name["panda"].gripper == ("panda_finger_joint1", "panda_finger_joint2")
    assert by_name["panda"].joints[-1] == "panda_joint7"
    assert by_name["so101"].gripper == ("gripper",) and by_name["z1"].gripper == ("jointGripper",)
    assert by_name["z1"].joints[-1] == "joint6"


@pytest.mark.parametrize("name, kind", [
    ("solo12", "branched"), ("anymal", "branched"), ("go1", "branched"),  # legged
    ("talos_full_v2", "branched"), ("romeo", "branched"),                # humanoids
    ("baxter", "branched"), ("allegro_right_hand", "branched"),          # two arms, a hand
    ("iris", "branched"), ("quadrotor_base", "no joints"),               # drones
    ("kinova", "arm (continuous joints)"),
])
def test_what_is_not_an_arm(by_name, name, kind):
    entry = by_name[name]
    assert entry.kind == kind and not entry.is_arm
    assert name not in {e.name for e in arms()}


def test_every_listed_arm_loads_with_all_its_joints_but_mimic_ones():
    """Issue 24 saw a mimic joint simulated as an independent driven joint: kept, it is
    refused, and the catalog names it (the Panda's second finger, Talos' gripper)."""
    from gtctlc.errors import RobotError

    mimicking = {e.name: e.mimic for e in arms() if e.mimic}
    assert mimicking["panda"] == ("panda_finger_joint2",)
    for entry in arms():
        every = [*entry.joints, *entry.gripper]
        kept = [j for j in every if j not in entry.mimic]
        robot = Robot.from_example_robot_data(entry.name, load_visuals=False,
                                              joints=None if kept == every else kept)
        assert robot.joint_names == kept, entry.name
        if entry.mimic:
            with pytest.raises(RobotError, match=rf"joint '{entry.mimic[0]}' of .* mimics"):
                Robot.from_example_robot_data(entry.name, load_visuals=False)


def test_the_continuous_arm_says_which_joints(by_name):
    assert by_name["kinova"].continuous == ("j2s6s200_joint_1", "j2s6s200_joint_4",
                                            "j2s6s200_joint_6")


def test_robots_lists_arms_with_joint_counts_and_short_names(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line for line in out.splitlines()[1:] if line.strip()}
    assert "ur10_robot.urdf" in rows["ur10"] and rows["ur10"].split()[1] == "6"
    assert "7 +2 gripper  mimic panda_finger_joint2: lock" in rows["panda"]
    assert rows["so101"].split()[1:4] == ["5", "+1", "gripper"]
    assert "arm (continuous joints)" in rows["kinova"]
    for legged in ("solo12", "anymal", "talos_full_v2", "iris"):
        assert legged not in rows
    assert "/" not in rows["ur10"].split()[0] and not any(r.split()[-1].startswith("/")
                                                        for r in rows.values())


def test_robots_json_and_all(capsys):
    assert main(["robots", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    names = {e["name"] for e in listed}
    assert {"ur5", "panda", "double_pendulum"} <= names and "solo12" not in names
    panda = next(e for e in listed if e["name"] == "panda")
    assert panda["joints"] == 7 and panda["kind"] == "arm"
    assert panda["urdf"] == "panda_description/urdf/panda.urdf"
    assert main(["robots", "--all", "--json"]) == 0
    everything = {e["name"]: e for e in json.loads(capsys.readouterr().out) if e["name"]}
    assert everything["solo12"]["kind"] == "branched" and len(everything) > len(names)
