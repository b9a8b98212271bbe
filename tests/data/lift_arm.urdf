<?xml version="1.0"?>
<!--
  A vertical lift carrying a one-link arm: a prismatic joint, then a revolute one, for the
  tests of units (a prismatic joint moves in m, m/s, N: tests/test_hardening.py).

    carriage: 5.0 kg, moved by joint "lift" along base +z, 0 ... 0.5 m, effort 300 N
    arm:      1.7 kg, COM 0.22 m along y, about x: joint "elbow", effort 50 N·m
  Made-up numbers, not a real robot; no visual geometry (animations are skipped).
-->
<robot name="lift_arm">

  <link name="base_link"/>

  <joint name="lift" type="prismatic">
    <parent link="base_link"/>
    <child link="carriage"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.5" effort="300" velocity="1"/>
  </joint>

  <link name="carriage">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="carriage"/>
    <child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="50" velocity="5"/>
  </joint>

  <link name="arm">
    <inertial>
      <origin xyz="0 0.22 0" rpy="0 0 0"/>
      <mass value="1.7"/>
      <inertia ixx="0.065" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.062"/>
    </inertial>
  </link>

</robot>
