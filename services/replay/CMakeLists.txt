# Log replay tools: lcmlog-cut (a small log from a big one) and replay-report (what the
# perception services made of a replayed log). scripts/replay drives them.
add_library(foothold_replay src/log_cut.cpp src/replay_summary.cpp)
target_include_directories(foothold_replay PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(foothold_replay PUBLIC foothold_common nlohmann_json::nlohmann_json ${OpenCV_LIBS})

add_executable(lcmlog-cut cut_main.cpp)
target_link_libraries(lcmlog-cut PRIVATE foothold_replay)
add_executable(replay-report report_main.cpp)
target_link_libraries(replay-report PRIVATE foothold_replay foothold_common_cloud)
add_executable(plan-request-extract plan_request_main.cpp)
target_link_libraries(plan-request-extract PRIVATE foothold_footstep_planner_lcm foothold_task_executor foothold_common foothold_common_cloud)
