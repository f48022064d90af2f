# Tests: one GoogleTest executable per module, run through CTest.
#
# foothold_add_gtest(NAME SOURCES a.cpp ... LIBS lib ... [NETNS] [TIMEOUT s] [LABELS l ...])
#   Test sources can include "process.hpp" (tests/support/) to run real executables and
#   "drc_messages.hpp" for hand-built DRC planning messages.
#   NETNS runs the test inside a private network namespace (scripts/netns-run): lo up,
#   multicast routed on lo, LCM_DEFAULT_URL with ttl=0. Every test that opens LCM uses it,
#   so no test traffic ever leaves the machine.
set(FOOTHOLD_NETNS_RUN "${CMAKE_SOURCE_DIR}/scripts/netns-run")
set(FOOTHOLD_TEST_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
  "The shared real data (terrain_med.pcd, IHMC region sets)")

function(foothold_add_gtest name)
  cmake_parse_arguments(T "NETNS" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main Threads::Threads)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_FUNCTION_LIST_DIR}/support")
  target_compile_definitions(${name} PRIVATE
    FOOTHOLD_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    FOOTHOLD_BINARY_DIR="${CMAKE_BINARY_DIR}"
    FOOTHOLD_TEST_DATA_DIR="${FOOTHOLD_TEST_DATA_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")
  if(T_NETNS)
    add_test(NAME ${name} COMMAND ${FOOTHOLD_NETNS_RUN} $<TARGET_FILE:${name}>)
  else()
    add_test(NAME ${name} COMMAND ${name})
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT}
    ENVIRONMENT "FOOTHOLD_CONFIG=${CMAKE_SOURCE_DIR}/config;FOOTHOLD_BIN=${CMAKE_BINARY_DIR}/bin")
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()

add_subdirectory(lcmtypes)
add_subdirectory(common)
add_subdirectory(spy)
if(TARGET foothold_common_terrain AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/terrain/CMakeLists.txt")
  add_subdirectory(terrain)
endif()
if(NOT FOOTHOLD_ONLY)
  add_subdirectory(demo)
endif()
foreach(module ${FOOTHOLD_MODULES})
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()
