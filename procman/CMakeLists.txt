# procman: the deputy and the sheriff. The library knows nothing of LCM (processes, /proc,
# the config grammar, the deputy's and the sheriff's decisions); the two mains are the LCM glue.
add_library(foothold_procman
  src/config.cpp
  src/exec_string.cpp
  src/proc_info.cpp
  src/process.cpp
  src/reconciler.cpp
  src/deputy_core.cpp
  src/sheriff_model.cpp
  src/script_engine.cpp)
target_include_directories(foothold_procman PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(foothold_procman PUBLIC util)

add_library(foothold_procman_lcm src/lcm_convert.cpp)
target_link_libraries(foothold_procman_lcm PUBLIC foothold_procman foothold_common foothold_lcmtypes)

add_executable(procman-deputy deputy_main.cpp)
target_link_libraries(procman-deputy PRIVATE foothold_procman_lcm)

add_executable(procman-sheriff sheriff_main.cpp)
target_link_libraries(procman-sheriff PRIVATE foothold_procman_lcm)
