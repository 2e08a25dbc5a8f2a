seamesh_add_library(NAME eval
  SRCS ate.cc map_size.cc trajectory_noise.cc image_metrics.cc depth_error.cc
  DEPS seamesh_core seamesh_io nlohmann_json::nlohmann_json)

seamesh_add_test(NAME eval_test
  SRCS ate_test.cc map_size_test.cc trajectory_noise_test.cc image_metrics_test.cc depth_error_test.cc
  DEPS seamesh_eval)
