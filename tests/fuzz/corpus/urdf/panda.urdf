<?xml version="1.0"?>
<!--
  Franka Emika Panda (7 revolute joints, Franka Hand with fixed fingers) for isc3.
  Written for this project from Franka's published facts; no file of franka_description was copied.

  Sources
  - Kinematics: Franka Control Interface documentation, "Robot and interface specifications":
    modified (Craig) Denavit-Hartenberg table
        joint  a_{i-1} (m)  d_i (m)  alpha_{i-1} (rad)
        1      0            0.333    0
        2      0            0        -pi/2
        3      0            0.316    pi/2
        4      0.0825       0        pi/2
        5      -0.0825      0.384    -pi/2
        6      0            0        pi/2
        7      0.088        0        pi/2
        flange 0            0.107    0
    A modified-DH row is RotX(alpha) TransX(a) RotZ(theta) TransZ(d); as a URDF joint origin that is
    xyz = (a, -d sin(alpha), d cos(alpha)), rpy = (alpha, 0, 0), axis z.
    Franka Hand: mounted on the flange rotated -pi/4 about z; TCP 0.1034 m along the hand's z.
  - Limits (same documentation): q_min/q_max (rad), dq_max (rad/s), tau_max (N m) per joint:
        q_max   2.8973  1.7628  2.8973 -0.0698  2.8973  3.7525  2.8973
        q_min  -2.8973 -1.7628 -2.8973 -3.0718 -2.8973 -0.0175 -2.8973
        dq_max  2.1750  2.1750  2.1750  2.1750  2.6100  2.6100  2.6100
        tau_max 87      87      87      87      12      12      12
    Cartesian limits (used by the drive system, not by URDF): 1.7 m/s, 13 m/s^2.
  - Masses, centres of mass and inertia tensors (about the COM, link-frame axes): C. Gaz, M. Cognetti,
    A. Oliva, P. Robuffo Giordano, A. De Luca, "Dynamic Identification of the Franka Emika Panda Robot
    With Retrieval of Feasible Parameters Using Penalty-Based Optimization", IEEE Robotics and Automation
    Letters 4(4), 2019; the same numbers are in franka_ros, franka_description/robots/common/inertial.yaml.
    Hand and fingers: the values listed there for hand (0.73 kg) and fingers (0.015 kg each).
  Choices of isc3
  - The fingers are fixed joints (closed): the teleoperation task and the reach task never grasp, and
    fixed fingers keep the ODE chain at 7 bodies (they are merged into link7's body with the hand).
  - Visual meshes are the project's own simple solids (scripts/make_panda_meshes.py); the collision
    geometry is the same solids as URDF primitives (cylinders, boxes), which urdfdom 3.0.1 supports
    (it drops <capsule>). RobotModel::load_urdf(path, mesh_dir) swaps in the official meshes when given
    a directory laid out as visual/<link>.dae, collision/<link>.stl.
  - Frames: panda_link0 is the robot base (world) frame, z up; panda_hand_tcp is the tool centre point.
-->
<robot name="panda">
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.041018 -0.00014 0.049974" rpy="0 0 0"/>
      <mass value="0.629769"/>
      <inertia ixx="0.00315" ixy="8.2904e-07" ixz="0.00015" iyy="0.00388" iyz="8.2299e-06" izz="0.004285"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/visual/link0.obj"/></geometry>
      <material name="link0_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.04 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.14"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.12 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.1 0.13 0.1"/></geometry>
    </collision>
  </link>
  <!-- modified DH row 1: a=0 m, d=0.333 m, alpha=0 rad -->
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.003875 0.002081 -0.04762" rpy="0 0 0"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/visual/link1.obj"/></geometry>
      <material name="link1_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.15"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
    </collision>
  </link>
  <!-- modified DH row 2: a=0 m, d=0 m, alpha=-1.57079632679 rad -->
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/visual/link2.obj"/></geometry>
      <material name="link2_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.1 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.06" length="0.15"/></geometry>
    </collision>
  </link>
  <!-- modified DH row 3: a=0 m, d=0.316 m, alpha=1.57079632679 rad -->
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/visual/link3.obj"/></geometry>
      <material name="link3_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0825 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.04 0 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.08 0.1 0.06"/></geometry>
    </collision>
  </link>
  <!-- modified DH row 4: a=0.0825 m, d=0 m, alpha=1.57079632679 rad -->
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/visual/link4.obj"/></geometry>
      <material name="link4_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.0825 0.07 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.055" length="0.14"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.04 0.03 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.1"/></geometry>
    </collision>
  </link>
  <!-- modified DH row 5: a=-0.0825 m, d=0.384 m, alpha=-1.57079632679 rad -->
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/visual/link5.obj"/></geometry>
      <material name="link5_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.035 -0.18" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.2"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.03 -0.07" rpy="0 0 0"/>
      <geometry><box size="0.09 0.07 0.08"/></geometry>
    </collision>
  </link>
  <!-- modified DH row 6: a=0 m, d=0 m, alpha=1.57079632679 rad -->
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/visual/link6.obj"/></geometry>
      <material name="link6_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.08 0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.088 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
    </collision>
  </link>
  <!-- modified DH row 7: a=0.088 m, d=0 m, alpha=1.57079632679 rad -->
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/visual/link7.obj"/></geometry>
      <material name="link7_color"><color rgba="0.25 0.25 0.27 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.014"/></geometry>
    </collision>
  </link>
  <!-- flange: d = 0.107 m along link7's z -->
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="panda_link8"/>
  <!-- Franka Hand: -45 degrees about the flange's z -->
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.785398163397"/>
  </joint>
  <link name="panda_hand">
    <inertial>
      <origin xyz="-0.01 0 0.03" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0017"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/visual/hand.obj"/></geometry>
      <material name="hand_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.06 0.2 0.056"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.004" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.008"/></geometry>
    </collision>
  </link>
  <!-- fingers: fixed, closed (Franka: prismatic 0..0.04 m each, along +y and -y of the hand at z = 0.0584 m) -->
  <joint name="panda_finger_joint1" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
  </joint>
  <link name="panda_leftfinger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.375e-06" ixy="0" ixz="0" iyy="2.375e-06" iyz="0" izz="7.5e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/visual/finger.obj"/></geometry>
      <material name="leftfinger_color"><color rgba="0.25 0.25 0.27 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.012 0.026" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.052"/></geometry>
    </collision>
  </link>
  <joint name="panda_finger_joint2" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
  </joint>
  <link name="panda_rightfinger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.375e-06" ixy="0" ixz="0" iyy="2.375e-06" iyz="0" izz="7.5e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 3.14159265359"/>
      <geometry><mesh filename="meshes/visual/finger.obj"/></geometry>
      <material name="rightfinger_color"><color rgba="0.25 0.25 0.27 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.012 0.026" rpy="0 0 3.14159265359"/>
      <geometry><box size="0.02 0.02 0.052"/></geometry>
    </collision>
  </link>
  <!-- tool centre point: 0.1034 m along the hand's z -->
  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
  <link name="panda_hand_tcp"/>
</robot>
