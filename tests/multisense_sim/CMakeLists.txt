# multisense-sim: sensor models (no LCM), one-shot CLI modes, and the LCM service.
foothold_add_gtest(test_multisense_lidar SOURCES test_lidar.cpp LIBS foothold_multisense_sim)
foothold_add_gtest(test_multisense_stereo SOURCES test_stereo.cpp LIBS foothold_multisense_sim)
foothold_add_gtest(test_multisense_truth SOURCES test_truth.cpp LIBS foothold_multisense_sim nlohmann_json::nlohmann_json)
foothold_add_gtest(test_multisense_cli SOURCES test_cli.cpp
  LIBS foothold_common_pcl foothold_common_image nlohmann_json::nlohmann_json)
add_dependencies(test_multisense_cli multisense-sim)
foothold_add_gtest(test_multisense_service SOURCES test_service.cpp LIBS foothold_common_image NETNS TIMEOUT 60)
add_dependencies(test_multisense_service multisense-sim)
