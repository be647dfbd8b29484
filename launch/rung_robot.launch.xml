<!-- The stack on the real robot: robot_state_publisher publishes the URDF's frames (base_link
     up to the camera's optical frame: start the camera driver with publish_tf:=false, or its
     own TF gives those frames a second parent), the base driver odom -> base_link, the arm's
     ros2_control JointTrajectoryController the FollowJointTrajectory action, and the rung node
     runs in `mode` (auto or assist). -->
<launch>
  <arg name="mode" default="assist" description="assist (an operator picks the rung and confirms) or auto"/>
  <arg name="allow_unauthenticated" default="false" description="true: take motion commands (confirm, hook goals, the auto start) from any participant, without DDS Security; only on a network you trust"/>
  <arg name="camera" default="realsense" description="realsense, realsense-legacy or openni2: whose topic names the driver uses"/>
  <arg name="rung" default="rung" description="the rung executable (on PATH after make install)"/>
  <arg name="share" default="$(env RUNG_SHARE $(env HOME)/.local/share/rung)" description="the folder holding config/ and urdf/"/>
  <arg name="namespace" default="/" description="the rung node's namespace"/>
  <executable cmd="ros2 run robot_state_publisher robot_state_publisher $(var share)/urdf/rung_robot.urdf" output="screen" name="robot_state_publisher"/>
  <executable cmd="$(var rung) node --mode $(var mode) --allow-unauthenticated=$(var allow_unauthenticated) --camera-topics $(var camera) --network robot --config-dir $(var share)/config --urdf $(var share)/urdf/rung_robot.urdf --ros-args -r __ns:=$(var namespace)" output="screen" name="rung_node"/>
</launch>
