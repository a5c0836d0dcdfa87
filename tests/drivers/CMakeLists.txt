add_executable(test_replay_source test_replay_source.cpp)
target_link_libraries(test_replay_source PRIVATE canopy_drivers opencv_imgcodecs GTest::gtest_main)
gtest_discover_tests(test_replay_source PROPERTIES LABELS "drivers;unit;tsan")

# Bumblebee2Source against the simulated camera; renders its scene with canopy_sim.
add_executable(test_bumblebee2_source test_bumblebee2_source.cpp)
target_link_libraries(test_bumblebee2_source PRIVATE canopy_drivers canopy_sim GTest::gtest_main)
gtest_discover_tests(test_bumblebee2_source PROPERTIES LABELS "drivers;unit" DISCOVERY_TIMEOUT 30)

# [source.camera] keys and makeSource() for kind = "sim" / "dc1394".
add_executable(test_camera_source_config test_camera_source_config.cpp)
target_link_libraries(test_camera_source_config PRIVATE canopy_service canopy_sim opencv_imgcodecs
                                                       GTest::gtest_main)
gtest_discover_tests(test_camera_source_config PROPERTIES LABELS "drivers;unit" DISCOVERY_TIMEOUT 30)
