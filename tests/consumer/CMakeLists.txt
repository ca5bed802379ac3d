# A project that uses an installed nbv, as a user would: built by .ci/consumer against
# `cmake --install build --prefix P`, once with find_package and once with pkg-config.
#   cmake -S tests/consumer -B B -DCMAKE_PREFIX_PATH=P                 # find_package(nbv)
#   PKG_CONFIG_PATH=P/lib/pkgconfig cmake -S tests/consumer -B B -DNBV_CONSUMER_PKGCONFIG=ON
cmake_minimum_required(VERSION 3.18)
project(nbv_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

option(NBV_CONSUMER_PKGCONFIG "Find nbv with pkg-config (nbv.pc) instead of find_package" OFF)
set(NBV_CONSUMER_COMPONENTS core CACHE STRING "Components asked of find_package(nbv)")

add_executable(nbv_consumer main.cpp)
target_compile_options(nbv_consumer PRIVATE -Wall -Wextra -Werror)
if(NBV_CONSUMER_PKGCONFIG)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(NBV REQUIRED IMPORTED_TARGET nbv)
  target_link_libraries(nbv_consumer PRIVATE PkgConfig::NBV)
else()
  find_package(nbv 0.1 CONFIG REQUIRED COMPONENTS ${NBV_CONSUMER_COMPONENTS})
  target_link_libraries(nbv_consumer PRIVATE nbv::core)
  if("io" IN_LIST NBV_CONSUMER_COMPONENTS)  # also round-trips the rig through a rig file
    target_link_libraries(nbv_consumer PRIVATE nbv::io)
    target_compile_definitions(nbv_consumer PRIVATE NBV_CONSUMER_IO)
  endif()
endif()
