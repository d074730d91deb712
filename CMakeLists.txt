cmake_minimum_required(VERSION 3.22)
project(hair4d VERSION 0.1.0 LANGUAGES CXX)

# hair4d: multi-view hair capture in motion. See README.md and docs/.

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(HAIR4D_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(HAIR4D_BUILD_TESTS "Build the GoogleTest suites" ON)
option(HAIR4D_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(HAIR4D_FUZZ "Build the libFuzzer targets in fuzz/ (clang; see scripts/fuzz.sh)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(HAIR4D_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(HAIR4D_FUZZ)
  # Coverage for libFuzzer in every library; the fuzz executables add -fsanitize=fuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d video)
find_package(Ceres REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel IOXML)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(flann REQUIRED CONFIG)  # flann::flann_cpp

include(cmake/Hair4dHelpers.cmake)

if(HAIR4D_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()
if(HAIR4D_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(core/util)
add_subdirectory(core/geometry)
add_subdirectory(core/io)
add_subdirectory(core/orientation)
add_subdirectory(core/stereo)
add_subdirectory(core/mesh)
add_subdirectory(core/eval)
add_subdirectory(core/masks)
add_subdirectory(core/calib)
add_subdirectory(temporal)
add_subdirectory(data/synth)
add_subdirectory(pipeline)
add_subdirectory(apps)
if(HAIR4D_BUILD_TESTS)
  add_subdirectory(tests)
endif()
add_subdirectory(fuzz)
