# DDS tests: real Cyclone DDS on loopback (deploy/cyclonedds-loopback.xml).
# Every test's domain id comes from tests/dds_domains.cmake, so parallel
# ctest runs never talk to each other.
set(CANOPY_DDS_TEST_ENV "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml")

add_executable(test_dds_pubsub test_dds_pubsub.cpp)
target_link_libraries(test_dds_pubsub PRIVATE canopy_test_dds_domains canopy_dds GTest::gtest_main)
gtest_discover_tests(test_dds_pubsub
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds ENVIRONMENT "${CANOPY_DDS_TEST_ENV}" TIMEOUT 60)

add_executable(test_dds_view test_dds_view.cpp)
target_link_libraries(test_dds_view PRIVATE canopy_test_dds_domains canopy_dds canopy_map_image opencv_imgcodecs GTest::gtest)
target_compile_definitions(test_dds_view PRIVATE CANOPY_VIEW_PATH="$<TARGET_FILE:canopy-view>")
add_dependencies(test_dds_view canopy-view)
gtest_discover_tests(test_dds_view
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds ENVIRONMENT "${CANOPY_DDS_TEST_ENV}" TIMEOUT 60)

find_package(nlohmann_json 3 REQUIRED)
add_executable(test_dds_objects test_dds_objects.cpp)
target_link_libraries(test_dds_objects PRIVATE canopy_test_dds_domains canopy_dds nlohmann_json::nlohmann_json opencv_imgcodecs
                                               GTest::gtest_main)
target_compile_definitions(test_dds_objects PRIVATE CANOPY_VIEW_PATH="$<TARGET_FILE:canopy-view>")
add_dependencies(test_dds_objects canopy-view)
gtest_discover_tests(test_dds_objects
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds ENVIRONMENT "${CANOPY_DDS_TEST_ENV}" TIMEOUT 60)

# Shared memory (iceoryx): the tests start and stop iox-roudi themselves, so
# they run one at a time; the daemon case needs canopyd and the test sequence.
add_executable(test_dds_shm test_dds_shm.cpp)
target_link_libraries(test_dds_shm PRIVATE canopy_test_dds_domains canopy_dds GTest::gtest_main)
target_compile_definitions(test_dds_shm PRIVATE
  CANOPY_DDS_BENCH_PATH="$<TARGET_FILE:canopy-dds-bench>"
  CANOPYD_PATH="$<TARGET_FILE:canopyd>"
  CANOPY_TEST_SEQ="${CANOPY_TEST_SEQ}"
  CANOPY_ROUDI_CONFIG="${PROJECT_SOURCE_DIR}/deploy/roudi.toml")
add_dependencies(test_dds_shm canopy-dds-bench canopyd)
gtest_discover_tests(test_dds_shm
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds ENVIRONMENT "${CANOPY_DDS_TEST_ENV}" TIMEOUT 120
             RESOURCE_LOCK iceoryx FIXTURES_REQUIRED seq_small)

add_executable(test_map_image test_map_image.cpp)
target_link_libraries(test_map_image PRIVATE canopy_dds canopy_map_image GTest::gtest_main)
gtest_discover_tests(test_map_image DISCOVERY_TIMEOUT 30 PROPERTIES LABELS dds)

# ROS 2 compatibility: ros2-grid-probe is a ROS 2-shaped subscriber built
# from ros2/ros2_reference.idl only (not canopy_dds); test_dds_ros2 runs
# the Publisher and spawns it. Domain ids 180-184.
add_subdirectory(ros2)
add_executable(ros2-grid-probe ros2_grid_probe.cpp)
target_link_libraries(ros2-grid-probe PRIVATE canopy_ros2_reference_idl CycloneDDS::ddsc canopy_tool_cli)
set_target_properties(ros2-grid-probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
# It does not link canopy_dds, so it takes Cyclone's TSan suppressions on their own.
target_link_libraries(ros2-grid-probe PRIVATE canopy_tsan_suppressions)

add_executable(test_dds_ros2 test_dds_ros2.cpp)
target_link_libraries(test_dds_ros2 PRIVATE canopy_test_dds_domains canopy_dds GTest::gtest_main)
target_compile_definitions(test_dds_ros2 PRIVATE CANOPY_ROS2_PROBE_PATH="$<TARGET_FILE:ros2-grid-probe>")
add_dependencies(test_dds_ros2 ros2-grid-probe)
gtest_discover_tests(test_dds_ros2
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds ENVIRONMENT "${CANOPY_DDS_TEST_ENV}" TIMEOUT 60)

# A 5-sample smoke run of the benchmark (not a measurement): it must find
# the child subscriber and deliver every sample on every topic.
add_test(NAME canopy_dds_bench_smoke
  COMMAND $<TARGET_FILE:canopy-dds-bench> --samples 5 --domain ${CANOPY_DOMAIN_DDS_BENCH_SMOKE})
set_tests_properties(canopy_dds_bench_smoke PROPERTIES
  LABELS "bench;dds" ENVIRONMENT "${CANOPY_DDS_TEST_ENV}" TIMEOUT 60
  RUN_SERIAL TRUE)  # a latency benchmark: nothing else may load the machine meanwhile
