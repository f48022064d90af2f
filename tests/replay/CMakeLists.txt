foothold_add_gtest(test_log_cut SOURCES test_log_cut.cpp LIBS foothold_replay)
# Runs scripts/replay, which makes its own network namespace (like ./foothold demo).
foothold_add_gtest(test_replay_sample SOURCES test_replay_sample.cpp
  LIBS foothold_common_terrain nlohmann_json::nlohmann_json TIMEOUT 200)
add_dependencies(test_replay_sample lidar-filter stereo-filter fusion terrain-segmentation replay-report)
foothold_add_gtest(test_plan_request_extract SOURCES test_plan_request_extract.cpp
  LIBS foothold_common nlohmann_json::nlohmann_json TIMEOUT 60)
add_dependencies(test_plan_request_extract plan-request-extract footstep-planner)
