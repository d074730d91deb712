# Two helpers declare every target: one per library folder, one per test file.
# Arguments are explicit; nothing is read from hidden variables.

# hair4d_add_library(NAME hair4d_io SRCS a.cc b.cc PUBLIC_DEPS ... PRIVATE_DEPS ...)
function(hair4d_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${ARG_NAME} STATIC ${ARG_SRCS})
  target_include_directories(${ARG_NAME} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${ARG_NAME} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

# hair4d_add_test(NAME io_rig_json_test SRCS rig_json_test.cc DEPS hair4d_io)
# Each test binary is registered with CTest test by test (gtest_discover_tests).
function(hair4d_add_test)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SRCS})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} hair4d_test_support GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${ARG_NAME} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "HAIR4D_BINARY=$<TARGET_FILE:hair4d>")
endfunction()

# hair4d_add_benchmark(NAME synth_render_bench SRCS render_bench.cc DEPS hair4d_synth)
function(hair4d_add_benchmark)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SRCS})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} benchmark::benchmark)
endfunction()
