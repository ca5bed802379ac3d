# Finds Debian 12's ROS 1 bag stack (no ROS install, no catkin): librosbag-storage-dev,
# libsensor-msgs-dev, libgeometry-msgs-dev, libnav-msgs-dev, libtf2-msgs-dev. Its rosbag_storage.pc
# requires a pluginlib.pc that Debian does not ship (its pluginlib is ROS 2's, headers under
# include/pluginlib/), so the headers and libraries are found one by one.
# Sets NBV_ROSBAG_FOUND, NBV_ROSBAG_INCLUDE_DIRS, NBV_ROSBAG_LIBRARIES; NBV_WITH_ROSBAG (cache,
# default: found) turns the bag reader on.
set(nbv_rosbag_missing)
set(NBV_ROSBAG_INCLUDE_DIRS)
foreach(hdr rosbag/bag.h sensor_msgs/Image.h sensor_msgs/CompressedImage.h
            sensor_msgs/CameraInfo.h geometry_msgs/PoseWithCovarianceStamped.h
            geometry_msgs/PoseStamped.h nav_msgs/Odometry.h tf2_msgs/TFMessage.h)
  string(MAKE_C_IDENTIFIER ${hdr} var)
  find_path(NBV_ROSBAG_INC_${var} ${hdr})
  if(NBV_ROSBAG_INC_${var})
    list(APPEND NBV_ROSBAG_INCLUDE_DIRS ${NBV_ROSBAG_INC_${var}})
  else()
    list(APPEND nbv_rosbag_missing ${hdr})
  endif()
endforeach()
# rosbag/bag.h includes <pluginlib/class_loader.hpp>, which includes class_loader, rcutils,
# rcpputils and ament_index_cpp headers, each in its own folder under include/.
foreach(pair "pluginlib/class_loader.hpp;pluginlib" "class_loader/class_loader.hpp;class_loader"
             "rcutils/types.h;rcutils" "rcpputils/filesystem_helper.hpp;rcpputils"
             "ament_index_cpp/get_resource.hpp;ament_index_cpp")
  list(GET pair 0 hdr)
  list(GET pair 1 suffix)
  string(MAKE_C_IDENTIFIER ${hdr} var)
  find_path(NBV_ROSBAG_INC_${var} ${hdr} PATH_SUFFIXES ${suffix})
  if(NBV_ROSBAG_INC_${var})
    list(APPEND NBV_ROSBAG_INCLUDE_DIRS ${NBV_ROSBAG_INC_${var}})
  else()
    list(APPEND nbv_rosbag_missing ${hdr})
  endif()
endforeach()
set(NBV_ROSBAG_LIBRARIES)
foreach(lib rosbag_storage roscpp_serialization rostime cpp_common console_bridge roslz4
            boost_filesystem)
  find_library(NBV_ROSBAG_LIB_${lib} ${lib})
  if(NBV_ROSBAG_LIB_${lib})
    list(APPEND NBV_ROSBAG_LIBRARIES ${NBV_ROSBAG_LIB_${lib}})
  else()
    list(APPEND nbv_rosbag_missing lib${lib})
  endif()
endforeach()
list(REMOVE_DUPLICATES NBV_ROSBAG_INCLUDE_DIRS)
if(nbv_rosbag_missing)
  set(NBV_ROSBAG_FOUND OFF)
else()
  set(NBV_ROSBAG_FOUND ON)
endif()
option(NBV_WITH_ROSBAG "Read and write ROS 1 bags (needs Debian's librosbag-storage-dev and the message packages)"
       ${NBV_ROSBAG_FOUND})
if(NBV_WITH_ROSBAG AND NOT NBV_ROSBAG_FOUND)
  message(FATAL_ERROR "NBV_WITH_ROSBAG is on but these are missing: ${nbv_rosbag_missing}. "
                      "Install librosbag-storage-dev libsensor-msgs-dev libgeometry-msgs-dev "
                      "libnav-msgs-dev libtf2-msgs-dev, or configure with -DNBV_WITH_ROSBAG=OFF.")
endif()
if(NBV_WITH_ROSBAG)
  message(STATUS "nbv: ROS 1 bags on (rosbag_storage and the message headers found)")
elseif(NBV_ROSBAG_FOUND)
  message(STATUS "nbv: ROS 1 bags off (NBV_WITH_ROSBAG=OFF): nbv replay refuses bags")
else()
  message(STATUS "nbv: ROS 1 bags off (not found: ${nbv_rosbag_missing}); to read bags install "
                 "Debian's librosbag-storage-dev libsensor-msgs-dev libgeometry-msgs-dev "
                 "libnav-msgs-dev libtf2-msgs-dev")
endif()
