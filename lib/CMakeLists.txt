# libnbv, split by what each part depends on so that the math never links OpenGL or images.
# Every module is a folder nbv/<module>/ of .cpp/.hpp files; headers are included as
# <nbv/module/file.hpp>, in the source tree as installed (include/nbv/<module>/). A module's
# target is exported as nbv::<export name> (nbv_core -> nbv::core); see install.cmake.

# nbv_module(<target> EXPORT <name> DIRS <folders> [FILES <files>] [EXCLUDE <files>] [BASE <folder>]
#            PUBLIC ... PRIVATE ...)
# FILES: sources named one by one (nbv/<folder>/<file>.cpp, with its header); EXCLUDE: files of
# DIRS that another module builds. A folder may so hold two modules (study/: the point study and
# the studies of the rendered loop, which depend on different modules).
function(nbv_module name)
  cmake_parse_arguments(M "" "EXPORT;BASE" "DIRS;FILES;EXCLUDE;PUBLIC;PRIVATE" ${ARGN})
  if(NOT M_BASE)
    set(M_BASE ${CMAKE_CURRENT_SOURCE_DIR})
  endif()
  set(srcs)
  foreach(dir ${M_DIRS})
    file(GLOB dir_srcs CONFIGURE_DEPENDS ${M_BASE}/nbv/${dir}/*.cpp)
    foreach(ex ${M_EXCLUDE})
      list(REMOVE_ITEM dir_srcs ${M_BASE}/nbv/${ex})
    endforeach()
    list(APPEND srcs ${dir_srcs})
    set_property(GLOBAL APPEND PROPERTY NBV_HEADER_DIRS ${M_BASE}/nbv/${dir})
  endforeach()
  foreach(file ${M_FILES})
    list(APPEND srcs ${M_BASE}/nbv/${file})
    string(REGEX REPLACE "\\.cpp$" ".hpp" header ${file})
    set_property(GLOBAL APPEND PROPERTY NBV_HEADER_FILES ${M_BASE}/nbv/${header})
  endforeach()
  set(includes $<BUILD_INTERFACE:${M_BASE}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  if(NOT srcs)  # a module still being written: headers only
    add_library(${name} INTERFACE)
    set(scope INTERFACE)
    target_include_directories(${name} INTERFACE ${includes})
    target_link_libraries(${name} INTERFACE ${M_PUBLIC} ${M_PRIVATE})
  else()
    add_library(${name} STATIC ${srcs})
    set(scope PUBLIC)
    target_include_directories(${name} PUBLIC ${includes})
    target_link_libraries(${name} PUBLIC ${M_PUBLIC} PRIVATE $<BUILD_INTERFACE:nbv_options>
                                                             ${M_PRIVATE})
  endif()
  target_compile_features(${name} ${scope} cxx_std_17)
  set_target_properties(${name} PROPERTIES EXPORT_NAME ${M_EXPORT})
  add_library(nbv::${name} ALIAS ${name})
  add_library(nbv::${M_EXPORT} ALIAS ${name})
  set_property(GLOBAL APPEND PROPERTY NBV_TARGETS ${name})
  set_property(GLOBAL APPEND PROPERTY NBV_COMPONENTS ${M_EXPORT})
endfunction()

# Estimator, controller, planners, the point-target world (sim/) and the scene (its data and
# layout checks): Eigen only.
nbv_module(nbv_core EXPORT core DIRS geometry stereo filter planning sim scene
           PUBLIC Eigen3::Eigen Threads::Threads)
# The paper's Monte-Carlo study on the point world (Sec. V): trials, their merge key, aggregates.
# Eigen only, like the core; its reports and figures are nbv_study's.
nbv_module(nbv_point_study EXPORT point_study FILES study/point_study.cpp PUBLIC nbv_core)
if(NBV_BUILD_IO)
  # Files: YAML (read by yaml-cpp behind io/yaml_reader, written by OpenCV FileStorage), scenes,
  # sequences, CSV/JSON writers. yaml-cpp is public: io/yaml_reader.hpp hands out its nodes.
  nbv_module(nbv_io EXPORT io DIRS io PUBLIC nbv_core opencv_core opencv_imgcodecs opencv_imgproc
             opencv_calib3d nlohmann_json::nlohmann_json yaml-cpp)
  if(NBV_WITH_ROSBAG)
    # io/rosbag_sequence.cpp compiles its bag code only with NBV_WITH_ROSBAG (the ROS headers are
    # system headers: their warnings are not nbv's).
    target_compile_definitions(nbv_io PRIVATE NBV_WITH_ROSBAG=1)
    target_include_directories(nbv_io SYSTEM PRIVATE ${NBV_ROSBAG_INCLUDE_DIRS})
    target_link_libraries(nbv_io PRIVATE ${NBV_ROSBAG_LIBRARIES})
  endif()
  if(NBV_BUNDLE)
    # The joint estimator of tags, rig poses and rig correction (bundle adjustment with Ceres,
    # lib/doc/bundle.md) and its output files: an optional component (cmake/ceres.cmake).
    nbv_module(nbv_bundle EXPORT bundle DIRS bundle EXCLUDE bundle/bundle_loop.cpp
               PUBLIC nbv_core nbv_io PRIVATE Ceres::ceres)
  endif()
  # Annotated frames, top-down maps, plots and videos (OpenCV drawing, PNG and MP4 output).
  nbv_module(nbv_viz EXPORT viz DIRS viz PUBLIC nbv_core nbv_io opencv_core opencv_imgproc
             opencv_imgcodecs opencv_videoio)
endif()
if(NBV_BUILD_RENDER)
  # Off-screen OpenGL rendering of scenes with OSMesa; tag bitmaps from the AprilTag library.
  nbv_module(nbv_render EXPORT render DIRS render PUBLIC nbv_core opencv_core
             PRIVATE nbv_detect PkgConfig::OSMESA)
  # AprilTag detection and stereo association.
  nbv_module(nbv_detect EXPORT detect DIRS detect PUBLIC nbv_core opencv_core opencv_imgproc
             PRIVATE PkgConfig::APRILTAG)
  # The closed loop (render/replay -> detect -> estimate -> plan) shared by run and replay.
  nbv_module(nbv_pipeline EXPORT pipeline DIRS pipeline
             PUBLIC nbv_core nbv_io nbv_viz nbv_render nbv_detect opencv_imgcodecs opencv_calib3d)
  # Every study: the point study's reports, merges and figures; the rendered study (the loop on
  # random layouts) and its reports; the detector-noise study (fits the noise model of
  # stereo/detector_noise.hpp, whose file is io/detector_noise_file.hpp). Nothing in the loop
  # (pipeline/) depends on it.
  if(NBV_BUNDLE)
    # The bundle adjustment of a closed loop (run, replay and study --bundle): the estimator's
    # options from a scene, each frame's observations from the session's report.
    nbv_module(nbv_bundle_loop EXPORT bundle_loop FILES bundle/bundle_loop.cpp
               PUBLIC nbv_bundle nbv_pipeline PRIVATE nbv_detect)
  endif()
  nbv_module(nbv_study EXPORT study DIRS study EXCLUDE study/point_study.cpp
             PUBLIC nbv_point_study nbv_pipeline nbv_viz nbv_io)
  # study --bundle: each run of the rendered study ends with the bundle adjustment.
  if(NBV_BUNDLE)
    target_link_libraries(nbv_study PRIVATE nbv_bundle_loop)
    target_compile_definitions(nbv_study PRIVATE NBV_WITH_BUNDLE=1)
  else()
    target_compile_definitions(nbv_study PRIVATE NBV_WITH_BUNDLE=0)
  endif()
  # The version that made a slice is part of its merge key (slices of other builds are refused).
  target_compile_definitions(nbv_study PRIVATE NBV_VERSION="${PROJECT_VERSION}")
endif()
