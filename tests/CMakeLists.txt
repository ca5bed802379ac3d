find_package(GTest REQUIRED)
include(GoogleTest)

set(NBV_TEST_LIBS_core nbv_core nbv_point_study)
set(NBV_TEST_LIBS_io nbv_io)
set(NBV_TEST_LIBS_viz nbv_viz)
set(NBV_TEST_LIBS_render nbv_render nbv_detect nbv_io PkgConfig::APRILTAG)
set(NBV_TEST_LIBS_detect nbv_detect nbv_render PkgConfig::APRILTAG)
set(NBV_TEST_LIBS_calib nbv_calib nbv_detect PkgConfig::APRILTAG)
# app: nbv's command line itself (nbv_cli), built and parsed in-process, besides the executable.
set(NBV_TEST_LIBS_app nbv_cli nbv_pipeline nbv_study nbv_calib)
# bundle: the bundle adjustment (an optional component: left out without Ceres) and, end to
# end, run and replay --bundle.
set(NBV_TEST_LIBS_bundle nbv_bundle nbv_pipeline)

if(NBV_BUILD_IO)
  add_subdirectory(support)
endif()

# One test program per folder of tests/ (core, render, detect, pipeline, calib, app).
file(GLOB test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${test_dirs})
  if(IS_DIRECTORY ${dir})
    get_filename_component(group ${dir} NAME)
    # consumer/ is a separate project built against the installed package (.ci/consumer),
    # support/ the nbv_test_support library the groups link (above); a
    # group whose modules are not built (NBV_BUILD_IO/RENDER/APP OFF) is left out.
    if(group MATCHES "^(consumer|support)$" OR (NOT group STREQUAL "core" AND NOT NBV_BUILD_IO)
       OR (NOT group MATCHES "^(core|io|viz)$" AND NOT NBV_BUILD_APP)
       OR (group STREQUAL "bundle" AND NOT NBV_BUNDLE))
      continue()
    endif()
    file(GLOB group_srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
    if(group STREQUAL "fuzz")
      add_subdirectory(fuzz)
    elseif(group STREQUAL "bench")
      if(NBV_BUILD_BENCHMARKS)
        find_package(benchmark REQUIRED)
        foreach(src ${group_srcs})
          get_filename_component(bench ${src} NAME_WE)
          add_executable(${bench} ${src})
          target_link_libraries(${bench} PRIVATE nbv_options nbv_pipeline nbv_study nbv_calib
                                benchmark::benchmark)
          target_compile_definitions(${bench} PRIVATE NBV_DATA_DIR="${NBV_DATA_DIR}")
        endforeach()
      endif()
    elseif(group_srcs)
      # Each group links only the modules it tests, so one module's tests build without the rest.
      set(libs ${NBV_TEST_LIBS_${group}})
      if(NOT libs)
        set(libs nbv_pipeline nbv_study nbv_calib)
      endif()
      add_executable(test_${group} ${group_srcs})
      target_include_directories(test_${group} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
      target_link_libraries(test_${group} PRIVATE nbv_options ${libs} GTest::gtest GTest::gtest_main)
      if(NOT group STREQUAL "core")
        target_link_libraries(test_${group} PRIVATE nbv_test_support)
      endif()
      target_compile_definitions(test_${group} PRIVATE NBV_DATA_DIR="${NBV_DATA_DIR}")
      if(group MATCHES "^(app|pipeline|calib|study|bundle)$")
        # End-to-end tests run the built executable.
        target_compile_definitions(test_${group} PRIVATE NBV_BINARY="$<TARGET_FILE:nbv>")
        add_dependencies(test_${group} nbv)
      endif()
      if(group STREQUAL "study")
        # Long closed-loop studies: run by the Release pass of CI (ctest -L long), left out of
        # the sanitizer pass (ctest -LE long), which covers the same code with shorter runs.
        gtest_discover_tests(test_${group} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1200 LABELS long)
      else()
        gtest_discover_tests(test_${group} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
      endif()
    endif()
  endif()
endforeach()
