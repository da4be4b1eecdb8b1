# sfcnet's native layer: the C library (cargo-built), the PCL filters, their tests, and the
# installable CMake package (find_package(sfcnet) gives sfcnet::sfcnet and sfcnet::pcl).
cmake_minimum_required(VERSION 3.19)
project(sfcnet VERSION 0.2.0 LANGUAGES C CXX)

get_filename_component(SFCNET_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
include("${SFCNET_ROOT}/cmake/SfcnetRustLibrary.cmake")

enable_testing()
add_executable(test_c_abi tests/test_c_abi.c)
set_target_properties(test_c_abi PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_compile_options(test_c_abi PRIVATE -Wall -Wextra -Werror)
target_link_libraries(test_c_abi PRIVATE sfcnet::sfcnet)
add_test(NAME c_abi COMMAND test_c_abi)

# The C++ API through cxx.
add_executable(test_cxx tests/test_cxx.cpp)
set_target_properties(test_cxx PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_link_libraries(test_cxx PRIVATE sfcnet::sfcnet)
add_test(NAME cxx_api COMMAND test_cxx)

# Concurrency through the C ABI and the C++ API at once.
find_package(Threads REQUIRED)
add_executable(test_threads tests/test_threads.cpp)
set_target_properties(test_threads PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_link_libraries(test_threads PRIVATE sfcnet::sfcnet Threads::Threads)
add_test(NAME threads COMMAND test_threads)

# PCL's own RANSAC, an independent implementation that tests/pcl_crosscheck.rs compares with.
option(SFCNET_WITH_PCL "Build the PCL cross-check tools" ON)
if(SFCNET_WITH_PCL)
  find_package(PCL 1.13 REQUIRED COMPONENTS common io sample_consensus segmentation search surface)
  add_executable(ransac_pcl tests/ransac_pcl.cpp)
  set_target_properties(ransac_pcl PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  target_include_directories(ransac_pcl PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(ransac_pcl PRIVATE ${PCL_DEFINITIONS})
  target_link_libraries(ransac_pcl PRIVATE ${PCL_LIBRARIES})

  # The PCL filters, instantiated for the common point types.
  add_library(sfcnet_pcl STATIC src/sfcnet_pcl.cpp)
  set_target_properties(sfcnet_pcl PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  set_target_properties(sfcnet_pcl PROPERTIES EXPORT_NAME pcl)
  target_include_directories(sfcnet_pcl PUBLIC $<BUILD_INTERFACE:${SFCNET_ROOT}/include>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}> ${PCL_INCLUDE_DIRS})
  target_compile_definitions(sfcnet_pcl PUBLIC ${PCL_DEFINITIONS})
  target_link_libraries(sfcnet_pcl PUBLIC sfcnet::sfcnet ${PCL_LIBRARIES})

  find_package(GTest REQUIRED)
  add_executable(test_pcl_filters tests/test_pcl_filters.cpp)
  set_target_properties(test_pcl_filters PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  target_compile_definitions(test_pcl_filters PRIVATE
    SFCNET_CLI="${SFCNET_ROOT}/target/release/sfcnet" SFCNET_EXAMPLE="${SFCNET_ROOT}/examples/data/part.ply")
  target_link_libraries(test_pcl_filters PRIVATE sfcnet_pcl GTest::gtest GTest::gtest_main)
  add_test(NAME pcl_filters COMMAND test_pcl_filters)
endif()

# Installation: headers, the static libraries, and the package files.
include(CMakePackageConfigHelpers)
install(DIRECTORY "${SFCNET_ROOT}/include/sfcnet" DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES "${SFCNET_STATIC_LIB}" DESTINATION ${CMAKE_INSTALL_LIBDIR})
# cxx's generated headers are symlinks into cargo's build tree: install their contents.
install(CODE "
  file(COPY \"${SFCNET_ROOT}/target/cxxbridge/sfcnet/src/cxx_bridge.rs.h\"
       DESTINATION \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_INCLUDEDIR}/sfcnet/src\" FOLLOW_SYMLINK_CHAIN)
  file(COPY \"${SFCNET_ROOT}/target/cxxbridge/rust/cxx.h\"
       DESTINATION \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_INCLUDEDIR}/rust\" FOLLOW_SYMLINK_CHAIN)")
set(SFCNET_EXPORTED sfcnet_c)
if(SFCNET_WITH_PCL)
  list(APPEND SFCNET_EXPORTED sfcnet_pcl)
endif()
install(TARGETS ${SFCNET_EXPORTED} EXPORT sfcnetTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT sfcnetTargets NAMESPACE sfcnet:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sfcnet)
set(SFCNET_PACKAGE_WITH_PCL ${SFCNET_WITH_PCL})
configure_package_config_file("${SFCNET_ROOT}/cmake/sfcnetConfig.cmake.in" "${CMAKE_CURRENT_BINARY_DIR}/sfcnetConfig.cmake"
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sfcnet)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/sfcnetConfigVersion.cmake" COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/sfcnetConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/sfcnetConfigVersion.cmake"
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sfcnet)
