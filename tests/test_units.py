"""Each joint's units (robot/units.py): revolute in rad and N·m, prismatic in m and N."""

from __future__ import annotations

import pytest

from gtctlc.robot.units import PRISMATIC, REVOLUTE, unit_for, units_label


@pytest.mark.parametrize(("unit", "prismatic"), [
    ("rad", "m"), ("rad/s", "m/s"), ("rad·s", "m·s"), ("rad·s²", "m·s²"),
    ("N·m", "N"), ("N·m/s", "N/s"), ("N²·m²", "N²"), ("N²·m²·s", "N²·s"),
    ("%", "%"), ("s", "s"), ("points", "points"), ("", ""),
])
def test_a_revolute_unit_on_a_prismatic_joint(unit, prismatic):
    assert unit_for(unit, PRISMATIC) == prismatic
    assert unit_for(unit, REVOLUTE) == unit == unit_for(unit)


def test_a_columns_unit_over_its_joints():
    assert units_label("rad", [REVOLUTE, REVOLUTE]) == "rad"
    assert units_label("rad", [PRISMATIC]) == "m"
    assert units_label("rad", [PRISMATIC, REVOLUTE, PRISMATIC]) == "m or rad"  # joint order
    assert units_label("N·m", [REVOLUTE, PRISMATIC]) == "N·m or N"
    assert units_label("%", [REVOLUTE, PRISMATIC]) == "%"
    assert units_label("rad", []) == "rad"
