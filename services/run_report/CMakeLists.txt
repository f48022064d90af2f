# run-report: a demo run's report (report.json, report.png) from its LCM log.
add_library(foothold_run_report src/run_summary.cpp)
target_include_directories(foothold_run_report PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(foothold_run_report PUBLIC foothold_common)

add_executable(run-report main.cpp)
target_link_libraries(run-report PRIVATE foothold_run_report foothold_common_terrain_render nlohmann_json::nlohmann_json)
