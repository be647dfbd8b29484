<!-- The autonomous hook on a robot: rung node in auto mode. The stack's files come from the
     install folder (`make install`: $(share)/config, $(share)/urdf). The node is not an ament
     package: it runs as an executable, its settings on its command line. -->
<launch>
  <arg name="camera" default="realsense" description="whose topic names the camera driver uses: realsense (realsense-ros 4.54+, /camera/camera/...), realsense-legacy (/camera/color/...) or openni2 (/camera/rgb/...)"/>
  <arg name="rung" default="rung" description="the rung executable (on PATH after make install)"/>
  <arg name="share" default="$(env RUNG_SHARE $(env HOME)/.local/share/rung)" description="the folder holding config/ and urdf/ (make install puts them there)"/>
  <arg name="network" default="robot" description="robot: DDS on the robot's network; private: refuse a namespace with a default route"/>
  <arg name="allow_unauthenticated" default="false" description="true: take motion commands (confirm, hook goals, the auto start) from any participant, without DDS Security; only on a network you trust"/>
  <arg name="namespace" default="/" description="the node's namespace (its relative topic names live in it)"/>
  <arg name="use_sim_time" default="false" description="follow /clock (with the simulated robot)"/>
  <executable cmd="$(var rung) node --mode auto --allow-unauthenticated=$(var allow_unauthenticated) --camera-topics $(var camera) --network $(var network) --config-dir $(var share)/config --urdf $(var share)/urdf/rung_robot.urdf --ros-args -r __ns:=$(var namespace) -p use_sim_time:=$(var use_sim_time)" output="screen" name="rung_auto"/>
</launch>
