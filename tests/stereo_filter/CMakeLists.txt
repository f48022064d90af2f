foothold_add_gtest(test_stereo_filter
  SOURCES test_speckle_filter.cpp test_frame_filter.cpp
  LIBS foothold_stereo_filter TIMEOUT 60)
foothold_add_gtest(test_stereo_filter_service
  SOURCES test_service.cpp
  LIBS foothold_stereo_filter NETNS TIMEOUT 60)
add_dependencies(test_stereo_filter_service stereo-filter)
foothold_add_gtest(test_stereo_filter_with_simulator
  SOURCES test_with_simulator.cpp
  LIBS foothold_stereo_filter TIMEOUT 60)
add_dependencies(test_stereo_filter_with_simulator stereo-filter)
if(TARGET multisense-sim)
  add_dependencies(test_stereo_filter_with_simulator multisense-sim)
endif()
