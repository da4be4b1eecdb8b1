# The native tests (ctest) and PCL's own RANSAC, the independent implementation that
# tests/pcl_crosscheck.rs compares sfcnet's primitives with.
add_executable(test_c_abi test_c_abi.c)
set_target_properties(test_c_abi PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_compile_options(test_c_abi PRIVATE -Wall -Wextra -Werror)
target_link_libraries(test_c_abi PRIVATE sfcnet::sfcnet)
add_test(NAME c_abi COMMAND test_c_abi)

# The C++ API through cxx.
add_executable(test_cxx test_cxx.cpp)
set_target_properties(test_cxx PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_link_libraries(test_cxx PRIVATE sfcnet::sfcnet)
add_test(NAME cxx_api COMMAND test_cxx)

# Concurrency through the C ABI and the C++ API at once.
find_package(Threads REQUIRED)
add_executable(test_threads test_threads.cpp)
set_target_properties(test_threads PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_link_libraries(test_threads PRIVATE sfcnet::sfcnet Threads::Threads)
add_test(NAME threads COMMAND test_threads)

if(SFCNET_WITH_PCL)
  add_executable(ransac_pcl ransac_pcl.cpp)
  set_target_properties(ransac_pcl PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  target_include_directories(ransac_pcl PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(ransac_pcl PRIVATE ${PCL_DEFINITIONS})
  target_link_libraries(ransac_pcl PRIVATE ${PCL_LIBRARIES})

  find_package(GTest REQUIRED)
  add_executable(test_pcl_filters test_pcl_filters.cpp)
  set_target_properties(test_pcl_filters PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  target_compile_definitions(test_pcl_filters PRIVATE
    SFCNET_CLI="${SFCNET_CARGO_TARGET_DIR}/release/sfcnet" SFCNET_EXAMPLE="${SFCNET_ROOT}/examples/data/part.ply")
  target_link_libraries(test_pcl_filters PRIVATE sfcnet_pcl GTest::gtest GTest::gtest_main)
  add_test(NAME pcl_filters COMMAND test_pcl_filters)
endif()
