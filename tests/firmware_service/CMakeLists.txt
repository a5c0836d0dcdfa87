# One label per test (gtest_discover_tests splits a quoted list): service,
# integration, alloc (normal builds only), tsan (also run in the TSan pass).
set(CANOPY_OSRF_INTERPOSE /usr/lib/x86_64-linux-gnu/libosrf_memory_tools_interpose.so)

# GCC 12 with -fsanitize=address reports std::regex's own std::function members as
# maybe-uninitialized (a false positive inside libstdc++); only this file uses std::regex here.
set_source_files_properties(test_config_docs.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
add_executable(test_service_units test_latency_histogram.cpp test_config.cpp test_config_docs.cpp
               test_deadline_blame.cpp)
target_link_libraries(test_service_units PRIVATE canopy_service GTest::gtest_main)
target_compile_definitions(test_service_units PRIVATE
  CANOPY_SHIPPED_CONFIG="${PROJECT_SOURCE_DIR}/deploy/config/canopyd.toml"
  CANOPY_CONFIG_DOC="${PROJECT_SOURCE_DIR}/docs/config.md")
gtest_discover_tests(test_service_units PROPERTIES LABELS service)

# Multi-process tests against the real canopyd, real NOTIFY_SOCKET, real DDS.
# Paths are compiled in (process_harness.h); the environment can override them.
set(CANOPY_DAEMON_TEST_DEFS
    CANOPY_DEFAULT_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    CANOPY_DEFAULT_TEST_SEQ="${CANOPY_TEST_SEQ}"
    CANOPY_DEFAULT_CYCLONEDDS_URI="${CANOPY_LOOPBACK_URI}"
    CANOPY_DEFAULT_OSRF_INTERPOSE="${CANOPY_OSRF_INTERPOSE}")

add_executable(test_daemon_integration test_daemon_integration.cpp)
target_link_libraries(test_daemon_integration PRIVATE canopy_test_dds_domains canopy_dds GTest::gtest_main)
target_compile_definitions(test_daemon_integration PRIVATE ${CANOPY_DAEMON_TEST_DEFS})
add_dependencies(test_daemon_integration canopyd)
gtest_discover_tests(test_daemon_integration
  PROPERTIES LABELS integration FIXTURES_REQUIRED seq_small
             TIMEOUT 180 RESOURCE_LOCK cpu_heavy)

# The watchdog margin against a model of systemd's watchdog (issue 19).
add_executable(test_watchdog test_watchdog.cpp)
target_link_libraries(test_watchdog PRIVATE canopy_test_dds_domains GTest::gtest_main)
target_compile_definitions(test_watchdog PRIVATE ${CANOPY_DAEMON_TEST_DEFS})
add_dependencies(test_watchdog canopyd)
gtest_discover_tests(test_watchdog
  PROPERTIES LABELS integration FIXTURES_REQUIRED seq_small
             TIMEOUT 180 RESOURCE_LOCK cpu_heavy)

# Allocation counting needs the osrf interposer preloaded, which sanitizer
# runtimes do not allow: normal builds only.
if(CANOPY_SANITIZE STREQUAL "")
  find_package(nlohmann_json 3 REQUIRED)
  add_executable(test_frame_path_allocations test_frame_path_allocations.cpp)
  target_link_libraries(test_frame_path_allocations PRIVATE canopy_test_dds_domains GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_definitions(test_frame_path_allocations PRIVATE ${CANOPY_DAEMON_TEST_DEFS})
  add_dependencies(test_frame_path_allocations canopyd)
  gtest_discover_tests(test_frame_path_allocations
    PROPERTIES LABELS alloc FIXTURES_REQUIRED seq_small
               TIMEOUT 400 RESOURCE_LOCK cpu_heavy)
endif()

add_executable(test_engine test_engine.cpp)
target_link_libraries(test_engine PRIVATE canopy_service GTest::gtest_main)
target_compile_definitions(test_engine PRIVATE ${CANOPY_DAEMON_TEST_DEFS})
gtest_discover_tests(test_engine
  PROPERTIES LABELS tsan FIXTURES_REQUIRED seq_small TIMEOUT 300)

add_executable(test_canopy_record test_canopy_record.cpp)
target_link_libraries(test_canopy_record PRIVATE canopy_sequence GTest::gtest_main)
target_compile_definitions(test_canopy_record PRIVATE ${CANOPY_DAEMON_TEST_DEFS})
add_dependencies(test_canopy_record canopy-record canopy-sim)  # canopy-sim: raw frames for --keep-raw
gtest_discover_tests(test_canopy_record
  PROPERTIES LABELS integration FIXTURES_REQUIRED seq_small TIMEOUT 120)

# canopyd --check-config against the daemon's own start-up (issue 19).
add_executable(test_check_config test_check_config.cpp)
target_link_libraries(test_check_config PRIVATE canopy_test_dds_domains GTest::gtest_main)
target_compile_definitions(test_check_config PRIVATE ${CANOPY_DAEMON_TEST_DEFS})
add_dependencies(test_check_config canopyd)
gtest_discover_tests(test_check_config
  PROPERTIES LABELS integration FIXTURES_REQUIRED seq_small TIMEOUT 300)

# Structured journal lines and the catalog (issue 19).
add_executable(test_journal test_journal.cpp)
target_link_libraries(test_journal PRIVATE canopy_test_dds_domains canopy_service GTest::gtest_main)
target_compile_definitions(test_journal PRIVATE ${CANOPY_DAEMON_TEST_DEFS})
add_dependencies(test_journal canopyd)
gtest_discover_tests(test_journal
  PROPERTIES LABELS integration FIXTURES_REQUIRED seq_small TIMEOUT 120 RESOURCE_LOCK journald_socket)

# Signals, reloads and report failures as an operator meets them (issue 19).
add_executable(test_operator_signals test_operator_signals.cpp)
target_link_libraries(test_operator_signals PRIVATE canopy_test_dds_domains GTest::gtest_main)
target_compile_definitions(test_operator_signals PRIVATE ${CANOPY_DAEMON_TEST_DEFS})
add_dependencies(test_operator_signals canopyd)
gtest_discover_tests(test_operator_signals
  PROPERTIES LABELS integration FIXTURES_REQUIRED seq_small TIMEOUT 120)

# [source.camera] keys and makeSource() for kind = "sim" / "dc1394".
add_executable(test_camera_source_config test_camera_source_config.cpp)
target_link_libraries(test_camera_source_config PRIVATE canopy_service canopy_sim opencv_imgcodecs
                                                       GTest::gtest_main)
gtest_discover_tests(test_camera_source_config PROPERTIES LABELS "drivers;unit" DISCOVERY_TIMEOUT 30)


# The DDS adapter (firmware_service/dds): real Cyclone DDS on loopback.
add_subdirectory(dds)
