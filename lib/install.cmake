# Install rules and the exported CMake package (included by the top-level CMakeLists.txt):
#   <prefix>/lib/libnbv_<module>.a, include/nbv/<module>/*.hpp, bin/nbv, share/nbv/ (data),
#   lib/cmake/nbv/nbvConfig.cmake (find_package(nbv CONFIG COMPONENTS core io ...), targets
#   nbv::core, nbv::io, ...), lib/pkgconfig/nbv.pc.
include(CMakePackageConfigHelpers)
get_property(nbv_targets GLOBAL PROPERTY NBV_TARGETS)
get_property(nbv_components GLOBAL PROPERTY NBV_COMPONENTS)
get_property(nbv_header_dirs GLOBAL PROPERTY NBV_HEADER_DIRS)
get_property(nbv_header_files GLOBAL PROPERTY NBV_HEADER_FILES)
set(nbv_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/nbv)

install(TARGETS ${nbv_targets} EXPORT nbvTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
# Public headers under an nbv/ prefix, as in the source tree: <nbv/stereo/stereo_rig.hpp>.
foreach(dir ${nbv_header_dirs})
  get_filename_component(module ${dir} NAME)
  install(DIRECTORY ${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/nbv/${module}
          FILES_MATCHING PATTERN "*.hpp")
endforeach()
# Modules built from named files (FILES of nbv_module) install those files' headers alone.
foreach(header ${nbv_header_files})
  get_filename_component(dir ${header} DIRECTORY)
  get_filename_component(module ${dir} NAME)
  install(FILES ${header} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/nbv/${module})
endforeach()
install(EXPORT nbvTargets NAMESPACE nbv:: DESTINATION ${nbv_cmake_dir})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/nbvConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/nbvConfig.cmake INSTALL_DESTINATION ${nbv_cmake_dir})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/nbvConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/nbvConfig.cmake ${CMAKE_BINARY_DIR}/nbvConfigVersion.cmake
        DESTINATION ${nbv_cmake_dir})

# pkg-config: one nbv.pc for every installed module (static libraries: their dependencies are in
# Requires, not Requires.private). Relocatable: paths relative to the .pc file's folder.
file(RELATIVE_PATH nbv_pc_prefix /root/${CMAKE_INSTALL_LIBDIR}/pkgconfig /root)
string(REGEX REPLACE "/$" "" nbv_pc_prefix "${nbv_pc_prefix}")
set(nbv_pc_requires eigen3)
set(nbv_pc_libs)
if(NBV_BUILD_RENDER)
  list(APPEND nbv_pc_requires opencv4 nlohmann_json yaml-cpp osmesa apriltag)
  list(APPEND nbv_pc_libs -lnbv_calib -lnbv_study -lnbv_pipeline -lnbv_render -lnbv_detect)
elseif(NBV_BUILD_IO)
  list(APPEND nbv_pc_requires opencv4 nlohmann_json yaml-cpp)
endif()
if(NBV_BUILD_IO)
  list(APPEND nbv_pc_libs -lnbv_viz -lnbv_io)
endif()
if(NBV_BUNDLE)
  # Ceres has no pkg-config file: its library is named (its own dependencies are shared).
  # nbv_study calls it (study --bundle, through nbv_bundle_loop): after it, before the loop.
  list(FIND nbv_pc_libs -lnbv_pipeline nbv_pc_at)
  if(nbv_pc_at GREATER_EQUAL 0)
    list(INSERT nbv_pc_libs ${nbv_pc_at} -lnbv_bundle_loop -lnbv_bundle)
  else()
    list(PREPEND nbv_pc_libs -lnbv_bundle)
  endif()
  list(APPEND nbv_pc_libs -lceres)
endif()
list(APPEND nbv_pc_libs -lnbv_point_study -lnbv_core -pthread)
list(JOIN nbv_pc_requires " " nbv_pc_requires)
list(JOIN nbv_pc_libs " " nbv_pc_libs)
configure_file(${CMAKE_CURRENT_LIST_DIR}/nbv.pc.in ${CMAKE_BINARY_DIR}/nbv.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/nbv.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

if(NBV_BUILD_APP)
  install(TARGETS nbv RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(DIRECTORY ${NBV_DATA_DIR}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/nbv)
