<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 14 R820 with a vertical striker, for the PuckHit task (crates/env/src/iiwa.rs).

  Sources, number by number:
  - Kinematics: KUKA, "LBR iiwa 7 R800, LBR iiwa 14 R820 Specification" (spec sheet, dimension
    drawing): 0.36 m base to shoulder (axis 2), 0.42 m shoulder to elbow (axis 4), 0.40 m elbow to
    wrist (axis 6), 0.126 m wrist to flange. The split of 0.36 and 0.42 around axes 1 and 3
    (0.1575 + 0.2025, 0.2045 + 0.2155) and of the wrist (0.1845 + 0.2155, 0.081 + 0.045) is where
    KUKA's description package places the joint frames; only the sums enter the kinematics.
  - Joint position limits (±170°, ±120°, ±170°, ±120°, ±170°, ±120°, ±175°), maximum torques
    (320, 320, 176, 176, 110, 40, 40 N·m) and maximum velocities (85, 85, 100, 75, 130, 135,
    135 °/s): the same spec sheet, axis data table.
  - Link masses (5.76, 6.35, 3.5, 3.5, 3.5, 1.8, 1.2 kg; 30.6 kg with the 5 kg base against the
    spec sheet's 29.9 kg total): the per-link split of Drake's iiwa14 model
    (RobotLocomotion/drake, manipulation/models/iiwa_description), derived from KUKA's CAD; the
    spec sheet gives only the total. Centres of mass and inertias are ours: each link as a
    uniform solid cylinder of its collision capsule's radius and overall length, centred on it
    (link 7 with the striker: 1.2 + 0.2 kg over the flange and rod).
  - Collision shapes: ours, one capsule per link enclosing the link's housing (radii from the
    spec sheet's drawing: 0.09 m at the shoulder tapering to 0.05 m at the flange).
  - Striker: ours, a 0.12 m rod of radius 0.015 m from the flange along the tool axis, 0.2 kg.
    The mallet sphere at its end (the end effector, radius `env.ee_radius`) is added in code.

  Joint axes follow KUKA's convention (A2, A6 about +y, A4 about −y of the parent frame); in the
  zero posture every link frame is parallel to the base frame and the arm points straight up.
-->
<robot name="lbr_iiwa_14_r820">
  <link name="link_0">
    <inertial>
      <origin xyz="0 0 0.08"/>
      <mass value="5.0"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.025" iyz="0" izz="0.03"/>
    </inertial>
  </link>

  <joint name="a1" type="revolute">
    <parent link="link_0"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="320" velocity="1.48353"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="5.76"/>
      <inertia ixx="0.0493" ixy="0" ixz="0" iyy="0.0493" iyz="0" izz="0.0233"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><capsule radius="0.09" length="0.1"/></geometry>
    </collision>
  </link>

  <joint name="a2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.2025" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.09440" upper="2.09440" effort="320" velocity="1.48353"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="6.35"/>
      <inertia ixx="0.0543" ixy="0" ixz="0" iyy="0.0543" iyz="0" izz="0.0257"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><capsule radius="0.09" length="0.1"/></geometry>
    </collision>
  </link>

  <joint name="a3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.2045" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="176" velocity="1.74533"/>
  </joint>
  <link name="link_3">
    <inertial>
      <origin xyz="0 0 0.11"/>
      <mass value="3.5"/>
      <inertia ixx="0.0285" ixy="0" ixz="0" iyy="0.0285" iyz="0" izz="0.0112"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.11" rpy="0 0 0"/>
      <geometry><capsule radius="0.08" length="0.12"/></geometry>
    </collision>
  </link>

  <joint name="a4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.2155" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.09440" upper="2.09440" effort="176" velocity="1.30900"/>
  </joint>
  <link name="link_4">
    <inertial>
      <origin xyz="0 0 0.09"/>
      <mass value="3.5"/>
      <inertia ixx="0.0253" ixy="0" ixz="0" iyy="0.0253" iyz="0" izz="0.0112"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><capsule radius="0.08" length="0.1"/></geometry>
    </collision>
  </link>

  <joint name="a5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0.1845" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="110" velocity="2.26893"/>
  </joint>
  <link name="link_5">
    <inertial>
      <origin xyz="0 0 0.11"/>
      <mass value="3.5"/>
      <inertia ixx="0.0262" ixy="0" ixz="0" iyy="0.0262" iyz="0" izz="0.0098"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.11" rpy="0 0 0"/>
      <geometry><capsule radius="0.075" length="0.12"/></geometry>
    </collision>
  </link>

  <joint name="a6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0.2155" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.09440" upper="2.09440" effort="40" velocity="2.35619"/>
  </joint>
  <link name="link_6">
    <inertial>
      <origin xyz="0 0 0.03"/>
      <mass value="1.8"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.0044"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.02"/></geometry>
    </collision>
  </link>

  <joint name="a7" type="revolute">
    <parent link="link_6"/>
    <child link="link_7"/>
    <origin xyz="0 0 0.081" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05433" upper="3.05433" effort="40" velocity="2.35619"/>
  </joint>
  <link name="link_7">
    <inertial>
      <origin xyz="0 0 0.06"/>
      <mass value="1.4"/>
      <inertia ixx="0.007" ixy="0" ixz="0" iyy="0.007" iyz="0" izz="0.0017"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.01"/></geometry>
    </collision>
    <!-- The striker rod, flange (z = 0.045) to the mallet centre (z = 0.165). -->
    <collision>
      <origin xyz="0 0 0.105" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.12"/></geometry>
    </collision>
  </link>
</robot>
