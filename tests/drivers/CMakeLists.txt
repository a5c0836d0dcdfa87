add_executable(test_replay_source test_replay_source.cpp)
target_link_libraries(test_replay_source PRIVATE canopy_drivers opencv_imgcodecs GTest::gtest_main)
gtest_discover_tests(test_replay_source PROPERTIES LABELS "drivers;unit;tsan")
