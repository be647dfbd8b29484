<!-- The whole loop with no hardware: the simulated robot and the autonomous node, the latter
     on the sim's clock. In a private namespace: scripts/netns-run.sh ros2 launch ... -->
<launch>
  <arg name="rung" default="rung" description="the rung executable (on PATH after make install)"/>
  <arg name="share" default="$(env RUNG_SHARE $(env HOME)/.local/share/rung)" description="the folder holding config/ and urdf/"/>
  <arg name="network" default="private" description="private: only in a namespace without a default route; robot: on the machine's network"/>
  <arg name="allow_unauthenticated" default="true" description="true: take motion commands (confirm, hook goals, the auto start) from any participant, without DDS Security; only on a network you trust"/>
  <arg name="seed" default="1" description="the sim's trial world"/>
  <executable cmd="$(var rung) node --mode sim --seed $(var seed) --network $(var network) --config-dir $(var share)/config --urdf $(var share)/urdf/rung_robot.urdf" output="screen" name="rung_sim"/>
  <executable cmd="$(var rung) node --mode auto --allow-unauthenticated=$(var allow_unauthenticated) --camera-topics realsense-legacy --network $(var network) --config-dir $(var share)/config --urdf $(var share)/urdf/rung_robot.urdf --ros-args -p use_sim_time:=true" output="screen" name="rung_auto"/>
</launch>
