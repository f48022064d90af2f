# fusion: TSDF stereo depth fusion in a volume that follows the robot (see README.md).

# The algorithm, with no LCM inside (foothold_common only for the logger).
add_library(foothold_fusion
  src/camera.cpp
  src/worker_pool.cpp
  src/tsdf_volume.cpp
  src/tsdf_fusion.cpp
  src/tsdf_align.cpp
  src/stereo_fusion.cpp
  src/frames_io.cpp
  src/options_config.cpp)
target_include_directories(foothold_fusion PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_include_directories(foothold_fusion SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(foothold_fusion PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads
  PRIVATE foothold_common)

# Boxes on a ground plane with exact depth: ground truth for the tests and the benchmark.
add_library(foothold_fusion_synthetic src/synthetic_scene.cpp)
target_link_libraries(foothold_fusion_synthetic PUBLIC foothold_fusion)

# OctoMap of the LIDAR sweeps (occupancy queries).
find_package(octomap REQUIRED)
add_library(foothold_fusion_octomap src/lidar_octomap.cpp)
target_include_directories(foothold_fusion_octomap SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(foothold_fusion_octomap PUBLIC foothold_fusion PRIVATE ${OCTOMAP_LIBRARIES} foothold_common)

# The LCM layer.
add_library(foothold_fusion_service src/fusion_service.cpp)
target_link_libraries(foothold_fusion_service PUBLIC foothold_fusion foothold_fusion_octomap foothold_common_image
  foothold_common_pcl)

add_executable(fusion main.cpp)
target_link_libraries(fusion PRIVATE foothold_fusion_service foothold_common_pcl)

add_executable(fusion-bench bench.cpp)
target_link_libraries(fusion-bench PRIVATE foothold_fusion_synthetic foothold_fusion_octomap foothold_common)
# Open3D (Debian libopen3d-dev, config Open3DConfig.cmake, target Open3D::Open3D) is only the
# benchmark's reference: without it fusion-bench skips that comparison.
find_package(Open3D QUIET CONFIG)
if(Open3D_FOUND)
  target_sources(fusion-bench PRIVATE bench_open3d.cpp)
  target_link_libraries(fusion-bench PRIVATE Open3D::Open3D)
  target_compile_definitions(fusion-bench PRIVATE FOOTHOLD_HAVE_OPEN3D=1)
  message(STATUS "fusion-bench: comparing against Open3D ${Open3D_VERSION}")
endif()
