# procman tests. The library tests run real processes but no LCM; test_procman_two_host runs
# the deputy and sheriff executables in two network namespaces joined by a link it controls.
add_executable(procman-test-helper test_helper.cpp)
add_executable(procman-lossy-link lossy_link.cpp)

foothold_add_gtest(test_procman_config SOURCES test_config.cpp LIBS foothold_procman TIMEOUT 30)
foothold_add_gtest(test_procman_exec_string SOURCES test_exec_string.cpp LIBS foothold_procman TIMEOUT 30)
foothold_add_gtest(test_procman_proc_info SOURCES test_proc_info.cpp LIBS foothold_procman TIMEOUT 30)
foothold_add_gtest(test_procman_reconciler SOURCES test_reconciler.cpp LIBS foothold_procman TIMEOUT 30)
foothold_add_gtest(test_procman_deputy SOURCES test_deputy.cpp LIBS foothold_procman TIMEOUT 60)
add_dependencies(test_procman_deputy procman-test-helper)
foothold_add_gtest(test_procman_sheriff SOURCES test_sheriff.cpp LIBS foothold_procman TIMEOUT 60)
add_dependencies(test_procman_sheriff procman-test-helper)

add_test(NAME test_procman_two_host
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/two_host_test.sh" "${CMAKE_BINARY_DIR}/bin"
          "${CMAKE_CURRENT_SOURCE_DIR}/two_host.pmd")
set_tests_properties(test_procman_two_host PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
foothold_add_gtest(test_procman_lcm_convert SOURCES test_lcm_convert.cpp LIBS foothold_procman_lcm TIMEOUT 30)
