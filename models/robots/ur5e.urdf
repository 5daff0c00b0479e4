<?xml version="1.0"?>
<!-- A UR5e-class 6-DOF arm, written for vff from Universal Robots' published parameters.

  Kinematics: the standard Denavit-Hartenberg table of the UR5e that Universal Robots publishes
  ("DH parameters for calculations of kinematics and dynamics", universal-robots.com, support
  article): d = (0.1625, 0, 0, 0.1333, 0.0997, 0.0996) m, a = (0, -0.425, -0.3922, 0, 0, 0) m,
  alpha = (pi/2, 0, 0, pi/2, -pi/2, 0). Link i's frame here is DH frame i-1 turned by q_i, so
  joint i+1's origin in it is xyz = (a_i, 0, d_i), rpy = (alpha_i, 0, 0), and every axis is z.
  The flange (tool0) is DH frame 6.
  Masses and centres of mass: the same article (masses 3.761, 8.058, 2.846, 1.37, 1.3, 0.365 kg;
  centres of mass in DH frame i, given in each <inertial> comment and moved to link i's frame
  by (a_i, 0, d_i) + Rot_x(alpha_i) c).
  Rotational inertias: vff's approximation, not a published value: each is a uniform solid cylinder of the link's
  mass (radius r, length l, axis along a DH frame i axis, given in each comment):
  m r^2/2 about the axis, m (3 r^2 + l^2)/12 across it. An approximation of the real arm's,
  physically consistent (positive definite, triangle inequality).
  Joint limits: vff's own round values of the order of a UR5e's, not taken from a datasheet:
  +-2 pi rad (the elbow +-pi), pi rad/s for the three large joints and 2 pi rad/s for the
  wrists, 150 N m for the three large joints and 28 N m for the wrists.
  Nothing here is identified from a real arm: it is a realistic arm for checking the paper's
  claims in 3-D, not a model of anyone's UR5e. -->
<robot name="ur5e_class">
  <link name="base_link"/>
  <joint name="shoulder_pan" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318531" upper="6.28318531" velocity="3.14159265" effort="150"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <!-- centre of mass (0, -0.02561, 0.00193) m in DH frame 1; cylinder r = 0.06 m, l = 0.15 m along DH z -->
      <origin xyz="0 -0.00193 0.13689" rpy="1.5707963267948966 0 0"/>
      <mass value="3.761"/>
      <inertia ixx="0.010436775" ixy="0" ixz="0" iyy="0.010436775" iyz="0" izz="0.0067698"/>
    </inertial>
  </link>
  <joint name="shoulder_lift" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.1625" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318531" upper="6.28318531" velocity="3.14159265" effort="150"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <!-- centre of mass (0.2125, 0, 0.11336) m in DH frame 2; cylinder r = 0.054 m, l = 0.425 m along DH x -->
      <origin xyz="-0.2125 0 0.11336" rpy="0 0 0"/>
      <mass value="8.058"/>
      <inertia ixx="0.011748564" ixy="0" ixz="0" iyy="0.12716397" iyz="0" izz="0.12716397"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" velocity="3.14159265" effort="150"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <!-- centre of mass (0.15, 0, 0.0265) m in DH frame 3; cylinder r = 0.04 m, l = 0.3922 m along DH x -->
      <origin xyz="-0.2422 0 0.0265" rpy="0 0 0"/>
      <mass value="2.846"/>
      <inertia ixx="0.0022768" ixy="0" ixz="0" iyy="0.0376195759" iyz="0" izz="0.0376195759"/>
    </inertial>
  </link>
  <joint name="wrist_1" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318531" upper="6.28318531" velocity="6.28318531" effort="28"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <!-- centre of mass (0, -0.0018, 0.01634) m in DH frame 4; cylinder r = 0.045 m, l = 0.12 m along DH z -->
      <origin xyz="0 -0.01634 0.1315" rpy="1.5707963267948966 0 0"/>
      <mass value="1.37"/>
      <inertia ixx="0.0023375625" ixy="0" ixz="0" iyy="0.0023375625" iyz="0" izz="0.001387125"/>
    </inertial>
  </link>
  <joint name="wrist_2" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.1333" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318531" upper="6.28318531" velocity="6.28318531" effort="28"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <!-- centre of mass (0, 0.0018, 0.01634) m in DH frame 5; cylinder r = 0.045 m, l = 0.12 m along DH z -->
      <origin xyz="0 0.01634 0.0979" rpy="-1.5707963267948966 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.002218125" ixy="0" ixz="0" iyy="0.002218125" iyz="0" izz="0.00131625"/>
    </inertial>
  </link>
  <joint name="wrist_3" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.0997" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318531" upper="6.28318531" velocity="6.28318531" effort="28"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <!-- centre of mass (0, 0, -0.001159) m in DH frame 6; cylinder r = 0.045 m, l = 0.03 m along DH z -->
      <origin xyz="0 0 0.098441" rpy="0 0 0"/>
      <mass value="0.365"/>
      <inertia ixx="0.00021215625" ixy="0" ixz="0" iyy="0.00021215625" iyz="0" izz="0.0003695625"/>
    </inertial>
  </link>
  <joint name="flange" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.0996" rpy="0 0 0"/>
  </joint>
  <link name="tool0"/>
</robot>
