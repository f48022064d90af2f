# multisense-sim: the simulated MultiSense SL (spinning Hokuyo + stereo) on a terrain course.
add_library(foothold_multisense_sim
  src/sensor_model.cpp
  src/lidar.cpp
  src/stereo.cpp
  src/truth.cpp)
target_include_directories(foothold_multisense_sim PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_include_directories(foothold_multisense_sim SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(foothold_multisense_sim PUBLIC foothold_common_terrain foothold_common
  ${OpenCV_LIBS} PRIVATE nlohmann_json::nlohmann_json)

add_executable(multisense-sim main.cpp)
target_link_libraries(multisense-sim PRIVATE foothold_multisense_sim foothold_common_image foothold_common_pcl
  foothold_common_terrain_render)

add_executable(multisense-sim-bench bench.cpp)
target_link_libraries(multisense-sim-bench PRIVATE foothold_multisense_sim foothold_common_image)
