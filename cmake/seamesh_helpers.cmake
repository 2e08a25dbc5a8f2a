# seamesh_add_library(NAME <stage> SRCS ... DEPS ... [PRIVATE_DEPS ...])
# Creates target seamesh_<stage> with include root src/.
function(seamesh_add_library)
  cmake_parse_arguments(A "" "NAME" "SRCS;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(seamesh_${A_NAME} STATIC ${A_SRCS})
  target_include_directories(seamesh_${A_NAME} PUBLIC ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(seamesh_${A_NAME} PUBLIC ${A_DEPS} PRIVATE ${A_PRIVATE_DEPS})
  target_compile_definitions(seamesh_${A_NAME} PRIVATE
    SEAMESH_SHARED_DATA_DIR="${SEAMESH_SHARED_DATA_DIR}"
    SEAMESH_SHARED_MODELS_DIR="${SEAMESH_SHARED_MODELS_DIR}")
endfunction()

# seamesh_add_test(NAME <name> SRCS ... DEPS ...)
# A GoogleTest executable registered with CTest. Tests find real data via seamesh/core/testing.h.
function(seamesh_add_test)
  if(NOT SEAMESH_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(A "" "NAME" "SRCS;DEPS" ${ARGN})
  add_executable(${A_NAME} ${A_SRCS})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} seamesh_testing GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${A_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "SEAMESH_TEST=1")
endfunction()

# seamesh_add_benchmark(NAME <name> SRCS ... DEPS ...): a program that prints medians, never a test.
function(seamesh_add_benchmark)
  if(NOT SEAMESH_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(A "" "NAME" "SRCS;DEPS" ${ARGN})
  add_executable(${A_NAME} ${A_SRCS})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} benchmark::benchmark)
  set_target_properties(${A_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endfunction()
