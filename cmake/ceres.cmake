# The joint estimator of tags, poses and rig (nbv_bundle, lib/doc/bundle.md) needs Ceres (Debian:
# libceres-dev). NBV_BUILD_BUNDLE (default ON) builds it when Ceres is found; otherwise, or with
# NBV_BUILD_BUNDLE=OFF, it is left out with a message and `--bundle` is refused by the app.
# Sets NBV_BUNDLE (the component is built). Included by the top-level CMakeLists.txt.
option(NBV_BUILD_BUNDLE
       "Build nbv_bundle, the bundle adjustment of tags, poses and rig (needs Ceres, else off)" ON)
set(NBV_BUNDLE OFF)
if(NOT NBV_BUILD_BUNDLE)
  message(STATUS "nbv: bundle adjustment left out (NBV_BUILD_BUNDLE=OFF): run and replay refuse "
                 "--bundle")
elseif(NOT NBV_BUILD_IO)
  message(STATUS "nbv: bundle adjustment left out: it needs NBV_BUILD_IO")
else()
  find_package(Ceres 2 QUIET)
  if(Ceres_FOUND)
    set(NBV_BUNDLE ON)
    message(STATUS "nbv: bundle adjustment on (Ceres ${Ceres_VERSION})")
  else()
    message(STATUS "nbv: bundle adjustment left out: Ceres not found (Debian: libceres-dev); "
                   "run and replay refuse --bundle")
  endif()
endif()
