# libnbv, split by what each part depends on so that the math never links OpenGL or images.
# Every module is a folder of .cpp/.hpp files; headers are included as "module/file.hpp".
function(nbv_module name)
  cmake_parse_arguments(M "" "" "DIRS;PUBLIC;PRIVATE" ${ARGN})
  set(srcs)
  foreach(dir ${M_DIRS})
    file(GLOB dir_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
    list(APPEND srcs ${dir_srcs})
  endforeach()
  if(NOT srcs)  # a module still being written: headers only
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${name} INTERFACE ${M_PUBLIC} ${M_PRIVATE})
  else()
    add_library(${name} STATIC ${srcs})
    target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${name} PUBLIC ${M_PUBLIC} PRIVATE nbv_options ${M_PRIVATE})
  endif()
  add_library(nbv::${name} ALIAS ${name})
endfunction()

# Estimator, controller, planners and the point-target simulator: Eigen only.
nbv_module(nbv_core DIRS geometry stereo filter planning sim
           PUBLIC Eigen3::Eigen Threads::Threads)
# Files: rig YAML (OpenCV FileStorage), scenes, sequences, CSV/JSON writers.
nbv_module(nbv_io DIRS io PUBLIC nbv_core opencv_core opencv_imgcodecs opencv_imgproc opencv_calib3d
           nlohmann_json::nlohmann_json)
# Annotated frames, top-down maps and plots (OpenCV drawing, PNG output).
nbv_module(nbv_viz DIRS viz PUBLIC nbv_core nbv_io opencv_core opencv_imgproc opencv_imgcodecs)
# Off-screen OpenGL rendering of scenes with OSMesa; tag bitmaps from the AprilTag library.
nbv_module(nbv_render DIRS render PUBLIC nbv_io opencv_core PRIVATE PkgConfig::OSMESA
           PkgConfig::APRILTAG)
# AprilTag detection and stereo association.
nbv_module(nbv_detect DIRS detect PUBLIC nbv_core opencv_core opencv_imgproc
           PRIVATE PkgConfig::APRILTAG)
# The closed loop (render/replay -> detect -> estimate -> plan) shared by run and replay.
nbv_module(nbv_pipeline DIRS pipeline
           PUBLIC nbv_core nbv_io nbv_viz nbv_render nbv_detect opencv_imgcodecs opencv_calib3d)
