# lidar-filter: flying-point and self rejection, world-frame sweeps (issue 4).
add_library(foothold_lidar_filter
  src/scan_filter.cpp
  src/sweep_builder.cpp
  src/options.cpp
  src/messages.cpp)
target_include_directories(foothold_lidar_filter PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(foothold_lidar_filter PUBLIC foothold_common_pcl foothold_common Eigen3::Eigen)

add_executable(lidar-filter main.cpp)
target_link_libraries(lidar-filter PRIVATE foothold_lidar_filter)

add_executable(lidar-filter-bench bench.cpp)
target_link_libraries(lidar-filter-bench PRIVATE foothold_lidar_filter)
