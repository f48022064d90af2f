# The common library: one of each thing every service needs (see include/foothold/common/).
# Split so that a service only pays for what it uses: PCL and OpenCV stay out of
# services that do not need them.

add_library(foothold_common
  src/log.cpp
  src/validate.cpp
  src/config.cpp
  src/args.cpp
  src/geometry.cpp
  src/stats.cpp
  src/lcm_decode.cpp
  src/lcm_node.cpp
  src/eventlog.cpp)
target_include_directories(foothold_common PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(foothold_common PUBLIC foothold_lcmtypes PkgConfig::LCM yaml-cpp Eigen3::Eigen
  Threads::Threads)
target_compile_definitions(foothold_common PRIVATE FOOTHOLD_DEFAULT_CONFIG_DIR="${FOOTHOLD_CONFIG_DIR}")

find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h REQUIRED)
find_library(LIBDEFLATE_LIBRARY deflate REQUIRED)
add_library(foothold_common_image src/image_codec.cpp)
target_link_libraries(foothold_common_image PUBLIC foothold_common ${OpenCV_LIBS} PRIVATE "${LIBDEFLATE_LIBRARY}")
target_include_directories(foothold_common_image PRIVATE "${LIBDEFLATE_INCLUDE_DIR}")
target_include_directories(foothold_common_image SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

# PointCloud, its LCM conversion and PCD files, without PCL: a program that only reads and
# writes clouds does not load PCL and VTK (150 shared libraries, most of a one-shot tool's run).
add_library(foothold_common_cloud src/pointcloud.cpp)
target_link_libraries(foothold_common_cloud PUBLIC foothold_common)

add_library(foothold_common_pcl src/pcl_conversions.cpp)
target_link_libraries(foothold_common_pcl PUBLIC foothold_common_cloud foothold_common ${PCL_LIBRARIES})
target_include_directories(foothold_common_pcl SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_definitions(foothold_common_pcl PUBLIC ${PCL_DEFINITIONS})

# The terrain course world (simulators, ground truth, report rendering).
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/src/terrain_course.cpp")
  add_library(foothold_common_terrain src/terrain_course.cpp)
  target_link_libraries(foothold_common_terrain PUBLIC foothold_common)
  add_library(foothold_common_terrain_render src/terrain_render.cpp)
  target_link_libraries(foothold_common_terrain_render PUBLIC foothold_common_terrain foothold_common_image)
endif()
