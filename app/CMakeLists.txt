# The commands are a library (nbv_cli) so that tests can build nbv's command line and parse it
# without running a command (tests/app/test_option_ranges.cpp); the executable is main.cpp.
file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM app_srcs ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(nbv_cli STATIC ${app_srcs})
target_include_directories(nbv_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(nbv_cli PUBLIC nbv_pipeline nbv_study nbv_calib CLI11::CLI11 PRIVATE nbv_options)
# --bundle (app/bundle_args.cpp) when the bundle adjustment is built (cmake/ceres.cmake).
if(NBV_BUNDLE)
  target_link_libraries(nbv_cli PUBLIC nbv_bundle nbv_bundle_loop)
  target_compile_definitions(nbv_cli PRIVATE NBV_WITH_BUNDLE=1)
else()
  target_compile_definitions(nbv_cli PRIVATE NBV_WITH_BUNDLE=0)
endif()
# The data folder relative to the executable's own folder (../share/nbv), never an absolute path.
target_compile_definitions(nbv_cli PRIVATE NBV_DATA_RELDIR="${NBV_DATA_RELDIR}"
                                           NBV_VERSION="${PROJECT_VERSION}")
add_executable(nbv main.cpp)
target_link_libraries(nbv PRIVATE nbv_options nbv_cli)
# The commands parse options and call the library: -O1 in Release. CLI11's templates make -O3
# cost about a quarter more compile time in every command's file, for no run-time effect (the
# work is in the library); the README's first command builds these files.
target_compile_options(nbv_cli PRIVATE $<$<CONFIG:Release>:-O1>)
target_compile_options(nbv PRIVATE $<$<CONFIG:Release>:-O1>)
