# lcm-spy decodes foothold's channels: a C++ publisher, the real lcm.spy.Spy under Xvfb, and a
# probe that reads lcm-spy's channel table.
add_executable(test_spy_publisher spy_publisher.cpp)
target_link_libraries(test_spy_publisher PRIVATE foothold_common)
set_target_properties(test_spy_publisher PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")

find_file(JCHART2D_JAR jchart2d.jar PATHS /usr/share/java REQUIRED)
set(probe_dir "${CMAKE_CURRENT_BINARY_DIR}/probe")
add_custom_command(
  OUTPUT "${probe_dir}/FootholdSpyProbe.class"
  COMMAND ${CMAKE_COMMAND} -E make_directory "${probe_dir}"
  COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp "${FOOTHOLD_LCM_JAR}" -d "${probe_dir}"
          "${CMAKE_CURRENT_SOURCE_DIR}/FootholdSpyProbe.java"
  DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/FootholdSpyProbe.java"
  VERBATIM)
add_custom_target(test_spy_probe ALL DEPENDS "${probe_dir}/FootholdSpyProbe.class" foothold_lcmtypes_jar)

add_test(NAME test_lcm_spy_decodes_foothold_channel
  COMMAND ${FOOTHOLD_NETNS_RUN} "${CMAKE_CURRENT_SOURCE_DIR}/test_spy.sh"
          $<TARGET_FILE:test_spy_publisher> "${probe_dir}"
          "${FOOTHOLD_LCM_JAR}:${JCHART2D_JAR}:${FOOTHOLD_LCMTYPES_JAR}"
          "${CMAKE_BINARY_DIR}/tests/lcm_spy.png")
set_tests_properties(test_lcm_spy_decodes_foothold_channel PROPERTIES TIMEOUT 90)
