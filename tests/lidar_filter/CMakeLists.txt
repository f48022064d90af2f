foothold_add_gtest(test_lidar_filter
  SOURCES test_scan_filter.cpp test_sweep_builder.cpp test_messages.cpp
  LIBS foothold_lidar_filter TIMEOUT 60)
foothold_add_gtest(test_lidar_filter_service
  SOURCES test_service.cpp
  LIBS foothold_lidar_filter NETNS TIMEOUT 60)
add_dependencies(test_lidar_filter_service lidar-filter)
foothold_add_gtest(test_lidar_filter_with_simulator
  SOURCES test_with_simulator.cpp
  LIBS foothold_lidar_filter TIMEOUT 60)
add_dependencies(test_lidar_filter_with_simulator lidar-filter)
if(TARGET multisense-sim)
  add_dependencies(test_lidar_filter_with_simulator multisense-sim)
endif()
