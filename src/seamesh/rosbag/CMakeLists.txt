# The ROS 1 layer: bag input (a Dataset registered with io's open_dataset)
# and the ROS message conversions shared with seamesh_node. Built only when
# ROS is found (cmake/seamesh_ros.cmake); the core libraries never see ROS.
seamesh_add_library(NAME rosbag
  SRCS ros_image.cc bag_dataset.cc test_bag.cc
  DEPS seamesh_io seamesh::ros_bag)

# Writes a TUM folder as a bag in TUM's bag topic layout (e2e tests, benchmark).
add_executable(seamesh_test_bag make_test_bag.cc)
target_link_libraries(seamesh_test_bag PRIVATE seamesh_rosbag spdlog::spdlog)
set_target_properties(seamesh_test_bag PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

seamesh_add_test(NAME rosbag_test
  SRCS bag_dataset_test.cc ros_image_test.cc
  DEPS seamesh_rosbag)
if(TARGET rosbag_test)  # not made with SEAMESH_BUILD_TESTS=OFF (the fuzz build)
  target_compile_definitions(rosbag_test PRIVATE SEAMESH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
