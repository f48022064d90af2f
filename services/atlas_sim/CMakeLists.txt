# atlas-sim: a kinematic Atlas stepping controller on a terrain course (issue 3).
add_library(foothold_atlas_sim
  src/foot_contact.cpp
  src/stepping_sim.cpp
  src/sim_options.cpp
  src/step_file.cpp)
target_include_directories(foothold_atlas_sim PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(foothold_atlas_sim PUBLIC foothold_common_terrain foothold_common Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json)

add_executable(atlas-sim main.cpp)
target_link_libraries(atlas-sim PRIVATE foothold_atlas_sim foothold_common)
