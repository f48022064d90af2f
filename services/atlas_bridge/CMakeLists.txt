# atlas-bridge: the one process between the walking stack and the robot (issue 7).
add_library(foothold_atlas_bridge
  src/step_bridge.cpp
  src/bridge_options.cpp)
target_include_directories(foothold_atlas_bridge PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(foothold_atlas_bridge PUBLIC foothold_common Eigen3::Eigen)

add_executable(atlas-bridge main.cpp)
target_link_libraries(atlas-bridge PRIVATE foothold_atlas_bridge foothold_common)
