foothold_add_gtest(test_fusion_tsdf SOURCES test_tsdf.cpp LIBS foothold_fusion foothold_fusion_synthetic foothold_common TIMEOUT 60)
foothold_add_gtest(test_fusion_cli SOURCES test_fusion_cli.cpp LIBS foothold_fusion_synthetic foothold_common_pcl TIMEOUT 60)
add_dependencies(test_fusion_cli fusion)
foothold_add_gtest(test_fusion_service SOURCES test_fusion_service.cpp
  LIBS foothold_fusion_service foothold_fusion_synthetic NETNS TIMEOUT 60)
foothold_add_gtest(test_fusion_octomap SOURCES test_lidar_octomap.cpp
  LIBS foothold_fusion_octomap foothold_fusion_synthetic TIMEOUT 60)
# The simulator and stereo-filter libraries are other services' folders: these tests are built
# only when they are part of the build (FOOTHOLD_ONLY including multisense_sim and stereo_filter).
if(TARGET foothold_multisense_sim AND TARGET foothold_stereo_filter)
  foothold_add_gtest(test_fusion_sim_walk SOURCES test_fusion_sim_walk.cpp
    LIBS foothold_fusion foothold_fusion_synthetic foothold_multisense_sim foothold_stereo_filter foothold_common
    TIMEOUT 60)
  foothold_add_gtest(test_fusion_config SOURCES test_fusion_config.cpp
    LIBS foothold_fusion foothold_multisense_sim foothold_common TIMEOUT 60)
  foothold_add_gtest(test_fusion_ridge SOURCES test_fusion_ridge.cpp
    LIBS foothold_fusion foothold_multisense_sim foothold_stereo_filter foothold_common
    TIMEOUT 60)
  foothold_add_gtest(test_fusion_stairs SOURCES test_fusion_stairs.cpp
    LIBS foothold_fusion foothold_multisense_sim foothold_stereo_filter foothold_common
    TIMEOUT 60)
endif()
