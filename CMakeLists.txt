cmake_minimum_required(VERSION 3.18)
project(nbv VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(NBV_WERROR "Treat compiler warnings as errors" ON)
option(NBV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(NBV_BUILD_TESTS "Build the GoogleTest suites" ON)
option(NBV_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(NBV_FUZZ "Build tests/fuzz with libFuzzer (clang only; see .ci/fuzz)" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Warnings and sanitizers apply to every target of this project through one interface target.
add_library(nbv_options INTERFACE)
target_compile_options(nbv_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                             -Wno-sign-conversion)
if(NBV_WERROR)
  target_compile_options(nbv_options INTERFACE -Werror)
endif()
if(NBV_SANITIZE)
  target_compile_options(nbv_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                               -fno-sanitize-recover=undefined)
  target_link_options(nbv_options INTERFACE -fsanitize=address,undefined)
endif()

if(NBV_FUZZ)
  # Coverage instrumentation for libFuzzer in every target; the harnesses link the fuzzer itself.
  target_compile_options(nbv_options INTERFACE -fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

# Data shipped with the sources (scenes, default rig); the app falls back to it when run from a
# build tree, and tests read it from here.
set(NBV_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

add_subdirectory(lib)
add_subdirectory(calib)
add_subdirectory(app)
if(NBV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
