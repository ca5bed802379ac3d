# Stereo calibration: board detection and OpenCV calib3d, writing the rig file run/replay read.
file(GLOB calib_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
set(calib_public nbv_io nbv_render opencv_calib3d opencv_imgproc opencv_imgcodecs)
if(NOT calib_srcs)  # still being written: headers only
  add_library(nbv_calib INTERFACE)
  target_include_directories(nbv_calib INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_link_libraries(nbv_calib INTERFACE ${calib_public})
else()
  add_library(nbv_calib STATIC ${calib_srcs})
  target_include_directories(nbv_calib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_link_libraries(nbv_calib PUBLIC ${calib_public}
                        PRIVATE nbv_options nbv_detect PkgConfig::APRILTAG)
endif()
add_library(nbv::nbv_calib ALIAS nbv_calib)
