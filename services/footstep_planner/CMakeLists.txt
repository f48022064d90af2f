# footstep-planner (issue 6): mixed-integer convex footstep planning over convex regions.
add_library(foothold_footstep_planner
  src/banded_qp.cpp
  src/regions.cpp
  src/planner.cpp
  src/guide.cpp
  src/swing_profile.cpp
  src/io.cpp
  src/render.cpp
  src/params_config.cpp
  src/request_budget.cpp)
target_include_directories(foothold_footstep_planner PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_include_directories(foothold_footstep_planner SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(foothold_footstep_planner
  PUBLIC Eigen3::Eigen foothold_common
  PRIVATE nlohmann_json::nlohmann_json ${OpenCV_LIBS} Threads::Threads)

# The DRC message conversion on its own, so the task executor can reuse it.
add_library(foothold_footstep_planner_lcm src/lcm_convert.cpp)
target_link_libraries(foothold_footstep_planner_lcm PUBLIC foothold_footstep_planner foothold_common)

add_executable(footstep-planner main.cpp)
target_link_libraries(footstep-planner PRIVATE foothold_footstep_planner foothold_footstep_planner_lcm foothold_common)

add_executable(footstep-planner-bench bench.cpp)
target_link_libraries(footstep-planner-bench PRIVATE foothold_footstep_planner)
target_compile_definitions(footstep-planner-bench PRIVATE FOOTHOLD_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data"
  FOOTHOLD_WALK_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/footstep_planner/data/walk_lidar"
  FOOTHOLD_PLANNER_CONFIG="${CMAKE_SOURCE_DIR}/config/footstep_planner.yaml")

# Reference solvers (issue 6 (a) and (c)): Bonmin on the full mixed-integer model and the
# Ipopt refinement, in their own library so the fast path links neither.
pkg_check_modules(BONMIN REQUIRED IMPORTED_TARGET bonmin)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
add_library(foothold_footstep_planner_bonmin src/mi_model.cpp src/bonmin_solver.cpp src/ipopt_refine.cpp)
target_link_libraries(foothold_footstep_planner_bonmin
  PUBLIC foothold_footstep_planner
  PRIVATE foothold_common PkgConfig::BONMIN PkgConfig::IPOPT)
target_link_libraries(footstep-planner PRIVATE foothold_footstep_planner_bonmin)

add_executable(footstep-planner-compare compare.cpp)
target_link_libraries(footstep-planner-compare PRIVATE foothold_footstep_planner_bonmin)
target_compile_definitions(footstep-planner-compare PRIVATE FOOTHOLD_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")
