<?xml version="1.0"?>
<!--
  hexapod.urdf: the six-legged walker of Smith & Herrmann (2011), Section 4.2 and Fig. 3.

  An insect-like robot: a thorax, two antennae and three pairs of legs. Every leg meets the
  thorax in a two-axis hip (two servo-driven revolute joints through a small intermediate
  "coxa" link), followed by a femur, an UNACTUATED knee (a revolute joint whose spring-damper
  torque is applied in code, hkrl_edu/hexapod.py) and a tibia ending in a foot.

  Geometry: LpzRobots Hexapod::create scaled by 0.3 (body 1 x 1/3 x 1/8, femur and tibia 0.5 x
  legLength 0.6, legSpreading pi/12), without the tarsus, the
  "big box" and the antenna springs. These numbers were measured in PyBullet 3.2.7 to stand still,
  walk with a tripod gait at 0.12-0.31 m/s and creep at only ~0.01-0.04 m/s under random commands
  (docs: /work/shared/HEXAPOD.md section 1, re-measured by benchmarks/bench_hexapod.py).

  Units: SI (m, kg, kg m^2, rad). Frames: x forward (towards the antennae), y left, z up.
  Inertias are the solid-shape formulas about each link's centre of mass; every tensor is
  diagonal, positive and satisfies the triangle inequality (Ixx + Iyy >= Izz and permutations),
  which tests/test_hexapod.py checks by parsing this file. Load with
  URDF_USE_INERTIA_FROM_FILE, otherwise PyBullet silently recomputes inertias from the
  collision shapes (and gives the collision-less coxa ~1e-8 instead of 5.8e-7).
  Total mass: 0.46 + 2 x 0.005 + 6 x (0.010 + 0.040 + 0.040) = 1.01 kg.

  Joint naming follows the direction the LEG MOVES (LpzRobots coxaJointLimitV / H, the paper's
  NGnet ranges):
    <leg>_swing  fore/aft movement ("horizontal movement"), VERTICAL axis,   limit +-pi/4
    <leg>_lift   up/down movement  ("vertical movement"),  HORIZONTAL axis, limit +-pi/8
    <leg>_knee   passive spring joint femur-tibia, horizontal axis,         limit +-pi/4
  Legs: L1 L2 L3 (left, front to back), R1 R2 R3 (right, front to back).
  Signs are chosen so that on EVERY leg: swing + = foot forward (+x), lift + = foot up,
  knee + = foot outward. The left swing axis is therefore (0 0 -1) and the right one (0 0 1).

  Rest pose (all joint angles 0): femur horizontal, tibia vertical. The thorax centre is then at
  z = 0.105 m: hip 0.005 below the thorax centre, tibia 0.09 + foot radius 0.01 = 0.10 below the
  hip. Feet at (+-0.162, +-0.151) and (0, +-0.155) m.

  Joint limits: effort and velocity are informative only. The hip servos' force is set in code
  (setJointMotorControlArray force=servo_force); the knees' default motor is disabled in code.
  Self-collision is off (the legs cannot reach each other within the joint limits).
-->
<robot name="hexapod">

  <material name="body"><color rgba="0.85 0.55 0.15 1"/></material>
  <material name="leg"><color rgba="0.25 0.25 0.30 1"/></material>
  <material name="joint"><color rgba="0.70 0.10 0.10 1"/></material>
  <material name="foot"><color rgba="0.10 0.10 0.10 1"/></material>

  <!-- ================================================================================
       thorax: the body, a box 0.30 x 0.10 x 0.04 m (LpzRobots 1 x 1/3 x 1/8, scaled 0.3).
       mass 0.46 kg = 46 % of the total 1.01 kg (LpzRobots puts ~70 % in the body; the measured
       design uses 0.46 kg, and bodies of 0.35-1.4 kg walked within 10 % of the same speed).
       Box inertia: Ixx = m (b^2 + c^2) / 12 = 0.46 (0.10^2 + 0.04^2) / 12 = 4.447e-4
                    Iyy = m (a^2 + c^2) / 12 = 0.46 (0.30^2 + 0.04^2) / 12 = 3.511e-3
                    Izz = m (a^2 + b^2) / 12 = 0.46 (0.30^2 + 0.10^2) / 12 = 3.833e-3
       ================================================================================ -->
  <link name="thorax">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.46"/>
      <inertia ixx="4.447e-4" ixy="0" ixz="0" iyy="3.511e-3" iyz="0" izz="3.833e-3"/>
    </inertial>
    <visual>
      <geometry><box size="0.30 0.10 0.04"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <geometry><box size="0.30 0.10 0.04"/></geometry>
    </collision>
  </link>

  <!-- antenna_left: a thin rod (cylinder r 0.003, l 0.08 m, 5 g) FIXED to the front of the thorax at
       (0.15, +0.025, 0.01), pointing forward and 30 deg up (rpy pitch -pi/6 turns the
       link x axis up). No spring (LpzRobots' antenna springs are omitted). Its frame has x along
       the rod; the cylinder (URDF axis z) is turned onto x by rpy (0 pi/2 0).
       Cylinder inertia about its centre: axial m r^2 / 2 = 0.005 * 0.003^2 / 2 = 2.25e-8,
       transverse m (3 r^2 + l^2) / 12 = 0.005 (3 * 0.003^2 + 0.08^2) / 12 = 2.678e-6. -->
  <link name="antenna_left">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="2.25e-8" ixy="0" ixz="0" iyy="2.678e-6" iyz="0" izz="2.678e-6"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.003" length="0.08"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.003" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="antenna_left_fixed" type="fixed">
    <parent link="thorax"/>
    <child link="antenna_left"/>
    <origin xyz="0.15 0.025 0.01" rpy="0 -0.5235987755982988 0"/>
  </joint>

  <!-- antenna_right: a thin rod (cylinder r 0.003, l 0.08 m, 5 g) FIXED to the front of the thorax at
       (0.15, -0.025, 0.01), pointing forward and 30 deg up (rpy pitch -pi/6 turns the
       link x axis up). No spring (LpzRobots' antenna springs are omitted). Its frame has x along
       the rod; the cylinder (URDF axis z) is turned onto x by rpy (0 pi/2 0).
       Cylinder inertia about its centre: axial m r^2 / 2 = 0.005 * 0.003^2 / 2 = 2.25e-8,
       transverse m (3 r^2 + l^2) / 12 = 0.005 (3 * 0.003^2 + 0.08^2) / 12 = 2.678e-6. -->
  <link name="antenna_right">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="2.25e-8" ixy="0" ixz="0" iyy="2.678e-6" iyz="0" izz="2.678e-6"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.003" length="0.08"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.003" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="antenna_right_fixed" type="fixed">
    <parent link="thorax"/>
    <child link="antenna_right"/>
    <origin xyz="0.15 -0.025 0.01" rpy="0 -0.5235987755982988 0"/>
  </joint>

  <!-- ================================================================================
       leg L1: left front leg. Hip at (+0.135, +0.050, -0.005) on the thorax, leg frame
       yaw +75 deg (pointing leftward, turned 15 deg forward (legSpreading pi/12)). In the leg frame x points
       outward along the leg, z up.
       ================================================================================ -->
  <!-- coxa: the small intermediate link of the two-axis hip (a universal joint built from two
       revolute joints). Sphere r 0.012 m, VISUAL ONLY (no collision shape: it sits inside the
       hip). 10 g so that the chain has no massless link (Featherstone needs positive inertia):
       sphere inertia 2/5 m r^2 = 0.4 * 0.010 * 0.012^2 = 5.76e-7 (x3).
       femur: cylinder r 0.010, l 0.09 m along the leg (LpzRobots 0.5 x legLength 0.6 x 0.3),
       40 g, centre 0.045 m out from the lift axis. Cylinder inertia about its centre: axial
       (x) m r^2 / 2 = 0.04 * 0.01^2 / 2 = 2.0e-6, transverse m (3 r^2 + l^2) / 12
       = 0.04 (3e-4 + 8.1e-3) / 12 = 2.8e-5.
       tibia: cylinder r 0.008, l 0.09 m pointing down from the knee (30 g, centre z = -0.045)
       plus a foot sphere r 0.010 m (10 g) at its tip (z = -0.09), one rigid link of 40 g.
       Combined centre of mass z_c = (0.03 * 0.045 + 0.01 * 0.09) / 0.04 = -0.05625 m.
       Transverse inertia about it (parallel axes): cylinder 0.03 (3 * 0.008^2 + 0.09^2) / 12
       = 2.073e-5 + 0.03 * 0.01125^2 = 3.80e-6; foot 2/5 * 0.01 * 0.01^2 = 4.0e-7 + 0.01 * 0.03375^2
       = 1.139e-5; sum 3.63e-5. Axial: 0.03 * 0.008^2 / 2 + 4.0e-7 = 1.36e-6.
       About the knee axis: I_knee = 3.63e-5 + 0.04 * 0.05625^2 = 1.629e-4 kg m^2 (sets the knee's
       natural frequency sqrt(k / I_knee) = 78 rad/s at k = 1 N m/rad and the stability bounds of
       the explicit spring-damper: an isolated tibia needs c dt / I < 2 and
       k dt^2 / I + 2 c dt / I < 4; in the robot the femur and thorax recoil and the measured
       explosions fit these bounds with 0.8 I_knee, hexapod.py KNEE_INERTIA_FRACTION).
       foot friction: lateral_friction 1.0 on the tibia link; the ground also has 1.0 and Bullet
       multiplies the two, so mu = 1.0 (the gait speed is robust to mu in 0.2-1.5).
       swing joint (thorax -> coxa): vertical axis, fore/aft movement, +-pi/4 (coxaJointLimitH).
       lift joint (coxa -> femur), 0.015 m out along the leg: axis (0 -1 0) so + = foot up,
       +-pi/8 (coxaJointLimitV). knee (femur -> tibia) at the femur tip (0.09 0 0): axis (0 -1 0)
       so + = foot outward; rest angle 0 (tibia vertical), stops at +-pi/4.
       The same numbers apply to all six legs (comments not repeated). -->
  <link name="L1_coxa">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.010"/>
      <inertia ixx="5.76e-7" ixy="0" ixz="0" iyy="5.76e-7" iyz="0" izz="5.76e-7"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.012"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="L1_swing" type="revolute">
    <parent link="thorax"/>
    <child link="L1_coxa"/>
    <origin xyz="0.135 0.050 -0.005" rpy="0 0 1.3089969389957472"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="2.0" velocity="100.0"/>
  </joint>

  <link name="L1_femur">
    <inertial>
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <mass value="0.040"/>
      <inertia ixx="2.0e-6" ixy="0" ixz="0" iyy="2.8e-5" iyz="0" izz="2.8e-5"/>
    </inertial>
    <visual>
      <origin xyz="0.045 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.010" length="0.09"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0.045 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.010" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="L1_lift" type="revolute">
    <parent link="L1_coxa"/>
    <child link="L1_femur"/>
    <origin xyz="0.015 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.39269908169872414" upper="0.39269908169872414" effort="2.0" velocity="100.0"/>
  </joint>

  <link name="L1_tibia">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0 -0.05625" rpy="0 0 0"/>
      <mass value="0.040"/>
      <inertia ixx="3.63e-5" ixy="0" ixz="0" iyy="3.63e-5" iyz="0" izz="1.36e-6"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.09"/></geometry>
      <material name="leg"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.010"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.09"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.010"/></geometry>
    </collision>
  </link>
  <joint name="L1_knee" type="revolute">
    <parent link="L1_femur"/>
    <child link="L1_tibia"/>
    <origin xyz="0.09 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="10.0" velocity="100.0"/>
  </joint>

  <!-- ================================================================================
       leg L2: left middle leg. Hip at (+0.000, +0.050, -0.005) on the thorax, leg frame
       yaw +90 deg (pointing leftward). In the leg frame x points
       outward along the leg, z up.
       ================================================================================ -->
  <link name="L2_coxa">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.010"/>
      <inertia ixx="5.76e-7" ixy="0" ixz="0" iyy="5.76e-7" iyz="0" izz="5.76e-7"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.012"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="L2_swing" type="revolute">
    <parent link="thorax"/>
    <child link="L2_coxa"/>
    <origin xyz="0.000 0.050 -0.005" rpy="0 0 1.5707963267948966"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="2.0" velocity="100.0"/>
  </joint>

  <link name="L2_femur">
    <inertial>
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <mass value="0.040"/>
      <inertia ixx="2.0e-6" ixy="0" ixz="0" iyy="2.8e-5" iyz="0" izz="2.8e-5"/>
    </inertial>
    <visual>
      <origin xyz="0.045 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.010" length="0.09"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0.045 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.010" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="L2_lift" type="revolute">
    <parent link="L2_coxa"/>
    <child link="L2_femur"/>
    <origin xyz="0.015 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.39269908169872414" upper="0.39269908169872414" effort="2.0" velocity="100.0"/>
  </joint>

  <link name="L2_tibia">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0 -0.05625" rpy="0 0 0"/>
      <mass value="0.040"/>
      <inertia ixx="3.63e-5" ixy="0" ixz="0" iyy="3.63e-5" iyz="0" izz="1.36e-6"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.09"/></geometry>
      <material name="leg"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.010"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.09"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.010"/></geometry>
    </collision>
  </link>
  <joint name="L2_knee" type="revolute">
    <parent link="L2_femur"/>
    <child link="L2_tibia"/>
    <origin xyz="0.09 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="10.0" velocity="100.0"/>
  </joint>

  <!-- ================================================================================
       leg L3: left rear leg. Hip at (-0.135, +0.050, -0.005) on the thorax, leg frame
       yaw +105 deg (pointing leftward, turned 15 deg backward (legSpreading pi/12)). In the leg frame x points
       outward along the leg, z up.
       ================================================================================ -->
  <link name="L3_coxa">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.010"/>
      <inertia ixx="5.76e-7" ixy="0" ixz="0" iyy="5.76e-7" iyz="0" izz="5.76e-7"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.012"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="L3_swing" type="revolute">
    <parent link="thorax"/>
    <child link="L3_coxa"/>
    <origin xyz="-0.135 0.050 -0.005" rpy="0 0 1.8325957145940461"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="2.0" velocity="100.0"/>
  </joint>

  <link name="L3_femur">
    <inertial>
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <mass value="0.040"/>
      <inertia ixx="2.0e-6" ixy="0" ixz="0" iyy="2.8e-5" iyz="0" izz="2.8e-5"/>
    </inertial>
    <visual>
      <origin xyz="0.045 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.010" length="0.09"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0.045 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.010" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="L3_lift" type="revolute">
    <parent link="L3_coxa"/>
    <child link="L3_femur"/>
    <origin xyz="0.015 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.39269908169872414" upper="0.39269908169872414" effort="2.0" velocity="100.0"/>
  </joint>

  <link name="L3_tibia">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0 -0.05625" rpy="0 0 0"/>
      <mass value="0.040"/>
      <inertia ixx="3.63e-5" ixy="0" ixz="0" iyy="3.63e-5" iyz="0" izz="1.36e-6"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.09"/></geometry>
      <material name="leg"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.010"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.09"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.010"/></geometry>
    </collision>
  </link>
  <joint name="L3_knee" type="revolute">
    <parent link="L3_femur"/>
    <child link="L3_tibia"/>
    <origin xyz="0.09 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="10.0" velocity="100.0"/>
  </joint>

  <!-- ================================================================================
       leg R1: right front leg. Hip at (+0.135, -0.050, -0.005) on the thorax, leg frame
       yaw -75 deg (pointing rightward, turned 15 deg forward (legSpreading pi/12)). In the leg frame x points
       outward along the leg, z up.
       ================================================================================ -->
  <link name="R1_coxa">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.010"/>
      <inertia ixx="5.76e-7" ixy="0" ixz="0" iyy="5.76e-7" iyz="0" izz="5.76e-7"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.012"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="R1_swing" type="revolute">
    <parent link="thorax"/>
    <child link="R1_coxa"/>
    <origin xyz="0.135 -0.050 -0.005" rpy="0 0 -1.3089969389957472"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="2.0" velocity="100.0"/>
  </joint>

  <link name="R1_femur">
    <inertial>
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <mass value="0.040"/>
      <inertia ixx="2.0e-6" ixy="0" ixz="0" iyy="2.8e-5" iyz="0" izz="2.8e-5"/>
    </inertial>
    <visual>
      <origin xyz="0.045 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.010" length="0.09"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0.045 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.010" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="R1_lift" type="revolute">
    <parent link="R1_coxa"/>
    <child link="R1_femur"/>
    <origin xyz="0.015 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.39269908169872414" upper="0.39269908169872414" effort="2.0" velocity="100.0"/>
  </joint>

  <link name="R1_tibia">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0 -0.05625" rpy="0 0 0"/>
      <mass value="0.040"/>
      <inertia ixx="3.63e-5" ixy="0" ixz="0" iyy="3.63e-5" iyz="0" izz="1.36e-6"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.09"/></geometry>
      <material name="leg"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.010"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.09"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.010"/></geometry>
    </collision>
  </link>
  <joint name="R1_knee" type="revolute">
    <parent link="R1_femur"/>
    <child link="R1_tibia"/>
    <origin xyz="0.09 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="10.0" velocity="100.0"/>
  </joint>

  <!-- ================================================================================
       leg R2: right middle leg. Hip at (+0.000, -0.050, -0.005) on the thorax, leg frame
       yaw -90 deg (pointing rightward). In the leg frame x points
       outward along the leg, z up.
       ================================================================================ -->
  <link name="R2_coxa">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.010"/>
      <inertia ixx="5.76e-7" ixy="0" ixz="0" iyy="5.76e-7" iyz="0" izz="5.76e-7"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.012"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="R2_swing" type="revolute">
    <parent link="thorax"/>
    <child link="R2_coxa"/>
    <origin xyz="0.000 -0.050 -0.005" rpy="0 0 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="2.0" velocity="100.0"/>
  </joint>

  <link name="R2_femur">
    <inertial>
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <mass value="0.040"/>
      <inertia ixx="2.0e-6" ixy="0" ixz="0" iyy="2.8e-5" iyz="0" izz="2.8e-5"/>
    </inertial>
    <visual>
      <origin xyz="0.045 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.010" length="0.09"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0.045 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.010" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="R2_lift" type="revolute">
    <parent link="R2_coxa"/>
    <child link="R2_femur"/>
    <origin xyz="0.015 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.39269908169872414" upper="0.39269908169872414" effort="2.0" velocity="100.0"/>
  </joint>

  <link name="R2_tibia">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0 -0.05625" rpy="0 0 0"/>
      <mass value="0.040"/>
      <inertia ixx="3.63e-5" ixy="0" ixz="0" iyy="3.63e-5" iyz="0" izz="1.36e-6"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.09"/></geometry>
      <material name="leg"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.010"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.09"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.010"/></geometry>
    </collision>
  </link>
  <joint name="R2_knee" type="revolute">
    <parent link="R2_femur"/>
    <child link="R2_tibia"/>
    <origin xyz="0.09 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="10.0" velocity="100.0"/>
  </joint>

  <!-- ================================================================================
       leg R3: right rear leg. Hip at (-0.135, -0.050, -0.005) on the thorax, leg frame
       yaw -105 deg (pointing rightward, turned 15 deg backward (legSpreading pi/12)). In the leg frame x points
       outward along the leg, z up.
       ================================================================================ -->
  <link name="R3_coxa">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.010"/>
      <inertia ixx="5.76e-7" ixy="0" ixz="0" iyy="5.76e-7" iyz="0" izz="5.76e-7"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.012"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="R3_swing" type="revolute">
    <parent link="thorax"/>
    <child link="R3_coxa"/>
    <origin xyz="-0.135 -0.050 -0.005" rpy="0 0 -1.8325957145940461"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="2.0" velocity="100.0"/>
  </joint>

  <link name="R3_femur">
    <inertial>
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <mass value="0.040"/>
      <inertia ixx="2.0e-6" ixy="0" ixz="0" iyy="2.8e-5" iyz="0" izz="2.8e-5"/>
    </inertial>
    <visual>
      <origin xyz="0.045 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.010" length="0.09"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0.045 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.010" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="R3_lift" type="revolute">
    <parent link="R3_coxa"/>
    <child link="R3_femur"/>
    <origin xyz="0.015 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.39269908169872414" upper="0.39269908169872414" effort="2.0" velocity="100.0"/>
  </joint>

  <link name="R3_tibia">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0 -0.05625" rpy="0 0 0"/>
      <mass value="0.040"/>
      <inertia ixx="3.63e-5" ixy="0" ixz="0" iyy="3.63e-5" iyz="0" izz="1.36e-6"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.09"/></geometry>
      <material name="leg"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.010"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.09"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.010"/></geometry>
    </collision>
  </link>
  <joint name="R3_knee" type="revolute">
    <parent link="R3_femur"/>
    <child link="R3_tibia"/>
    <origin xyz="0.09 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="10.0" velocity="100.0"/>
  </joint>

</robot>
