# The experiment drivers: whole stages on real data, each a program with its
# own command line (CLI11) that prints one table of medians. Kernel
# benchmarks (Google Benchmark) stay beside their code. All go to build/bench/.
function(seamesh_add_driver name)
  cmake_parse_arguments(A "" "" "DEPS" ${ARGN})
  foreach(dep ${A_DEPS})
    if(NOT TARGET ${dep})
      message(STATUS "bench: ${name} not built, it needs ${dep} (SEAMESH_STAGES)")
      return()
    endif()
  endforeach()
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${A_DEPS} CLI11::CLI11 fmt::fmt)
  target_compile_definitions(${name} PRIVATE
    SEAMESH_BENCH_DATA_DIR="${SEAMESH_SHARED_DATA_DIR}"
    SEAMESH_BENCH_MODELS_DIR="${SEAMESH_SHARED_MODELS_DIR}"
    SEAMESH_SETTINGS_DIR="${CMAKE_SOURCE_DIR}/settings")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endfunction()

seamesh_add_driver(mapping_bench DEPS seamesh_mapping seamesh_pipeline)
seamesh_add_driver(merge_bench DEPS seamesh_mapping)
seamesh_add_driver(tracking_bench DEPS seamesh_tracking seamesh_io seamesh_eval)
seamesh_add_driver(water_bench DEPS seamesh_water seamesh_io seamesh_eval seamesh_pipeline)
if(TARGET seamesh_rosbag)
  seamesh_add_driver(bag_read_bench DEPS seamesh_rosbag)
endif()
seamesh_add_driver(stereo_bench DEPS seamesh_stereo seamesh_io seamesh_eval)
seamesh_add_driver(place_recognition_bench DEPS seamesh_tracking seamesh_io)
