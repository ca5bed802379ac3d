cmake_minimum_required(VERSION 3.18)
project(nbv VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(CMakeDependentOption)
include(GNUInstallDirs)

option(NBV_WERROR "Treat compiler warnings as errors" ON)
option(NBV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(NBV_BUILD_TESTS "Build the GoogleTest suites" ON)
option(NBV_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
# What to build. nbv_core (Eigen only) is always built; each option needs the one before it:
#   NBV_BUILD_IO      nbv_io, nbv_viz                          + OpenCV, nlohmann-json
#   NBV_BUILD_RENDER  nbv_render, nbv_detect, nbv_pipeline, nbv_calib  + OSMesa, AprilTag
#   NBV_BUILD_APP     the nbv executable                       + CLI11
option(NBV_BUILD_IO "Build nbv_io and nbv_viz (needs OpenCV, nlohmann-json)" ON)
cmake_dependent_option(NBV_BUILD_RENDER
                       "Build nbv_render, nbv_detect, nbv_pipeline, nbv_calib (needs OSMesa, AprilTag)"
                       ON "NBV_BUILD_IO" OFF)
cmake_dependent_option(NBV_BUILD_APP "Build the nbv executable (needs CLI11)" ON "NBV_BUILD_RENDER"
                       OFF)
option(NBV_FUZZ "Build tests/fuzz with libFuzzer (clang only; see .ci/fuzz)" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Warnings and sanitizers apply to every target of this project through one interface target
# (linked as $<BUILD_INTERFACE:...>, so it is never part of the installed package).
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
find_package(Threads REQUIRED)
if(NBV_BUILD_IO)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(yaml-cpp REQUIRED)
endif()
# ROS 1 bags (nbv replay RUN.bag) with Debian's rosbag_storage and message headers, without a ROS
# install: on when they are found (cmake/rosbag.cmake), off (and said) otherwise.
if(NBV_BUILD_IO)
  include(cmake/rosbag.cmake)
endif()
include(cmake/ceres.cmake)
if(NBV_BUILD_RENDER)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
  pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
endif()
if(NBV_BUILD_APP)
  find_package(CLI11 CONFIG REQUIRED)
endif()

# Data shipped with the sources (scenes). Tests read it from here. The executable finds it as
# $NBV_DATA or at NBV_DATA_RELDIR from its own folder (no absolute path is compiled in): installed,
# <prefix>/share/nbv; in the build tree, a link to the source tree's data/ at the same place.
set(NBV_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")
file(RELATIVE_PATH NBV_DATA_RELDIR /root/${CMAKE_INSTALL_BINDIR} /root/${CMAKE_INSTALL_DATADIR}/nbv)
get_filename_component(nbv_build_data ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${NBV_DATA_RELDIR} ABSOLUTE)
get_filename_component(nbv_build_data_parent ${nbv_build_data} DIRECTORY)
file(MAKE_DIRECTORY ${nbv_build_data_parent})
file(CREATE_LINK ${NBV_DATA_DIR} ${nbv_build_data} SYMBOLIC COPY_ON_ERROR)

include(lib/python/python.cmake)

add_subdirectory(lib)
if(NBV_BUILD_RENDER)
  add_subdirectory(calib)
endif()
if(NBV_BUILD_APP)
  add_subdirectory(app)
endif()
if(NBV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(NBV_PYTHON)
  add_subdirectory(lib/python)  # the module and its tests (after enable_testing)
endif()

include(lib/install.cmake)
