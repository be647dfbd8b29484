<?xml version="1.0"?>
<!--
  rung_robot: T-frog iCart-mini differential base + ROBOTIS Manipulator-H + claw + Xtion mast.
  Dimensions: ../shared/FACTS.md. SI units (m, rad). Frames REP-103 (x forward, y left, z up)
  and REP-105 (base_footprint on the floor under base_link).

  - base_link lies on the floor between the drive wheels; the body box centre is 0.10 m above it.
  - The arm's base (link1, ROBOTIS naming: joint i moves link i+1) is mounted on top of the body,
    0.15 m ahead of the axle.
  - The claw is a C-shaped fork fixed on the flange (link7): a 10 mm throat-bottom plate and two
    10 mm tines, 100 mm deep, 57 mm apart (inner faces), separated along the flange z axis.
    claw_tcp is at the throat's centre: midway between the tines and midway along the depth,
    x along the insertion direction (joint6 axis), z toward the upper tine.
  - The Xtion sits on a mast at the rear of the body, its origin 1.00 m above the floor, pitched
    down by 0.2 rad (11.5 deg). camera_color_optical_frame: z forward, x right, y down.
  - Collision geometry: primitives bounding each link; visual geometry the same primitives.
  - Arm joint efforts are the Dynamixel Pro ratings (H54-200, H54-100, H42-20); the planner uses
    only the position and velocity limits.
-->
<robot name="rung_robot">
  <material name="grey"><color rgba="0.6 0.6 0.6 1.0"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.2 1.0"/></material>
  <material name="white"><color rgba="0.9 0.9 0.9 1.0"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1.0"/></material>

  <!-- ============ iCart-mini differential base ============ -->
  <link name="base_footprint"/>

  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><box size="0.485 0.43 0.15"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><box size="0.485 0.43 0.15"/></geometry>
    </collision>
  </link>

  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel_link"/>
    <origin xyz="0 0.15 0.0725" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="left_wheel_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0725" length="0.03"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0725" length="0.03"/></geometry>
    </collision>
  </link>

  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel_link"/>
    <origin xyz="0 -0.15 0.0725" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="right_wheel_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0725" length="0.03"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0725" length="0.03"/></geometry>
    </collision>
  </link>

  <joint name="front_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="front_caster_link"/>
    <origin xyz="0.175 0 0.046" rpy="0 0 0"/>
  </joint>

  <link name="front_caster_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.046" length="0.03"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.046" length="0.03"/></geometry>
    </collision>
  </link>

  <joint name="rear_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="rear_caster_link"/>
    <origin xyz="-0.175 0 0.046" rpy="0 0 0"/>
  </joint>

  <link name="rear_caster_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.046" length="0.03"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.046" length="0.03"/></geometry>
    </collision>
  </link>

  <!-- ============ Camera mast and Xtion ============ -->
  <joint name="mast_joint" type="fixed">
    <parent link="base_link"/>
    <child link="mast_link"/>
    <origin xyz="-0.15 0 0.175" rpy="0 0 0"/>
  </joint>

  <link name="mast_link">
    <visual>
      <origin xyz="0 0 0.40" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.80"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.40" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.80"/></geometry>
    </collision>
  </link>

  <joint name="camera_joint" type="fixed">
    <parent link="mast_link"/>
    <child link="camera_link"/>
    <origin xyz="0.02 0 0.825" rpy="0 0.2 0"/>
  </joint>

  <link name="camera_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.18 0.05"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.18 0.05"/></geometry>
    </collision>
  </link>

  <joint name="camera_color_optical_joint" type="fixed">
    <parent link="camera_link"/>
    <child link="camera_color_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>

  <link name="camera_color_optical_frame"/>

  <!-- ============ ROBOTIS Manipulator-H ============ -->
  <joint name="arm_mount_joint" type="fixed">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.15 0 0.175" rpy="0 0 0"/>
  </joint>

  <link name="link1">
    <visual>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
    </collision>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.126" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.356194490192345" upper="2.356194490192345" effort="44.7" velocity="6.5"/>
  </joint>

  <link name="link2">
    <visual>
      <origin xyz="0 0.035 0.02" rpy="0 0 0"/>
      <geometry><box size="0.06 0.13 0.07"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0.035 0.02" rpy="0 0 0"/>
      <geometry><box size="0.06 0.13 0.07"/></geometry>
    </collision>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0.069 0.033" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="44.7" velocity="6.5"/>
  </joint>

  <link name="link3">
    <visual>
      <origin xyz="0.015 -0.006 0.13" rpy="0 0 0"/>
      <geometry><box size="0.09 0.07 0.32"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.015 -0.006 0.13" rpy="0 0 0"/>
      <geometry><box size="0.09 0.07 0.32"/></geometry>
    </collision>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.030 -0.0115 0.264" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="24.8" velocity="6.5"/>
  </joint>

  <link name="link4">
    <visual>
      <origin xyz="0.085 -0.02875 0.015" rpy="0 0 0"/>
      <geometry><box size="0.23 0.1175 0.09"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.085 -0.02875 0.015" rpy="0 0 0"/>
      <geometry><box size="0.23 0.1175 0.09"/></geometry>
    </collision>
  </link>

  <joint name="joint4" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0.195 -0.0575 0.030" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.8849555921538759" upper="1.8849555921538759" effort="24.8" velocity="6.5"/>
  </joint>

  <link name="link5">
    <visual>
      <origin xyz="0.0425 0.0225 0" rpy="0 0 0"/>
      <geometry><box size="0.095 0.105 0.06"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.0425 0.0225 0" rpy="0 0 0"/>
      <geometry><box size="0.095 0.105 0.06"/></geometry>
    </collision>
  </link>

  <joint name="joint5" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.063 0.045 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="5.1" velocity="6.5"/>
  </joint>

  <link name="link6">
    <visual>
      <origin xyz="0.035 -0.0225 0" rpy="0 0 0"/>
      <geometry><box size="0.13 0.105 0.06"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.035 -0.0225 0" rpy="0 0 0"/>
      <geometry><box size="0.13 0.105 0.06"/></geometry>
    </collision>
  </link>

  <joint name="joint6" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0.123 -0.045 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.827433388230814" upper="2.827433388230814" effort="5.1" velocity="6.5"/>
  </joint>

  <!-- link7: the flange; its origin is the flange face on the joint6 axis. -->
  <link name="link7">
    <visual>
      <origin xyz="-0.01 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.02"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-0.01 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.02"/></geometry>
    </collision>
  </link>

  <!-- ============ Claw ============ -->
  <joint name="claw_joint" type="fixed">
    <parent link="link7"/>
    <child link="claw_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="claw_link">
    <!-- throat bottom: 10 mm plate on the flange, as tall as the fork (57 + 2 x 10 mm) -->
    <visual name="throat_bottom">
      <origin xyz="0.005 0 0" rpy="0 0 0"/>
      <geometry><box size="0.01 0.04 0.077"/></geometry>
      <material name="orange"/>
    </visual>
    <!-- upper tine: 100 mm deep, 10 mm thick, inner face 28.5 mm above the centre line -->
    <visual name="upper_tine">
      <origin xyz="0.06 0 0.0335" rpy="0 0 0"/>
      <geometry><box size="0.10 0.04 0.01"/></geometry>
      <material name="orange"/>
    </visual>
    <visual name="lower_tine">
      <origin xyz="0.06 0 -0.0335" rpy="0 0 0"/>
      <geometry><box size="0.10 0.04 0.01"/></geometry>
      <material name="orange"/>
    </visual>
    <collision name="throat_bottom">
      <origin xyz="0.005 0 0" rpy="0 0 0"/>
      <geometry><box size="0.01 0.04 0.077"/></geometry>
    </collision>
    <collision name="upper_tine">
      <origin xyz="0.06 0 0.0335" rpy="0 0 0"/>
      <geometry><box size="0.10 0.04 0.01"/></geometry>
    </collision>
    <collision name="lower_tine">
      <origin xyz="0.06 0 -0.0335" rpy="0 0 0"/>
      <geometry><box size="0.10 0.04 0.01"/></geometry>
    </collision>
  </link>

  <joint name="claw_tcp_joint" type="fixed">
    <parent link="claw_link"/>
    <child link="claw_tcp"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
  </joint>

  <link name="claw_tcp"/>
</robot>
