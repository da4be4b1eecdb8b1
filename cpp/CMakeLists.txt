# Native tests of sfcnet's C ABI (run by scripts/test.sh through ctest).
cmake_minimum_required(VERSION 3.19)
project(sfcnet_native LANGUAGES C)

get_filename_component(SFCNET_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
include("${SFCNET_ROOT}/cmake/SfcnetRustLibrary.cmake")

enable_testing()
add_executable(test_c_abi tests/test_c_abi.c)
set_target_properties(test_c_abi PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_compile_options(test_c_abi PRIVATE -Wall -Wextra -Werror)
target_link_libraries(test_c_abi PRIVATE sfcnet::sfcnet)
add_test(NAME c_abi COMMAND test_c_abi)
