# stereo-filter: disparity speckle (small connected component) removal (issue 4).
# calib3d for cv::filterSpeckles, which the bench and tests measure our labelling against.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)

add_library(foothold_stereo_filter
  src/speckle_filter.cpp
  src/frame_filter.cpp
  src/quality.cpp)
target_include_directories(foothold_stereo_filter PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(foothold_stereo_filter PUBLIC foothold_common_image foothold_common_pcl
  opencv_calib3d)

add_executable(stereo-filter main.cpp)
target_link_libraries(stereo-filter PRIVATE foothold_stereo_filter)

add_executable(stereo-filter-bench bench.cpp)
target_link_libraries(stereo-filter-bench PRIVATE foothold_stereo_filter ZLIB::ZLIB)
