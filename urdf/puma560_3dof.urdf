<?xml version="1.0"?>
<!--
  PUMA 560, first three joints (waist, shoulder, elbow), for gtctlc.

  WHERE THE NUMBERS COME FROM
  ===========================
  Kinematics and link dynamics: Peter Corke's Robotics Toolbox for Python 1.5,
  roboticstoolbox.models.DH.Puma560, which holds the Armstrong/Corke consensus values
  (P. Corke and B. Armstrong-Helouvry, "A search for consensus among model parameters
  reported for the PUMA 560 robot", Proc. IEEE ICRA 1994, pp. 1608-1613). The same table
  is in the repository's DESIGN.md, section "The robot". Standard DH, A_i = Rz(theta_i) Tz(d_i)
  Tx(a_i) Rx(alpha_i); centre of mass r_i in the distal DH frame i; inertia I_i about the
  COM in frame-i axes; gravity -9.81 m/s^2 along base z (Pinocchio's default).

    link  a [m]   d [m]     alpha   m [kg]  r [m]                     Ixx, Iyy, Izz [kg m^2]
    1     0       0.67183   +pi/2   0       (0, 0, 0)                 0, 0.35, 0
    2     0.4318  0         0       17.4    (-0.3638, 0.006, 0.2275)  0.13, 0.524, 0.539
    3     0.0203  0.15005   -pi/2   4.8     (-0.0203, -0.0141, 0.07)  0.066, 0.086, 0.0125

  d1 = 26.45 in = 0.67183 m is Corke's pedestal height (mounting surface to shoulder axis),
  so base_link is the DH base frame 0 on the mounting surface.

  Joint zeros and positive directions are exactly Corke's: q_urdf = DH theta (offset 0).
  Construction: URDF link i frame := DH frame {i-1} rotated by Rz(theta_i). Hence
    joint i <origin> = Tz(d_{i-1}) Tx(a_{i-1}) Rx(alpha_{i-1}) (identity for joint 1), axis z;
    DH frame i = link-i frame * Tz(d_i) Tx(a_i) Rx(alpha_i) =: (R_i, p_i), p_i = (a_i, 0, d_i);
    link-i COM in the URDF link frame = p_i + R_i r_i, inertia = R_i I_i R_i^T.
  Worked out (exact: R_i is a quarter turn or the identity):
    link1: COM (0, 0, 0.67183), I = diag(0, 0, 0.35). Corke's Iyy = 0.35 in DH frame 1 is
           about y1, which is the joint-1 axis (alpha1 = pi/2): here it is Izz about joint 1.
    link2: COM (0.068, 0.006, 0.2275), I = diag(0.13, 0.524, 0.539) (alpha2 = 0).
    link3: COM (0, 0.07, 0.16415), I = diag(0.066, 0.0125, 0.086) (Rx(-pi/2) swaps y and z).

  Link 1 has m = 0, exactly as in Corke's table (Armstrong found no value; with joint 1
  fixed to the ground only its Izz about the joint axis enters the dynamics). Pinocchio
  4.1 and yourdfpy accept mass 0 with a non-zero inertia, so it is kept exact.

  Frames: base_link = DH frame 0; link1, link2, link3 = URDF link frames above; link3_dh =
  DH frame 3 (fixed to link3, no inertia, for payloads and FK checks); wrist_centre = DH
  frame 3 translated by d4 = 0.4318 m along z3 (the origin of DH frame 4 at q4 = 0, where
  the wrist axes meet; no inertia). Pinocchio merges the fixed joints into link3 and keeps
  link3_dh and wrist_centre as frames.

  WRIST: LEFT OUT. Links 4 to 6 (m = 0.82, 0.34, 0.09 kg in Corke's table) are not in
  this model, neither as joints nor as a payload welded onto link 3, so that M(q), g(q) and
  N(q, v) compare exactly with Corke's Puma560 restricted to its first three links. Add a
  wrist or tool as a payload at wrist_centre if wanted.

  MOTOR INERTIA: the reflected motor inertia Jm G^2 (0.784, 2.325, 0.577 kg m^2 for joints
  1 to 3; Jm = 200e-6 kg m^2, G = -62.6111, 107.815, -53.7063) is NOT in this file: URDF
  cannot hold armature. The gtctlc Robot class applies it as an option through Pinocchio's
  model.armature (CRBA, RNEA and ABA all honour it). Friction is not in this file either.

  WARNING, link 3 inertia is not physical: its principal moments break the triangle
  inequality, 0.066 + 0.0125 = 0.0785 < 0.086. This is the consensus value and it is kept
  as is (Pinocchio accepts it silently; MuJoCo refuses it). Link 1's (0, 0, 0.35) with m = 0
  also breaks it (0 + 0 < 0.35); only its Izz matters for a fixed-base joint 1.

  LIMITS
  Position (rad): Corke's qlim (from Wang and Chen, IEEE Trans. RA 7(4), 1991):
    joint1 [-160, 160] deg, joint2 [-45, 225] deg, joint3 [-225, 45] deg.
  Effort (N m, at the joint, symmetric): 97.6, 186.4, 89.4, the PUMA 560 maximum joint
    torques of B. Armstrong, O. Khatib and J. Burdick, "The explicit dynamic model and
    inertial parameters of the PUMA 560 arm", Proc. IEEE ICRA 1986 (Table 7 "Maximum
    torque"), as commonly quoted; the primary table was not re-read here.
  Velocity (rad/s, at the joint): 1.92, 1.51, 2.40, from P. Corke, "Visual Control of
    Robots", Research Studies Press 1996 (Table 2.21, load-referenced maximum joint
    velocity: measured motor voltage-saturation speeds 120, 163, 129 rad/s divided by
    |G|); taken from a secondary quotation and not re-read here. Unimation published no
    per-joint speed in the sources found. Treat these as approximate.

  VISUALS: simple cylinders, boxes and a sphere, only for drawing (Meshcat); the forearm is
  drawn reaching the wrist centre although d4 belongs to link 4. No collision geometry.
-->
<robot name="puma560_3dof">

  <material name="pedestal_grey">
    <color rgba="0.45 0.45 0.48 1.0"/>
  </material>
  <material name="puma_ivory">
    <color rgba="0.90 0.88 0.80 1.0"/>
  </material>
  <material name="puma_blue">
    <color rgba="0.20 0.35 0.65 1.0"/>
  </material>
  <material name="wrist_orange">
    <color rgba="0.95 0.55 0.15 1.0"/>
  </material>

  <!-- DH frame 0, on the mounting surface; z up. -->
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry>
        <box size="0.40 0.40 0.02"/>
      </geometry>
      <material name="pedestal_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.275" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.10" length="0.55"/>
      </geometry>
      <material name="pedestal_grey"/>
    </visual>
  </link>

  <!-- Waist. Link 1 frame = DH frame 0 rotated by Rz(q1). -->
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.792526803190927" upper="2.792526803190927" effort="97.6" velocity="1.92"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.67183" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0.35"/>
    </inertial>
    <!-- column from the pedestal to the shoulder -->
    <visual>
      <origin xyz="0 0 0.610915" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.09" length="0.12183"/>
      </geometry>
      <material name="puma_ivory"/>
    </visual>
    <!-- shoulder housing, along the joint-2 axis (z1 = -y of this frame) -->
    <visual>
      <origin xyz="0 -0.05 0.67183" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.10" length="0.30"/>
      </geometry>
      <material name="puma_ivory"/>
    </visual>
  </link>

  <!-- Shoulder. Origin Tz(d1) Rx(alpha1): link 2 frame = DH frame 1 rotated by Rz(q2). -->
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.67183" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="3.9269908169872414" effort="186.4"
           velocity="1.51"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.068 0.006 0.2275" rpy="0 0 0"/>
      <mass value="17.4"/>
      <inertia ixx="0.13" ixy="0" ixz="0" iyy="0.524" iyz="0" izz="0.539"/>
    </inertial>
    <!-- upper arm, from the shoulder axis to the elbow axis (a2 = 0.4318 m along x2) -->
    <visual>
      <origin xyz="0.2159 0 0.08" rpy="0 0 0"/>
      <geometry>
        <box size="0.56 0.13 0.10"/>
      </geometry>
      <material name="puma_blue"/>
    </visual>
    <!-- elbow housing, along the joint-3 axis (z2 = z of this frame) -->
    <visual>
      <origin xyz="0.4318 0 0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.07" length="0.12"/>
      </geometry>
      <material name="puma_blue"/>
    </visual>
  </link>

  <!-- Elbow. Origin Tx(a2): link 3 frame = DH frame 2 rotated by Rz(q3). -->
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4318 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.9269908169872414" upper="0.7853981633974483" effort="89.4"
           velocity="2.40"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0 0.07 0.16415" rpy="0 0 0"/>
      <mass value="4.8"/>
      <inertia ixx="0.066" ixy="0" ixz="0" iyy="0.0125" iyz="0" izz="0.086"/>
    </inertial>
    <!-- elbow hub, along the joint-3 axis up to the d3 = 0.15005 m offset -->
    <visual>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.08"/>
      </geometry>
      <material name="puma_ivory"/>
    </visual>
    <!-- forearm along z3 (= +y of this frame) from DH frame 3 to the wrist centre -->
    <visual>
      <origin xyz="0.0203 0.2159 0.15005" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.4318"/>
      </geometry>
      <material name="puma_ivory"/>
    </visual>
    <!-- wrist (links 4 to 6 are not modelled; drawn only) -->
    <visual>
      <origin xyz="0.0203 0.4318 0.15005" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.05"/>
      </geometry>
      <material name="wrist_orange"/>
    </visual>
  </link>

  <!-- DH frame 3 = link3 frame * Tz(d3) Tx(a3) Rx(alpha3). -->
  <joint name="link3_dh_joint" type="fixed">
    <parent link="link3"/>
    <child link="link3_dh"/>
    <origin xyz="0.0203 0 0.15005" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="link3_dh"/>

  <!-- Wrist centre: DH frame 3 * Tz(d4), d4 = 0.4318 m (Corke's link-4 offset). -->
  <joint name="wrist_centre_joint" type="fixed">
    <parent link="link3_dh"/>
    <child link="wrist_centre"/>
    <origin xyz="0 0 0.4318" rpy="0 0 0"/>
  </joint>
  <link name="wrist_centre"/>

</robot>
