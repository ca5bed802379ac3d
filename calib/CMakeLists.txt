# Stereo calibration: board detection and OpenCV calib3d, writing the rig file run/replay read.
# Headers are included as <nbv/calib/file.hpp> (installed under include/nbv/calib/).
nbv_module(nbv_calib EXPORT calib DIRS calib BASE ${CMAKE_CURRENT_SOURCE_DIR}
           PUBLIC nbv_io opencv_calib3d opencv_imgproc opencv_imgcodecs PRIVATE nbv_detect yaml-cpp)
