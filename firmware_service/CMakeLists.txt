# firmware_service: canopyd and the tools that wire sources, perception and DDS together.
add_subdirectory(dds)

find_package(nlohmann_json 3 REQUIRED)
find_package(osrf_testing_tools_cpp REQUIRED)  # memory_tools: --count-allocations

# firmware_service/include on its own, for canopyd (the libc-only launcher).
add_library(canopy_service_headers INTERFACE)
target_include_directories(canopy_service_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# The config reader and what it calls, without DDS or systemd: part of
# canopy_service, and on its own the fuzz build's config and calibration targets.
add_library(canopy_service_config STATIC
  src/config.cpp
  src/config_schema.cpp
  src/pipeline_factory.cpp
  src/thread_table.cpp
)
target_link_libraries(canopy_service_config PUBLIC canopy_service_headers canopy_algo canopy_drivers
                                            PRIVATE tomlplusplus::tomlplusplus)

# Everything of the daemon but main(), so tests drive the real components.
add_library(canopy_service
  src/alloc_probe.cpp
  src/deadline_report.cpp
  src/engine.cpp
  src/latency_histogram.cpp
  src/preflight.cpp
  src/journal_sink.cpp
  src/supervisor.cpp
  src/systemd_notifier.cpp
  src/dds_sink.cpp
)
target_link_libraries(canopy_service
  PUBLIC canopy_service_config canopy_service_headers canopy_common canopy_algo canopy_drivers
         Threads::Threads
  PRIVATE canopy_dds tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json PkgConfig::SYSTEMD
          osrf_testing_tools_cpp::memory_tools)

# canopyd is a libc-only launcher that blocks the daemon's signals and
# execs canopyd-daemon (canopyd_launcher.cpp says why).
add_executable(canopyd-daemon src/canopyd_main.cpp)
target_link_libraries(canopyd-daemon PRIVATE canopy_service canopy_tool_cli)
add_executable(canopyd src/canopyd_launcher.cpp)
target_link_libraries(canopyd PRIVATE canopy_service_headers)
file(RELATIVE_PATH canopy_daemon_from_bindir ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_FULL_LIBEXECDIR}/canopy)
target_compile_definitions(canopyd PRIVATE CANOPY_DAEMON_FROM_BINDIR="${canopy_daemon_from_bindir}")
# Static: no shared library to load before the signals are blocked. Not
# under the sanitizers, whose runtimes do not link statically.
if(CANOPY_SANITIZE STREQUAL "")
  target_link_options(canopyd PRIVATE -static)
endif()
add_dependencies(canopyd canopyd-daemon)
install(TARGETS canopyd-daemon RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/canopy)

# The systemd journal catalog, generated from the event table (log_events.h).
set(CANOPY_CATALOG ${CMAKE_CURRENT_BINARY_DIR}/canopy.catalog)
add_custom_command(OUTPUT ${CANOPY_CATALOG}
  COMMAND canopyd --print-journal-catalog > ${CANOPY_CATALOG}
  DEPENDS canopyd
  COMMENT "journal catalog from canopyd's event table")
add_custom_target(canopy_catalog ALL DEPENDS ${CANOPY_CATALOG})
install(FILES ${CANOPY_CATALOG} DESTINATION lib/systemd/catalog)

add_executable(canopy-replay tools/canopy_replay.cpp)
target_link_libraries(canopy-replay PRIVATE canopy_service opencv_imgcodecs)

add_executable(canopy-record tools/canopy_record.cpp)
target_link_libraries(canopy-record PRIVATE canopy_service opencv_imgcodecs)

install(TARGETS canopyd canopy-replay canopy-record RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
add_subdirectory(tools)
