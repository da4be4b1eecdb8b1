# Consumers of sfcnet: out of tree against an installed package,
#   cmake -S cpp/examples -B build -DCMAKE_PREFIX_PATH=/where/sfcnet/is/installed
# or in the tree with -DSFCNET_BUILD_EXAMPLES=ON at the root.
cmake_minimum_required(VERSION 3.19)
project(sfcnet_examples LANGUAGES C CXX)

if(NOT TARGET sfcnet::sfcnet)
  find_package(sfcnet 0.2 REQUIRED)
endif()

add_executable(detect_c detect.c)
target_link_libraries(detect_c PRIVATE sfcnet::sfcnet)

add_executable(detect_cxx detect_cxx.cpp)
set_target_properties(detect_cxx PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_link_libraries(detect_cxx PRIVATE sfcnet::sfcnet)

if(TARGET sfcnet::pcl)
  add_executable(pcl_filter pcl_filter.cpp)
  set_target_properties(pcl_filter PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  target_link_libraries(pcl_filter PRIVATE sfcnet::pcl)
endif()
