seamesh_add_library(NAME io
  SRCS text_table.cc trajectory_io.cc association.cc depth_image.cc dataset.cc tum_layout.cc flsea_layout.cc
       stereo_layout.cc
  DEPS seamesh_core)

seamesh_add_test(NAME io_test
  SRCS trajectory_io_test.cc association_test.cc dataset_test.cc stereo_layout_test.cc
  DEPS seamesh_io)
