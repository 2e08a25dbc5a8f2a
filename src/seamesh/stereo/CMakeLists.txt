# Depth from stereo pairs: rectification, semi-global matching (OpenCV calib3d), guided upsampling.
seamesh_add_library(NAME stereo
  SRCS stereo_options.cc rectification.cc guided_upsample.cc subpixel_refine.cc block_subpixel.cc stereo_depth.cc
  DEPS seamesh_core)

seamesh_add_test(NAME stereo_test
  SRCS stereo_test.cc
  DEPS seamesh_stereo)
if(TARGET stereo_test)
  target_compile_definitions(stereo_test PRIVATE SEAMESH_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/testdata")
endif()
