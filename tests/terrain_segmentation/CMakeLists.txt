foothold_add_gtest(test_terrain_segmentation
  SOURCES test_terrain_segmentation.cpp
  LIBS foothold_terrain_segmentation ${OpenCV_LIBS}
  TIMEOUT 60)
target_include_directories(test_terrain_segmentation SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

foothold_add_gtest(test_terrain_segmentation_real
  SOURCES test_terrain_segmentation_real.cpp
  LIBS foothold_terrain_segmentation foothold_common_cloud nlohmann_json::nlohmann_json
  TIMEOUT 60)
# The command-line tests run the executable.
add_dependencies(test_terrain_segmentation_real terrain-segmentation)

foothold_add_gtest(test_terrain_segmentation_service
  SOURCES test_terrain_segmentation_service.cpp
  LIBS foothold_common_pcl ${OpenCV_LIBS}
  NETNS
  TIMEOUT 60)
target_include_directories(test_terrain_segmentation_service SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_dependencies(test_terrain_segmentation_service terrain-segmentation)

# common's PCL-free PCD reader, against PCL (the one-shot reads clouds with it).
foothold_add_gtest(test_pcd_reader
  SOURCES test_pcd_reader.cpp
  LIBS foothold_common_pcl
  TIMEOUT 60)

# Against the simulator's truth: needs the multisense-sim library (FOOTHOLD_ONLY must include
# multisense_sim).
if(TARGET foothold_multisense_sim)
  foothold_add_gtest(test_terrain_segmentation_sim
    SOURCES test_terrain_segmentation_sim.cpp
    LIBS foothold_terrain_segmentation_io foothold_multisense_sim
    TIMEOUT 90)
endif()

# Region growing at the foot of a riser (synthetic step).
foothold_add_gtest(test_region_grower
  SOURCES test_region_grower.cpp
  LIBS foothold_terrain_segmentation
  TIMEOUT 60)

# Convex pieces cut where the cloud shows a crack below them (the lab course's cracks).
foothold_add_gtest(test_crack_split
  SOURCES test_crack_split.cpp
  LIBS foothold_terrain_segmentation
  TIMEOUT 60)

# The lab course's rows 10-12 against the true tops (coverage and bleed): needs the truth
# metric (services/terrain_segmentation/truth, built with multisense_sim).
if(TARGET foothold_terrain_segmentation_truth)
  foothold_add_gtest(test_junction_truth
    SOURCES test_junction_truth.cpp
    LIBS foothold_terrain_segmentation_truth
    TIMEOUT 60)
endif()
