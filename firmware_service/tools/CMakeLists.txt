# canopy-report: deadline reports -> summary and PNG plots (docs/operations.md).
# canopy-replay is defined in the parent CMakeLists (it needs canopy_service).
find_package(nlohmann_json 3 REQUIRED)

# canopy_report: the reader, the summary and the plots (on one plotting
# helper, report_canvas); canopy-report's main only wires them.
add_library(canopy_report STATIC report_data.cpp report_reader.cpp report_summary.cpp
                                 report_canvas.cpp report_plots.cpp)
target_include_directories(canopy_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(canopy_report PUBLIC canopy_common
                      PRIVATE nlohmann_json::nlohmann_json opencv_core opencv_imgproc
                              opencv_imgcodecs)
add_executable(canopy-report canopy_report.cpp)
target_link_libraries(canopy-report PRIVATE canopy_report canopy_tool_cli)
install(TARGETS canopy-report RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The progress line of the long-running tools (header-only), and its test.
add_subdirectory(progress)
# The command-line parser of every tool (CLI11, header-only).
add_subdirectory(cli)
# canopy-replay and canopy-record are defined in the parent CMakeLists.
target_link_libraries(canopy-replay PRIVATE canopy_tool_progress canopy_tool_cli)
target_link_libraries(canopy-record PRIVATE canopy_tool_progress canopy_tool_cli)
