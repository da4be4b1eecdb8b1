# sfcnet's native layer: the Rust library built by cargo (C ABI and C++ API), the PCL filters,
# and the installable CMake package (find_package(sfcnet) gives sfcnet::sfcnet and sfcnet::pcl).
#
#   cmake -S . -B build -DCMAKE_BUILD_TYPE=Release && cmake --build build -j2
#   cmake --install build --prefix /where/to/install
#
# Options: SFCNET_WITH_PCL (the PCL filters), BUILD_TESTING (the C/C++ tests and the PCL
# cross-check tool, run by ctest), SFCNET_BUILD_EXAMPLES (the programs in cpp/examples),
# SFCNET_CARGO_FEATURES (cargo features of the library). cargo's target directory is
# $CARGO_TARGET_DIR when set, else target/ (SFCNET_CARGO_TARGET_DIR overrides both).
cmake_minimum_required(VERSION 3.19)
project(sfcnet VERSION 0.2.0 LANGUAGES C CXX)

option(SFCNET_WITH_PCL "Build the PCL filters (sfcnet::pcl)" ON)
option(BUILD_TESTING "Build the C/C++ tests and the PCL cross-check tool" OFF)
option(SFCNET_BUILD_EXAMPLES "Build the example programs of cpp/examples" OFF)
if(NOT CMAKE_RUNTIME_OUTPUT_DIRECTORY)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
endif()

set(SFCNET_ROOT "${CMAKE_CURRENT_SOURCE_DIR}")
include(cmake/SfcnetRustLibrary.cmake)

# The PCL filters, instantiated for the common point types.
if(SFCNET_WITH_PCL)
  find_package(PCL 1.13 REQUIRED COMPONENTS common io sample_consensus segmentation search surface)
  add_library(sfcnet_pcl STATIC cpp/src/sfcnet_pcl.cpp)
  set_target_properties(sfcnet_pcl PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON EXPORT_NAME pcl)
  target_include_directories(sfcnet_pcl PUBLIC $<BUILD_INTERFACE:${SFCNET_ROOT}/include>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}> ${PCL_INCLUDE_DIRS})
  target_compile_definitions(sfcnet_pcl PUBLIC ${PCL_DEFINITIONS})
  target_link_libraries(sfcnet_pcl PUBLIC sfcnet::sfcnet ${PCL_LIBRARIES})
  add_library(sfcnet::pcl ALIAS sfcnet_pcl)
endif()

if(BUILD_TESTING)
  enable_testing()
  add_subdirectory(cpp/tests)
endif()
if(SFCNET_BUILD_EXAMPLES)
  add_subdirectory(cpp/examples)
endif()

# Installation: the headers, the static libraries and the package files, nothing else.
include(CMakePackageConfigHelpers)
install(DIRECTORY "${SFCNET_ROOT}/include/sfcnet" DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES "${SFCNET_STATIC_LIB}" DESTINATION ${CMAKE_INSTALL_LIBDIR})
# cxx's generated headers are symlinks into cargo's build tree: install their contents.
install(CODE "
  file(COPY \"${SFCNET_CXXBRIDGE_DIR}/sfcnet/src/frontends/cxx_bridge.rs.h\"
       DESTINATION \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_INCLUDEDIR}/sfcnet/src/frontends\" FOLLOW_SYMLINK_CHAIN)
  file(COPY \"${SFCNET_CXXBRIDGE_DIR}/rust/cxx.h\"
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
