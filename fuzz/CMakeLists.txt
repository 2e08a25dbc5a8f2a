# libFuzzer harnesses for the readers (fuzz/README.md). Configured only with
# -DSEAMESH_BUILD_FUZZERS=ON and clang (tests/sanitizers/fuzz.sh does both);
# the stages they link are then built with ASan and UBSan as well.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SEAMESH_BUILD_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
endif()
function(seamesh_add_fuzzer name)
  cmake_parse_arguments(A "" "" "DEPS" ${ARGN})
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${A_DEPS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endfunction()
seamesh_add_fuzzer(fuzz_settings DEPS seamesh_core)
seamesh_add_fuzzer(fuzz_trajectory DEPS seamesh_io)
seamesh_add_fuzzer(fuzz_lists DEPS seamesh_io)
if(TARGET seamesh_mapping)
  seamesh_add_fuzzer(fuzz_mesh DEPS seamesh_mapping)
endif()
