file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(nbv ${app_srcs})
target_link_libraries(nbv PRIVATE nbv_options nbv_pipeline nbv_calib CLI11::CLI11)
# The data folder relative to the executable's own folder (../share/nbv), never an absolute path.
target_compile_definitions(nbv PRIVATE NBV_DATA_RELDIR="${NBV_DATA_RELDIR}"
                                       NBV_VERSION="${PROJECT_VERSION}")
