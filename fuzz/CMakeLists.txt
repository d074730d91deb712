# Fuzz targets (docs/FUZZING.md). Each target is one LLVMFuzzerTestOneInput.
# - HAIR4D_FUZZ=ON (clang, scripts/fuzz.sh): libFuzzer executables <name>_fuzzer;
#   the whole build is instrumented with -fsanitize=fuzzer-no-link,address,undefined.
# - Otherwise: <name>_replay, the same entry point with a plain main() that replays
#   the committed seed corpus fuzz/corpus/<name>/ (and fuzz/regressions/<name>/),
#   registered as the ctest fuzz_<name>_corpus, so the targets build and pass in
#   every normal build.

add_library(hair4d_fuzz_support STATIC fuzz_support.cc)
target_include_directories(hair4d_fuzz_support PUBLIC ${PROJECT_SOURCE_DIR})

# hair4d_add_fuzz_target(NAME rig_json SRCS rig_json_fuzzer.cc DEPS hair4d_io)
function(hair4d_add_fuzz_target)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS" ${ARGN})
  if(HAIR4D_FUZZ)
    add_executable(${ARG_NAME}_fuzzer ${ARG_SRCS})
    target_link_libraries(${ARG_NAME}_fuzzer PRIVATE ${ARG_DEPS} hair4d_fuzz_support)
    target_link_options(${ARG_NAME}_fuzzer PRIVATE -fsanitize=fuzzer)
  elseif(HAIR4D_BUILD_TESTS)
    add_executable(${ARG_NAME}_replay ${ARG_SRCS} replay_main.cc)
    target_link_libraries(${ARG_NAME}_replay PRIVATE ${ARG_DEPS} hair4d_fuzz_support)
    # fuzz/regressions/<name>/: inputs of bugs found by fuzzing, too large to seed
    # the fuzzer with (they would raise libFuzzer's input size limit).
    set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${ARG_NAME})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${ARG_NAME})
      list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${ARG_NAME})
    endif()
    add_test(NAME fuzz_${ARG_NAME}_corpus COMMAND ${ARG_NAME}_replay ${inputs})
  endif()
endfunction()

hair4d_add_fuzz_target(NAME rig_json SRCS rig_json_fuzzer.cc DEPS hair4d_io)
hair4d_add_fuzz_target(NAME image_decode SRCS image_decode_fuzzer.cc DEPS hair4d_io)
hair4d_add_fuzz_target(NAME capture SRCS capture_fuzzer.cc DEPS hair4d_io)
hair4d_add_fuzz_target(NAME timestamps SRCS timestamps_fuzzer.cc DEPS hair4d_io)
