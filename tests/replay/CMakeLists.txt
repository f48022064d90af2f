foothold_add_gtest(test_log_cut SOURCES test_log_cut.cpp LIBS foothold_replay)
# These two run other services' executables: under FOOTHOLD_ONLY each is added only when
# those services are part of the build.
set(replay_services lidar_filter stereo_filter fusion terrain_segmentation)
set(missing "")
foreach(service ${replay_services})
  if(NOT service IN_LIST FOOTHOLD_MODULES)
    list(APPEND missing ${service})
  endif()
endforeach()
if(missing)
  message(STATUS "tests/replay: test_replay_sample left out (not built: ${missing})")
else()
  # Runs scripts/replay, which makes its own network namespace (like ./foothold demo).
  foothold_add_gtest(test_replay_sample SOURCES test_replay_sample.cpp
    LIBS foothold_common_terrain nlohmann_json::nlohmann_json TIMEOUT 200)
  add_dependencies(test_replay_sample lidar-filter stereo-filter fusion terrain-segmentation replay-report)
endif()
if(NOT footstep_planner IN_LIST FOOTHOLD_MODULES)
  message(STATUS "tests/replay: test_plan_request_extract left out (footstep_planner not built)")
else()
  foothold_add_gtest(test_plan_request_extract SOURCES test_plan_request_extract.cpp
    LIBS foothold_common foothold_common_cloud nlohmann_json::nlohmann_json TIMEOUT 60)
  add_dependencies(test_plan_request_extract plan-request-extract footstep-planner)
endif()
