foothold_add_gtest(test_atlas_sim SOURCES test_stepping_sim.cpp test_step_file.cpp
  LIBS foothold_atlas_sim nlohmann_json::nlohmann_json TIMEOUT 60)
add_dependencies(test_atlas_sim atlas-sim)
