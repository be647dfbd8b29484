<!-- The simulated robot of the trials on the robot's topics: rung node in sim mode, the trial
     world of rung trials with the same seed and a count of 1. It publishes /clock, /tf, /tf_static,
     /odom, /joint_states and the camera, and serves the arm's FollowJointTrajectory action. -->
<launch>
  <arg name="rung" default="rung" description="the rung executable (on PATH after make install)"/>
  <arg name="share" default="$(env RUNG_SHARE $(env HOME)/.local/share/rung)" description="the folder holding config/ and urdf/"/>
  <arg name="network" default="private" description="private: only in a namespace without a default route (scripts/netns-run.sh); robot: on the machine's network"/>
  <arg name="seed" default="1" description="the sim's trial world"/>
  <executable cmd="$(var rung) node --mode sim --seed $(var seed) --network $(var network) --config-dir $(var share)/config --urdf $(var share)/urdf/rung_robot.urdf" output="screen" name="rung_sim"/>
</launch>
