# libFuzzer harnesses, one per parser (fuzz_<name>.cpp). With NBV_FUZZ=ON (clang; .ci/fuzz) each
# links libFuzzer and the libraries carry coverage instrumentation; otherwise each links
# standalone_main.cpp. Either way ctest replays the seed corpus (corpus/<name>/, plus files of
# data/) and the regression inputs (reproducers of fixed findings, in the same folders).
file(GLOB fuzz_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(NBV_FUZZ_SEEDS_rig ${NBV_DATA_DIR}/scenes)
set(NBV_FUZZ_SEEDS_scene ${NBV_DATA_DIR}/scenes)
set(NBV_FUZZ_SEEDS_yaml ${NBV_DATA_DIR}/scenes)
foreach(src ${fuzz_srcs})
  get_filename_component(name ${src} NAME_WE)
  string(REPLACE "fuzz_" "" short ${name})
  if(NBV_FUZZ)
    add_executable(${name} ${src})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set(replay_args -runs=0)
  else()
    add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/standalone_main.cpp)
    set(replay_args)
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE nbv_options nbv_io)
  # The merge readers of simulate --merge and study --merge and the JSON readers (issue 32).
  if(short MATCHES "^(point_slice|rendered_slice|study_json)$")
    target_link_libraries(${name} PRIVATE nbv_study)
  endif()
  add_test(NAME Fuzz.${short}.SeedsAndRegressions
           COMMAND ${name} ${replay_args} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${short}
                   ${NBV_FUZZ_SEEDS_${short}})
  set_tests_properties(Fuzz.${short}.SeedsAndRegressions PROPERTIES TIMEOUT 120)
endforeach()
