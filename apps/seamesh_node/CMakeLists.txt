# seamesh_node: the pipeline as a ROS 1 node (built with ROS, see cmake/seamesh_ros.cmake).
add_executable(seamesh_node seamesh_node.cc)
target_link_libraries(seamesh_node PRIVATE seamesh_pipeline seamesh_rosbag seamesh::ros_node spdlog::spdlog)
set_target_properties(seamesh_node PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# build/ros/seamesh_node/: a package roslaunch finds through ROS_PACKAGE_PATH=build/ros.
set(SEAMESH_ROS_PKG ${CMAKE_BINARY_DIR}/ros/seamesh_node)
configure_file(package.xml ${SEAMESH_ROS_PKG}/package.xml COPYONLY)
configure_file(seamesh.launch ${SEAMESH_ROS_PKG}/seamesh.launch COPYONLY)
add_custom_command(TARGET seamesh_node POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E create_symlink $<TARGET_FILE:seamesh_node> ${SEAMESH_ROS_PKG}/seamesh_node)
