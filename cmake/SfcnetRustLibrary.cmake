# Builds the sfcnet Rust static library (and the CLI, used by the tests) with cargo and exposes
# the library as the target sfcnet::sfcnet (C ABI: include/sfcnet/sfcnet.h). Cargo runs on every
# build and is a no-op when nothing changed; after `cargo fetch` it needs no network.
#
# Input: SFCNET_ROOT, the crate's root directory. cargo's target directory is
# SFCNET_CARGO_TARGET_DIR: $CARGO_TARGET_DIR when set (relative to SFCNET_ROOT, as cargo reads
# it), else SFCNET_ROOT/target.
include_guard(GLOBAL)
include(GNUInstallDirs)
find_package(Threads REQUIRED)
find_program(SFCNET_CARGO cargo REQUIRED)

if(DEFINED ENV{CARGO_TARGET_DIR} AND NOT "$ENV{CARGO_TARGET_DIR}" STREQUAL "")
  get_filename_component(_sfcnet_target "$ENV{CARGO_TARGET_DIR}" ABSOLUTE BASE_DIR "${SFCNET_ROOT}")
else()
  set(_sfcnet_target "${SFCNET_ROOT}/target")
endif()
set(SFCNET_CARGO_TARGET_DIR "${_sfcnet_target}" CACHE PATH "cargo's target directory")
set(SFCNET_STATIC_NAME "${CMAKE_STATIC_LIBRARY_PREFIX}sfcnet${CMAKE_STATIC_LIBRARY_SUFFIX}")
set(SFCNET_STATIC_LIB "${SFCNET_CARGO_TARGET_DIR}/release/${SFCNET_STATIC_NAME}")
set(SFCNET_CXXBRIDGE_DIR "${SFCNET_CARGO_TARGET_DIR}/cxxbridge")
# Extra cargo features of the library (e.g. `ndarray`, burn's second CPU backend); the test
# script builds everything with the same features, so cargo compiles the crate graph once.
set(SFCNET_CARGO_FEATURES "" CACHE STRING "cargo features of the Rust library, comma-separated")
set(SFCNET_FEATURE_ARGS "")
if(SFCNET_CARGO_FEATURES)
  set(SFCNET_FEATURE_ARGS --features "${SFCNET_CARGO_FEATURES}")
endif()
add_custom_target(sfcnet_cargo_build ALL
  COMMAND "${CMAKE_COMMAND}" -E env "CARGO_TARGET_DIR=${SFCNET_CARGO_TARGET_DIR}"
          "${SFCNET_CARGO}" build --release --lib --bins --locked ${SFCNET_FEATURE_ARGS}
  WORKING_DIRECTORY "${SFCNET_ROOT}"
  BYPRODUCTS "${SFCNET_STATIC_LIB}"
  COMMENT "cargo build --release --lib --bins (sfcnet)"
  USES_TERMINAL)

add_library(sfcnet_c INTERFACE)
set_target_properties(sfcnet_c PROPERTIES EXPORT_NAME sfcnet)
# include/ for the C ABI and the PCL headers; cargo's cxxbridge/ for the cxx bridge's generated
# headers (`sfcnet/src/frontends/cxx_bridge.rs.h`, `rust/cxx.h`), which are installed beside them.
target_include_directories(sfcnet_c INTERFACE
  $<BUILD_INTERFACE:${SFCNET_ROOT}/include>
  $<BUILD_INTERFACE:${SFCNET_CXXBRIDGE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The Rust standard library needs pthread, dl and libm from the C side; the cxx bridge's C++
# glue, bundled in the same archive, needs libstdc++ (C programs link it too).
target_link_libraries(sfcnet_c INTERFACE
  $<BUILD_INTERFACE:${SFCNET_STATIC_LIB}>
  $<INSTALL_INTERFACE:$<INSTALL_PREFIX>/${CMAKE_INSTALL_LIBDIR}/${SFCNET_STATIC_NAME}>
  Threads::Threads ${CMAKE_DL_LIBS} m stdc++)
add_dependencies(sfcnet_c sfcnet_cargo_build)
add_library(sfcnet::sfcnet ALIAS sfcnet_c)
