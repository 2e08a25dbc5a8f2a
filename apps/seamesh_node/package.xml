<?xml version="1.0"?>
<!-- Lets roslaunch find seamesh_node without catkin: the build puts this file,
     seamesh.launch and a link to the binary in build/ros/seamesh_node/
     (ROS_PACKAGE_PATH=build/ros roslaunch seamesh_node seamesh.launch). -->
<package format="2">
  <name>seamesh_node</name>
  <version>0.1.0</version>
  <description>Real-time textured mesh maps of underwater scenes from RGB-D: the seamesh pipeline as a ROS 1 node.</description>
  <maintainer email="seamesh@example.org">seamesh</maintainer>
  <license>Proprietary</license>
</package>
