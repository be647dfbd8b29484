<?xml version="1.0"?>
<!-- Test arm: the Manipulator-H with joint6 moved 20 mm up, so axes 4, 5 and 6 do not meet:
     not a spherical wrist. The closed-form IK must decline; the iterative solver must work. -->
<robot name="offset_wrist_arm">
  <link name="base"/>
  <link name="l1"/>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.126" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.356194490192345" upper="2.356194490192345" effort="10" velocity="6.5"/></joint>
  <link name="l2"/>
  <joint name="joint2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0.069 0.033" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="10" velocity="6.5"/></joint>
  <link name="l3"/>
  <joint name="joint3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.030 -0.0115 0.264" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="10" velocity="6.5"/></joint>
  <link name="l4"/>
  <joint name="joint4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0.195 -0.0575 0.030" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-1.8849555921538759" upper="1.8849555921538759" effort="10" velocity="6.5"/></joint>
  <link name="l5"/>
  <joint name="joint5" type="revolute"><parent link="l4"/><child link="l5"/><origin xyz="0.063 0.045 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="10" velocity="6.5"/></joint>
  <link name="l6"/>
  <joint name="joint6" type="revolute"><parent link="l5"/><child link="l6"/><origin xyz="0.123 -0.045 0.02" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-2.827433388230814" upper="2.827433388230814" effort="10" velocity="6.5"/></joint>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed"><parent link="l6"/><child link="tool"/><origin xyz="0.06 0 0" rpy="0 0 0"/></joint>
</robot>
