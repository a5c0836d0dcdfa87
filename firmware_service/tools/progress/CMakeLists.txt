# canopy_tool_progress: the progress line of the long-running offline tools
# (header-only; canopy-sim, canopy-replay, canopy-record, canopy-eval).
add_library(canopy_tool_progress INTERFACE)
target_include_directories(canopy_tool_progress INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

add_executable(test_tool_progress test/test_progress.cpp)
target_link_libraries(test_tool_progress PRIVATE canopy_tool_progress GTest::gtest_main)
gtest_discover_tests(test_tool_progress PROPERTIES LABELS unit)
