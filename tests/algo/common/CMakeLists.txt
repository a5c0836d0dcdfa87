# The bottom layer (algo/common, target canopy_common): each test links canopy_common only.
add_executable(test_spsc_ring test_spsc_ring.cpp)
target_link_libraries(test_spsc_ring PRIVATE canopy_common GTest::gtest_main Threads::Threads)
gtest_discover_tests(test_spsc_ring PROPERTIES LABELS tsan)

# posixCall (canopy/common/posix_call.h) on real calls, EINTR included.
add_executable(test_posix_call test_posix_call.cpp)
target_link_libraries(test_posix_call PRIVATE canopy_common GTest::gtest_main)
gtest_discover_tests(test_posix_call PROPERTIES LABELS unit)

# The bottom layer's vocabulary: stage table, source state, health sample.
add_executable(test_vocabulary test_vocabulary.cpp)
target_link_libraries(test_vocabulary PRIVATE canopy_common GTest::gtest_main)
gtest_discover_tests(test_vocabulary PROPERTIES LABELS "unit;service")

# The lock-free settings mailbox (supervisor -> capture thread).
add_executable(test_latest_value_mailbox test_latest_value_mailbox.cpp)
target_link_libraries(test_latest_value_mailbox PRIVATE canopy_common GTest::gtest_main)
gtest_discover_tests(test_latest_value_mailbox PROPERTIES LABELS "drivers;unit;tsan")

