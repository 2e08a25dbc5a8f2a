<!-- seamesh_node on a vehicle; remap the camera topics to the driver's:
       ROS_PACKAGE_PATH=build/ros roslaunch seamesh_node seamesh.launch settings:=$PWD/settings/tum_fr1.yaml out:=/data/dive42
     (the build makes build/ros/seamesh_node/ a package that roslaunch finds, without catkin). -->
<launch>
  <arg name="settings" default=""/>
  <arg name="out" default="seamesh_out"/>
  <arg name="enhance" default="physical"/>
  <arg name="rgb" default="/camera/color/image_raw"/>
  <arg name="depth" default="/camera/aligned_depth_to_color/image_raw"/>
  <arg name="camera_info" default="/camera/color/camera_info"/>
  <node name="seamesh" pkg="seamesh_node" type="seamesh_node" output="screen" required="true">
    <param name="settings" value="$(arg settings)"/>
    <param name="out" value="$(arg out)"/>
    <param name="enhance" value="$(arg enhance)"/>
    <remap from="rgb/image" to="$(arg rgb)"/>
    <remap from="depth/image" to="$(arg depth)"/>
    <remap from="rgb/camera_info" to="$(arg camera_info)"/>
  </node>
</launch>
