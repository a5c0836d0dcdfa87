# canopy-report: deadline reports -> summary and PNG plots (docs/operations.md).
# canopy-replay is defined in the parent CMakeLists (it needs canopy_service).
find_package(nlohmann_json 3 REQUIRED)

add_executable(canopy-report canopy_report.cpp)
target_link_libraries(canopy-report PRIVATE nlohmann_json::nlohmann_json
                      opencv_core opencv_imgproc opencv_imgcodecs)
install(TARGETS canopy-report RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The progress line of the long-running tools (header-only), and its test.
add_subdirectory(progress)
# canopy-replay and canopy-record are defined in the parent CMakeLists.
target_link_libraries(canopy-replay PRIVATE canopy_tool_progress)
target_link_libraries(canopy-record PRIVATE canopy_tool_progress)
