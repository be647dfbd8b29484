<!-- `rung node` in assist mode. Camera topics of the RealSense driver (camera:=realsense, the
     default) or of OpenNI2 (camera:=openni2). The node is not an ament package: it runs as an
     executable, its topic remaps passed on its command line. -->
<launch>
  <arg name="camera" default="realsense" description="realsense or openni2: whose topic names to use"/>
  <arg name="rung" default="rung" description="the rung executable"/>
  <arg name="seed" default="1" description="the sim's trial world (sim mode)"/>
  <group if="$(eval '$(var camera)' == 'realsense')">
    <executable cmd="$(var rung) node --mode assist --seed $(var seed)" output="screen" name="rung_assist"/>
  </group>
  <group if="$(eval '$(var camera)' == 'openni2')">
    <executable cmd="$(var rung) node --mode assist --seed $(var seed) --remap /camera/color/image_raw:=/camera/rgb/image_raw --remap /camera/aligned_depth_to_color/image_raw:=/camera/depth_registered/image_raw --remap /camera/color/camera_info:=/camera/rgb/camera_info" output="screen" name="rung_assist"/>
  </group>
</launch>
