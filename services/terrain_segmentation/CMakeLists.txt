# terrain-segmentation: thesis Algorithm 1 + 2 (see README.md).

# The algorithm, with no LCM inside.
add_library(foothold_terrain_segmentation
  src/voxel_grid.cpp
  src/neighborhoods.cpp
  src/plane.cpp
  src/ground.cpp
  src/robust_normal_estimator.cpp
  src/region_grower.cpp
  src/polygon_fitting.cpp
  src/crack_split.cpp
  src/terrain_segmenter.cpp
  src/regions_json.cpp
  src/render.cpp)
# The per-point loops of the normals sum floats (plane scores, covariances); letting the compiler
# reassociate those sums is what lets it vectorize them (it halved the normals stage). Without
# errno, square roots vectorize too (the plane fits run across points in vector lanes).
set_source_files_properties(src/robust_normal_estimator.cpp PROPERTIES
  COMPILE_OPTIONS "-fassociative-math;-fno-signed-zeros;-fno-trapping-math;-fno-math-errno")
target_include_directories(foothold_terrain_segmentation PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_include_directories(foothold_terrain_segmentation SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# OpenCV core + imgproc only: imgcodecs alone would load ~120 shared libraries into the
# one-shot (render.cpp writes its PNG with zlib).
target_link_libraries(foothold_terrain_segmentation PUBLIC Eigen3::Eigen Threads::Threads opencv_core opencv_imgproc
  PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB)

# The LCM service, regions -> foothold.planar_region_list_t, and the YAML config -> options.
add_library(foothold_terrain_segmentation_io src/lcm_regions.cpp src/options_config.cpp
  src/segmentation_service.cpp)
target_link_libraries(foothold_terrain_segmentation_io PUBLIC foothold_terrain_segmentation foothold_common)

# Without PCL: reading a PCD is common's foothold_common_cloud; PCL and VTK would be most of
# a one-shot run's time.
add_executable(terrain-segmentation main.cpp)
target_link_libraries(terrain-segmentation PRIVATE foothold_terrain_segmentation_io foothold_common_cloud)

# The benchmark compares against PCL's own normal estimation + region growing.
find_package(PCL REQUIRED COMPONENTS common io kdtree search features segmentation filters)
add_executable(terrain-segmentation-bench bench.cpp)
target_include_directories(terrain-segmentation-bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(terrain-segmentation-bench PRIVATE ${PCL_DEFINITIONS}
  FOOTHOLD_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")
target_link_libraries(terrain-segmentation-bench PRIVATE foothold_terrain_segmentation_io
  foothold_common_pcl ${PCL_LIBRARIES})

# Regions against a course's true geometry (coverage of block tops, bleed onto neighbours):
# the metric, and a program that segments simulated or recorded sweeps and prints it.
if(TARGET foothold_multisense_sim)
  add_library(foothold_terrain_segmentation_truth truth/truth_metric.cpp)
  target_include_directories(foothold_terrain_segmentation_truth PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/truth")
  target_link_libraries(foothold_terrain_segmentation_truth PUBLIC foothold_terrain_segmentation_io
    foothold_multisense_sim foothold_common_terrain)
  add_executable(terrain-segmentation-truth truth/truth_bench.cpp)
  target_link_libraries(terrain-segmentation-truth PRIVATE foothold_terrain_segmentation_truth foothold_common_cloud)
endif()
