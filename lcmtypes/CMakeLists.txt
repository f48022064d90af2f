# Generates C++ headers and a Java jar from every .lcm file at build time.
# C++: target foothold_lcmtypes (header-only, include <bot_core/pose_t.hpp> etc.).
# Java: build/lcmtypes/foothold_lcmtypes.jar, for lcm-spy (see `./foothold spy`).

find_program(LCM_GEN lcm-gen REQUIRED)
find_file(LCM_JAR lcm.jar PATHS /usr/share/java /usr/local/share/java REQUIRED)

file(GLOB_RECURSE FOOTHOLD_LCM_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.lcm")
list(SORT FOOTHOLD_LCM_FILES)

set(cpp_dir "${CMAKE_CURRENT_BINARY_DIR}/cpp")
set(java_dir "${CMAKE_CURRENT_BINARY_DIR}/java")
set(hpp_outputs "")
set(java_outputs "")
foreach(lcm_file ${FOOTHOLD_LCM_FILES})
  get_filename_component(type_name "${lcm_file}" NAME_WE)
  get_filename_component(package_dir "${lcm_file}" DIRECTORY)
  get_filename_component(package "${package_dir}" NAME)
  list(APPEND hpp_outputs "${cpp_dir}/${package}/${type_name}.hpp")
  list(APPEND java_outputs "${java_dir}/${package}/${type_name}.java")
endforeach()

add_custom_command(
  OUTPUT ${hpp_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory "${cpp_dir}"
  COMMAND ${LCM_GEN} --cpp --cpp-std c++11 --cpp-hpath "${cpp_dir}" ${FOOTHOLD_LCM_FILES}
  DEPENDS ${FOOTHOLD_LCM_FILES}
  COMMENT "lcm-gen: C++ headers for ${CMAKE_CURRENT_SOURCE_DIR}"
  VERBATIM)

add_custom_command(
  OUTPUT ${java_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory "${java_dir}"
  COMMAND ${LCM_GEN} --java --jpath "${java_dir}" ${FOOTHOLD_LCM_FILES}
  DEPENDS ${FOOTHOLD_LCM_FILES}
  COMMENT "lcm-gen: Java sources for ${CMAKE_CURRENT_SOURCE_DIR}"
  VERBATIM)

add_custom_target(foothold_lcmtypes_generate DEPENDS ${hpp_outputs})
add_library(foothold_lcmtypes INTERFACE)
add_dependencies(foothold_lcmtypes foothold_lcmtypes_generate)
target_include_directories(foothold_lcmtypes INTERFACE "${cpp_dir}")
target_link_libraries(foothold_lcmtypes INTERFACE PkgConfig::LCM)

set(CMAKE_JAVA_COMPILE_FLAGS -nowarn -encoding UTF-8)
add_jar(foothold_lcmtypes_jar
  SOURCES ${java_outputs}
  INCLUDE_JARS "${LCM_JAR}"
  OUTPUT_NAME foothold_lcmtypes)
set(FOOTHOLD_LCMTYPES_JAR "${CMAKE_CURRENT_BINARY_DIR}/foothold_lcmtypes.jar" CACHE INTERNAL "")
set(FOOTHOLD_LCM_JAR "${LCM_JAR}" CACHE INTERNAL "")
