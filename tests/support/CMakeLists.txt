# nbv_test_support: what the test programs share and the library does not ship: scratch folders,
# running the built nbv, and test data generators (an unrectified stereo model and the inverse
# warp of its rectification, ASL copies of nbv-layout sequences).
add_library(nbv_test_support STATIC nbv_test/temp_dir.cpp nbv_test/rectify_support.cpp
                                    nbv_test/asl_copy.cpp)
target_include_directories(nbv_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(nbv_test_support PUBLIC nbv_io GTest::gtest PRIVATE nbv_options)
if(NBV_BUILD_APP)
  target_sources(nbv_test_support PRIVATE nbv_test/run_nbv.cpp)
  target_compile_definitions(nbv_test_support PRIVATE NBV_BINARY="$<TARGET_FILE:nbv>")
endif()
