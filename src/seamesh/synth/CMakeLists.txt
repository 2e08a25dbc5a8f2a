# synth: synthetic underwater RGB-D sequences with exact ground truth, rendered
# with seamesh's rasteriser; degraded by the water library when it is built.
set(SYNTH_DEPS seamesh_core seamesh_io seamesh_render)
if(TARGET seamesh_water)
  list(APPEND SYNTH_DEPS seamesh_water)
endif()
seamesh_add_library(NAME synth
  SRCS synth_options.cc camera_path.cc seabed.cc props.cc scene.cc sequence.cc
  DEPS ${SYNTH_DEPS})
if(TARGET seamesh_water)
  target_compile_definitions(seamesh_synth PUBLIC SEAMESH_HAVE_WATER=1)
endif()

seamesh_add_test(NAME synth_test
  SRCS synth_options_test.cc camera_path_test.cc scene_test.cc sequence_test.cc
  DEPS seamesh_synth seamesh_io)

seamesh_add_benchmark(NAME synth_bench
  SRCS synth_bench.cc
  DEPS seamesh_synth)
