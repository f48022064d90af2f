# foothold: one build for the whole constellation (see ../shared/ARCHITECTURE.md).
cmake_minimum_required(VERSION 3.16)

# C is enabled on purpose: PCL's CMake config pulls in VTK, whose MPI target is only found
# when the C language is on.
project(foothold VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# Every executable lands in build/bin so procman configs and tests find them in one place.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(FOOTHOLD_CONFIG_DIR "${CMAKE_SOURCE_DIR}/config")

find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_package(Threads REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(ZLIB REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
# Only the PCL components foothold uses: each one costs configure time (VTK comes along).
find_package(PCL 1.10 REQUIRED COMPONENTS common io)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Java 11 COMPONENTS Development REQUIRED)
include(UseJava)

enable_testing()

add_subdirectory(lcmtypes)
add_subdirectory(common)

# Every service folder (and procman) carries its own CMakeLists.txt, and its tests live in
# tests/<folder>/. FOOTHOLD_ONLY (a list of folder names, e.g. "footstep_planner;procman")
# restricts the build to those, for working on one service without building the rest.
set(FOOTHOLD_ONLY "" CACHE STRING "Build only these service folders (empty: all)")
file(GLOB FOOTHOLD_SERVICE_LISTS CONFIGURE_DEPENDS
  "${CMAKE_SOURCE_DIR}/services/*/CMakeLists.txt" "${CMAKE_SOURCE_DIR}/procman/CMakeLists.txt")
list(SORT FOOTHOLD_SERVICE_LISTS)
set(FOOTHOLD_MODULES "")
foreach(service_list ${FOOTHOLD_SERVICE_LISTS})
  get_filename_component(service_dir "${service_list}" DIRECTORY)
  get_filename_component(service_name "${service_dir}" NAME)
  if(FOOTHOLD_ONLY AND NOT service_name IN_LIST FOOTHOLD_ONLY)
    continue()
  endif()
  add_subdirectory("${service_dir}")
  list(APPEND FOOTHOLD_MODULES "${service_name}")
endforeach()

add_subdirectory(tests)
