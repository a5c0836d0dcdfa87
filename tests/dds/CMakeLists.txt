# DDS tests: real Cyclone DDS on loopback (deploy/cyclonedds-loopback.xml).
# Each executable owns a range of domain ids so parallel ctest runs never
# talk to each other: test_dds_pubsub 150-169, test_dds_view 170-179.
set(CANOPY_DDS_TEST_ENV "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml")

add_executable(test_dds_pubsub test_dds_pubsub.cpp)
target_link_libraries(test_dds_pubsub PRIVATE canopy_dds GTest::gtest_main)
gtest_discover_tests(test_dds_pubsub
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds ENVIRONMENT "${CANOPY_DDS_TEST_ENV}" TIMEOUT 60)

add_executable(test_dds_view test_dds_view.cpp)
target_link_libraries(test_dds_view PRIVATE canopy_dds canopy_map_image opencv_imgcodecs GTest::gtest)
target_compile_definitions(test_dds_view PRIVATE CANOPY_VIEW_PATH="$<TARGET_FILE:canopy-view>")
add_dependencies(test_dds_view canopy-view)
gtest_discover_tests(test_dds_view
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds ENVIRONMENT "${CANOPY_DDS_TEST_ENV}" TIMEOUT 60)

add_executable(test_map_image test_map_image.cpp)
target_link_libraries(test_map_image PRIVATE canopy_dds canopy_map_image GTest::gtest_main)
gtest_discover_tests(test_map_image DISCOVERY_TIMEOUT 30 PROPERTIES LABELS dds)
