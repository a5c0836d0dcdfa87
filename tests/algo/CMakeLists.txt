# Unit tests of the perception library (label: algo).
add_library(canopy_algo_testscene STATIC synthetic_scene.cpp)
target_include_directories(canopy_algo_testscene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(canopy_algo_testscene PUBLIC canopy_algo opencv_core opencv_imgproc)

add_executable(test_algo_disparity test_disparity.cpp)
target_link_libraries(test_algo_disparity PRIVATE canopy_algo_internals canopy_algo_testscene GTest::gtest_main)
gtest_discover_tests(test_algo_disparity PROPERTIES LABELS algo)

add_executable(test_algo_ground test_ground.cpp)
target_link_libraries(test_algo_ground PRIVATE canopy_algo canopy_algo_testscene GTest::gtest_main)
gtest_discover_tests(test_algo_ground PROPERTIES LABELS algo)

add_executable(test_algo_hazards test_hazards.cpp)
target_link_libraries(test_algo_hazards PRIVATE canopy_algo canopy_algo_testscene GTest::gtest_main)
gtest_discover_tests(test_algo_hazards PROPERTIES LABELS algo)

add_executable(test_algo_water test_water.cpp)
target_link_libraries(test_algo_water PRIVATE canopy_algo canopy_algo_testscene GTest::gtest_main)
gtest_discover_tests(test_algo_water PROPERTIES LABELS algo)

add_executable(test_algo_pipeline test_pipeline.cpp)
target_link_libraries(test_algo_pipeline PRIVATE canopy_algo canopy_algo_testscene GTest::gtest_main)
gtest_discover_tests(test_algo_pipeline PROPERTIES LABELS algo)

add_executable(test_algo_obstacle_clusterer test_obstacle_clusterer.cpp)
target_link_libraries(test_algo_obstacle_clusterer PRIVATE canopy_algo GTest::gtest_main)
gtest_discover_tests(test_algo_obstacle_clusterer PROPERTIES LABELS algo)

# Trunk detector: constructed ray-cast scenes plus one canopy-sim trunk.
add_executable(test_trunks test_trunks.cpp)
target_link_libraries(test_trunks PRIVATE canopy_algo canopy_sim_test_support GTest::gtest_main)
gtest_discover_tests(test_trunks PROPERTIES LABELS algo)

# Allocation test: counts malloc/realloc/calloc inside process() through the
# osrf_testing_tools_cpp interposer, which must be LD_PRELOADed.
# Not in sanitizer builds: ASan/TSan must be the first preloaded runtime.
find_package(osrf_testing_tools_cpp QUIET PATHS /usr/lib/x86_64-linux-gnu/osrf_testing_tools_cpp/cmake)
if(osrf_testing_tools_cpp_FOUND AND CANOPY_SANITIZE STREQUAL "")
  add_executable(test_algo_alloc test_alloc.cpp)
  target_link_libraries(test_algo_alloc PRIVATE canopy_algo canopy_algo_testscene
                        osrf_testing_tools_cpp::memory_tools GTest::gtest_main)
  get_target_property(canopy_memory_tools_env osrf_testing_tools_cpp::memory_tools
                      LIBRARY_PRELOAD_ENVIRONMENT_VARIABLE)
  add_test(NAME algo_process_allocations COMMAND test_algo_alloc)
  set_tests_properties(algo_process_allocations PROPERTIES LABELS algo ENVIRONMENT "${canopy_memory_tools_env}")
elseif(NOT osrf_testing_tools_cpp_FOUND)
  message(WARNING "osrf_testing_tools_cpp not found: the algo allocation test is not built")
endif()
add_subdirectory(common)
