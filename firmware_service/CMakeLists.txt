# firmware_service: canopyd and the tools that wire sources, perception and DDS together.
add_subdirectory(dds)

find_package(nlohmann_json 3 REQUIRED)

# Everything of the daemon but main(), so tests drive the real components.
add_library(canopy_service
  src/alloc_probe.cpp
  src/config.cpp
  src/deadline_report.cpp
  src/engine.cpp
  src/latency_histogram.cpp
  src/pipeline_factory.cpp
  src/preflight.cpp
  src/supervisor.cpp
  src/systemd_notifier.cpp
  src/thread_table.cpp
  src/dds_sink.cpp
)
target_include_directories(canopy_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(canopy_service SYSTEM PRIVATE /usr/include/osrf_testing_tools_cpp/..)
target_link_libraries(canopy_service
  PUBLIC canopy_algo canopy_drivers Threads::Threads
  PRIVATE canopy_dds tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json PkgConfig::SYSTEMD
          /usr/lib/x86_64-linux-gnu/libosrf_memory_tools.so)

add_executable(canopyd src/canopyd_main.cpp)
target_link_libraries(canopyd PRIVATE canopy_service)

add_executable(canopy-replay tools/canopy_replay.cpp)
target_link_libraries(canopy-replay PRIVATE canopy_service opencv_imgcodecs)

add_executable(canopy-record tools/canopy_record.cpp)
target_link_libraries(canopy-record PRIVATE canopy_service opencv_imgcodecs)

install(TARGETS canopyd canopy-replay canopy-record RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
add_subdirectory(tools)
